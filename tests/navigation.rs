//! The thesis maneuvers flown on the navigation estimate (Table 13.1 sensor noise, the
//! fsw's navigation filter in the loop): the guidance bars of the perfect-sensor flights
//! still hold, without motor chatter, and the filter's own figures stay bounded.

use system_tests::{assert_no_chatter, builtin, fly};

/// Line power of the thesis' order (§11.3: 0.05–3 W).
fn assert_power_of_the_thesis_order(s: &sil::summary::Summary) {
    assert!(
        (0.05..=3.0).contains(&s.max_motor_power_w),
        "power {}",
        s.max_motor_power_w
    );
}

/// Filter consistency and error bounds common to both flights (measured, seed 1: NEES
/// inside the 95 % band 0.947 / 0.946, position error ≤ 0.93 m, heading error ≤ 1.06°).
fn assert_navigation_figures(s: &sil::summary::Summary) {
    let inside = s.nav_nees_inside_95_fraction.expect("the filter ran");
    assert!(inside >= 0.9, "NEES inside the 95 % band {inside}");
    let pos = s.nav_position_error_max_m.unwrap();
    assert!(pos < 2.0, "position error {pos} m");
    let head = s.nav_heading_error_max_deg.unwrap();
    assert!(head < 1.5, "heading error {head} deg");
}

#[test]
fn s_maneuver_on_the_estimate_tracks_without_chatter() {
    let out = fly(&builtin("s_maneuver_nav"), 1, None);
    let s = &out.summary;
    assert!(s.touched_down);
    // Measured 1.00° (seed 1): the 0.15 rad/s heading loop on the estimate.
    let err = s.yaw_tracking_error_max_deg.expect("a heading law was active");
    assert!(err < 2.0, "settled tracking error {err} deg");
    // ψ reached 180° (the settled error is measured against it) and returned to 0°.
    let psi_end = out.final_truth.euler_canopy_deg[2];
    assert!(psi_end.abs() < 2.0, "final heading {psi_end} deg");
    // Measured 408 sign changes in 6221 s (6.6 per 100 s), never saturated once settled.
    assert_no_chatter(s);
    assert_power_of_the_thesis_order(s);
    assert_navigation_figures(s);
    // No wind: the velocity error is the filter's noise (measured 0.35 m/s).
    let vel = s.nav_velocity_error_max_mps.unwrap();
    assert!(vel < 1.0, "velocity error {vel} m/s");
}

#[test]
fn blast_of_wind_on_the_estimate_holds_the_track_without_chatter() {
    let out = fly(&builtin("blast_of_wind_nav"), 1, None);
    let s = &out.summary;
    assert!(s.touched_down);
    // Thesis §10.4: touchdown < 10 m off the track (measured 0.48 m), excursion of order
    // 100–150 m (measured 146 m).
    let off = s.touchdown_lateral_m.expect("touched down");
    assert!(off.abs() < 10.0, "touchdown {off} m off the track");
    let exc = s.max_lateral_excursion_m;
    assert!((100.0..=150.0).contains(&exc), "excursion {exc} m");
    // Measured 48 sign changes in 6841 s (0.7 per 100 s), saturated 3.6 s (0.05 %).
    assert_no_chatter(s);
    assert_power_of_the_thesis_order(s);
    assert_navigation_figures(s);
    // The advective wind steps the ground velocity by the full wind speed at 200 s and
    // 2000 s; the Singer filter (σ_a = 0.5 m/s², τ = 5 s) follows within a few fixes, so
    // the largest velocity error is that transient (measured 8.1 m/s), bounded by the
    // step itself, not the filter's noise (0.35 m/s without wind).
    let vel = s.nav_velocity_error_max_mps.unwrap();
    assert!(vel < 12.0, "velocity error {vel} m/s");
}
