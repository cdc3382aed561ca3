//! The flight software's on-board model (`fsw::model`, f32, its own implementation of
//! eq. 9.48 in the form 10.2) against the truth model (`plant::model`, f64), both at their
//! defaults (the thesis' numbers of `interfaces::thesis`).

use fsw::model::{ModelState, OnboardModel, VehicleParams};
use plant::model::{rotation_g_to_body, EvalInputs, Model};
use plant::{InitialState, Plant, PlantParams};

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

/// The on-board defaults are the truth model's defaults rounded to f32, field by field
/// (both come from `interfaces::thesis`): with default parameters the inversion of the
/// on-board model is exact up to f32 arithmetic.
#[test]
fn onboard_defaults_are_the_truth_defaults_in_f32() {
    let v = VehicleParams::default();
    let p = PlantParams::default();
    let (g, a, e) = (&p.geometry, &p.aero, &p.environment);
    let pairs = [
        ("canopy_area_m2", v.canopy_area_m2, g.canopy_area_m2),
        ("span_m", v.span_m, g.span_m),
        ("chord_m", v.chord_m, g.chord_m),
        ("thickness_m", v.thickness_m, g.thickness_m),
        ("arc_height_m", v.arc_height_m, g.arc_height_m),
        ("line_length_m", v.line_length_m, g.line_length_m),
        ("rigging_angle_deg", v.rigging_angle_deg, g.rigging_angle_deg),
        ("areal_density_kg_m2", v.areal_density_kg_m2, g.areal_density_kg_m2),
        (
            "payload_distance_ratio",
            v.payload_distance_ratio,
            g.payload_distance_ratio,
        ),
        (
            "aero_centre_chord_fraction",
            v.aero_centre_chord_fraction,
            g.aero_centre_chord_fraction,
        ),
        ("payload_mass_kg", v.payload_mass_kg, g.payload_mass_kg),
        ("payload_box_m[0]", v.payload_box_m[0], g.payload_box_m[0]),
        ("payload_box_m[1]", v.payload_box_m[1], g.payload_box_m[1]),
        ("payload_box_m[2]", v.payload_box_m[2], g.payload_box_m[2]),
        (
            "payload_drag_coefficient",
            v.payload_drag_coefficient,
            g.payload_drag_coefficient,
        ),
        (
            "payload_reference_area_m2",
            v.payload_reference_area_m2,
            g.payload_reference_area_m2,
        ),
        ("gravity_mps2", v.gravity_mps2, e.gravity_mps2),
        (
            "surface_density_kg_m3",
            v.surface_density_kg_m3,
            e.surface_density_kg_m3,
        ),
        ("density_decay_per_km", v.density_decay_per_km, e.density_decay_per_km),
        ("aero[CD0]", v.aero[0], a.cd0),
        ("aero[CDα²]", v.aero[1], a.cd_alpha2),
        ("aero[CYβ]", v.aero[2], a.cy_beta),
        ("aero[CL0]", v.aero[3], a.cl0),
        ("aero[CLα]", v.aero[4], a.cl_alpha),
        ("aero[Cm0]", v.aero[5], a.cm0),
        ("aero[Cmα]", v.aero[6], a.cm_alpha),
        ("aero[Cmq]", v.aero[7], a.cm_q),
        ("aero[Clβ]", v.aero[8], a.cl_roll_beta),
        ("aero[Clp]", v.aero[9], a.cl_roll_p),
        ("aero[Clr]", v.aero[10], a.cl_roll_r),
        ("aero[Clδa]", v.aero[11], a.cl_roll_delta_a),
        ("aero[Cnβ]", v.aero[12], a.cn_beta),
        ("aero[Cnp]", v.aero[13], a.cn_p),
        ("aero[Cnr]", v.aero[14], a.cn_r),
        ("aero[Cnδa]", v.aero[15], a.cn_delta_a),
    ];
    for (name, onboard, truth) in pairs {
        assert_eq!(
            onboard.to_bits(),
            (truth as f32).to_bits(),
            "{name}: {onboard:e} vs {truth:e}"
        );
    }
}
