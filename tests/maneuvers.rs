//! Thesis §10.2 maneuvers with ideal actuators through the full SIL, and the fsw's
//! on-board model against the truth model.

use fsw::model::{ModelState, OnboardModel, VehicleParams};
use plant::model::{rotation_g_to_body, EvalInputs, Model};
use plant::{InitialState, Plant, PlantParams};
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

/// The on-board model's ṙ_P = a + b·δa (fsw, f32) against the truth model's (plant, f64)
/// at states along a spiral, with equal parameters.
#[test]
fn onboard_model_yaw_acceleration_matches_the_truth_model() {
    let mut params = PlantParams::default();
    params.actuators.ideal_actuators = true;
    let truth_model = Model::new(&params);
    let onboard = OnboardModel::new(&VehicleParams::default());
    let mut plant = Plant::new(&params, &InitialState::default(), 0, 0.005).unwrap();
    plant.hold(plant::HeldInputs {
        delta_a_m: 0.06,
        ..plant::HeldInputs::default()
    });
    let mut checked = 0;
    for k in 0..400_000u32 {
        if plant.step().unwrap() {
            break;
        }
        if k % 40_000 != 39_999 {
            continue;
        }
        let x = *plant.state();
        let d = *plant.diagnostics();
        let v_body = rotation_g_to_body(&x.euler_canopy_rad) * d.air_velocity_canopy_ned_mps;
        let f = |v: nalgebra::Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
        let ms = ModelState {
            altitude_m: x.altitude_m() as f32,
            euler_canopy_rad: f(x.euler_canopy_rad),
            omega_canopy_radps: f(x.omega_canopy_body_radps),
            euler_payload_rad: f(x.euler_payload_rad),
            omega_payload_radps: f(x.omega_payload_body_radps),
            air_velocity_canopy_body_mps: f(v_body),
            heading_continuous_rad: x.euler_canopy_rad.z as f32,
        };
        let affine = onboard.yaw_accel_affine(&ms).expect("invertible");
        for delta in [0.0, 0.05, -0.08] {
            let (dx, _) = truth_model
                .derivatives(
                    &x,
                    &EvalInputs {
                        delta_a_m: delta,
                        ..EvalInputs::default()
                    },
                )
                .unwrap();
            let truth_r_dot = dx[16];
            let ours = f64::from(affine.r_dot_free + affine.r_dot_per_delta_a * delta as f32);
            let scale = truth_r_dot.abs().max(1e-3);
            assert!(
                (ours - truth_r_dot).abs() < 2e-3 * scale + 1e-5,
                "t {} δa {delta}: {ours} vs {truth_r_dot}",
                plant.time_s()
            );
        }
        checked += 1;
    }
    assert!(checked >= 5, "only {checked} states checked");
}
