//! Thesis §10.2 maneuvers with ideal actuators through the full SIL (the fsw's on-board
//! model against the truth model is in onboard_model.rs).

use system_tests::{builtin, fly};

#[test]
fn s_maneuver_turns_to_180_and_back_and_tracks_within_two_degrees() {
    let out = fly(&builtin("s_maneuver_ideal"), 0, None);
    let s = &out.summary;
    assert!(s.touched_down);
    let err = s.yaw_tracking_error_max_deg.expect("a heading law was active");
    assert!(err < 2.0, "settled tracking error {err} deg");
    // Back on 0° at touchdown, after the left turn (continuous heading, no full circle).
    let psi_end = out.final_truth.euler_canopy_deg[2];
    assert!(psi_end.abs() < 2.0, "final heading {psi_end} deg");
    // The turns saturate δa for a while at δ_max, and never beyond.
    assert!((s.max_abs_delta_a_m - 0.1).abs() < 1e-6);
    assert!(
        s.saturated_time_s > 10.0 && s.saturated_time_s < 300.0,
        "{}",
        s.saturated_time_s
    );
    // 180° out and back: the flight ends well short of the ballistic range.
    let range = s.range_m.unwrap();
    assert!(range > 10_000.0 && range < 40_000.0, "range {range}");
}

#[test]
fn spiral_diameter_and_turn_rates_match_thesis_10_2_2_and_10_3_1() {
    let out = fly(&builtin("spiral_ideal"), 0, None);
    let s = &out.summary;
    let d = s.spiral_diameter_m.expect("the canopy spirals");
    assert!((500.0..=650.0).contains(&d), "spiral diameter {d} m (thesis 550–600)");
    let high = s.max_turn_rate_high_dps.unwrap();
    let low = s.max_turn_rate_low_dps.unwrap();
    assert!((10.0..=20.0).contains(&high), "turn rate above 35 km {high} deg/s");
    assert!(low < 5.0, "turn rate below 5 km {low} deg/s");
    // The spiral loses height faster than the straight glide.
    assert!(s.descent_time_s.unwrap() < 0.9 * 6854.0);
}
