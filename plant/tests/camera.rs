//! Camera pointing (thesis §12.3, eq. 12.26–12.33): the closed form against the integrated
//! camera position, the reference, the P_cam geometry and mirror symmetry.

use nalgebra::{SVector, Vector3};
use plant::camera::{camera_offset_ned_m, camera_pointing_rad, pointing_from_displacement_rad, CameraParams};
use plant::model::{rotation_g_to_body, EvalInputs, Model, State, STATE_LEN};
use plant::{InitialState, Plant, PlantParams};

fn p_cam() -> Vector3<f64> {
    Vector3::from(CameraParams::default().position_from_joint_m)
}

#[test]
fn closed_form_equals_the_integrated_camera_position_of_12_27_12_28() {
    // Integrate the plant state together with r_cam, ṙ_cam = V_C + T_Bᵀ·(ω_B × P_cam)
    // (12.27–12.28 with rigid-body kinematics), by RK4 over 5 s of a swinging payload, and
    // compare α from Δ = r_cam − r_C − T_refᵀ·P_cam with α from the payload attitude.
    let mut params = PlantParams::default();
    params.actuators.ideal_actuators = true;
    let model = Model::new(&params);
    let init = InitialState {
        payload_euler_deg: [5.0, -8.0, 20.0],
        payload_rates_dps: [10.0, -6.0, 8.0],
        canopy_rates_dps: [2.0, 1.0, -3.0],
        ..InitialState::default()
    };
    let plant = Plant::new(&params, &init, 0, 0.005).unwrap();
    let x0 = *plant.state();
    let p = p_cam();
    let f = |v: &SVector<f64, STATE_LEN>, r_cam: &Vector3<f64>| {
        let _ = r_cam;
        let x = State::from_vector(v);
        let (dx, _) = model.derivatives(&x, &EvalInputs::default()).unwrap();
        let v_cam = x.velocity_ned_mps
            + rotation_g_to_body(&x.euler_payload_rad).transpose() * x.omega_payload_body_radps.cross(&p);
        (dx, v_cam)
    };
    let h = 0.005;
    let mut v = x0.to_vector();
    let mut r_cam = x0.position_ned_m + camera_offset_ned_m(&p, &x0.euler_payload_rad);
    let cam = CameraParams::default();
    let reference = Vector3::from(cam.reference_payload_euler_rad);
    let (ax0, ay0) = cam.pointing_rad(&x0.euler_payload_rad);
    let mut max_dev: f64 = 0.0;
    let mut max_alpha_change: f64 = 0.0;
    for _ in 0..1000 {
        let (k1, c1) = f(&v, &r_cam);
        let (k2, c2) = f(&(v + k1 * (0.5 * h)), &(r_cam + c1 * (0.5 * h)));
        let (k3, c3) = f(&(v + k2 * (0.5 * h)), &(r_cam + c2 * (0.5 * h)));
        let (k4, c4) = f(&(v + k3 * h), &(r_cam + c3 * h));
        v += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        r_cam += (c1 + c2 * 2.0 + c3 * 2.0 + c4) * (h / 6.0);
        let x = State::from_vector(&v);
        // 12.29–12.31 with the nominal offset T_refᵀ·P_cam, then 12.32–12.33.
        let delta = r_cam - x.position_ned_m - camera_offset_ned_m(&p, &reference);
        let integrated = pointing_from_displacement_rad(&p, &delta);
        let closed = cam.pointing_rad(&x.euler_payload_rad);
        max_dev = max_dev
            .max((integrated.0 - closed.0).abs())
            .max((integrated.1 - closed.1).abs());
        max_alpha_change = max_alpha_change.max((closed.0 - ax0).abs()).max((closed.1 - ay0).abs());
    }
    assert!(
        max_alpha_change > 0.05,
        "the camera hardly moved: {max_alpha_change} rad"
    );
    assert!(max_dev < 1e-9, "integrated vs closed form: {max_dev} rad");
}

#[test]
fn angles_are_zero_at_the_trim_reference_and_reported_in_truth() {
    let cam = CameraParams::default();
    assert_eq!(cam.reference_payload_euler_rad, [0.0, -0.0366, 0.0]);
    assert_eq!(cam.pointing_rad(&Vector3::new(0.0, -0.0366, 0.0)), (0.0, 0.0));
    let mut params = PlantParams::default();
    params.actuators.ideal_actuators = true;
    let init = InitialState {
        payload_euler_deg: [0.0, (-0.0366f64).to_degrees(), 0.0],
        ..InitialState::default()
    };
    let plant = Plant::new(&params, &init, 0, 0.01).unwrap();
    let t = plant.truth();
    assert!(t.camera_alpha_x_rad.abs() < 1e-15 && t.camera_alpha_y_rad.abs() < 1e-15);
    // The thesis' default release state (payload level) is 0.0366 rad pitched up from it.
    let level = Plant::new(&params, &InitialState::default(), 0, 0.01).unwrap().truth();
    let expected = 2.0 * ((0.75 * 0.0366f64.sin() + 0.125 * (1.0 - 0.0366f64.cos())) / (2.0 * 0.760_345_5)).asin();
    assert!(
        (level.camera_alpha_x_rad - expected).abs() < 1e-6,
        "{}",
        level.camera_alpha_x_rad
    );
    assert!(level.camera_alpha_y_rad.abs() < 1e-15);
}

#[test]
fn small_angle_values_follow_the_p_cam_geometry() {
    let p = p_cam();
    let rx = (p.x * p.x + p.z * p.z).sqrt(); // 0.7603 m
    let ry = (p.y * p.y + p.z * p.z).sqrt();
    let level = Vector3::zeros();
    let d = 1e-4;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-3 * b.abs();
    // Pitch up δ: Δ_N ≈ P_z·δ, so α_x ≈ δ·P_z/√(P_x²+P_z²) = 0.98639·δ; α_y = 0.
    let (ax, ay) = camera_pointing_rad(&p, &Vector3::new(0.0, d, 0.0), &level);
    assert!(close(ax, d * p.z / rx) && ay.abs() < 1e-15, "pitch: {ax}, {ay}");
    assert!((p.z / rx - 0.986_394).abs() < 1e-6);
    // Roll right δ: the camera point swings West, α_y ≈ −δ·P_z/√(P_y²+P_z²); α_x = 0.
    let (ax, ay) = camera_pointing_rad(&p, &Vector3::new(d, 0.0, 0.0), &level);
    assert!(close(ay, -d * p.z / ry) && ax.abs() < 1e-15, "roll: {ax}, {ay}");
    // Yaw δ: the lateral offset turns, α_x ≈ −δ·P_y/√(P_x²+P_z²), α_y ≈ δ·P_x/√(P_y²+P_z²).
    let (ax, ay) = camera_pointing_rad(&p, &Vector3::new(0.0, 0.0, d), &level);
    assert!(close(ax, -d * p.y / rx) && close(ay, d * p.x / ry), "yaw: {ax}, {ay}");
    // About the trim reference θ_r: Δ_N ≈ δ·(P_z·cos θ_r − P_x·sin θ_r), slope 0.99174,
    // with a second-order remainder (the chord's North component): |α(δ) + α(−δ)| ~ δ².
    let trim = Vector3::new(0.0, -0.0366, 0.0);
    let (a1, _) = camera_pointing_rad(&p, &(trim + Vector3::new(0.0, d, 0.0)), &trim);
    let (a2, _) = camera_pointing_rad(&p, &(trim + Vector3::new(0.0, -d, 0.0)), &trim);
    let slope = (p.z * 0.0366f64.cos() + p.x * 0.0366f64.sin()) / rx;
    assert!((slope - 0.991_74).abs() < 1e-5, "{slope}");
    assert!(close((a1 - a2) / 2.0, d * slope), "slope at trim: {a1} {a2}");
    assert!((a1 + a2).abs() < 1.0 * d * d, "second order: {}", a1 + a2);
}

#[test]
fn pointing_is_symmetric_under_the_mirror_y_to_minus_y() {
    // Mirror in the North–Down plane: P_y → −P_y, φ → −φ, ψ → −ψ: α_x stays, α_y flips.
    let mirror_p = |p: Vector3<f64>| Vector3::new(p.x, -p.y, p.z);
    let mirror_e = |e: Vector3<f64>| Vector3::new(-e.x, e.y, -e.z);
    let p = p_cam();
    let reference = Vector3::new(0.02, -0.0366, 0.1);
    for k in 0..20 {
        let f = f64::from(k);
        let e = Vector3::new(0.3 * (0.7 * f).sin(), 0.2 * (1.3 * f).cos(), 0.5 * (0.4 * f).sin());
        let (ax, ay) = camera_pointing_rad(&p, &e, &reference);
        let (mx, my) = camera_pointing_rad(&mirror_p(p), &mirror_e(e), &mirror_e(reference));
        assert!(
            (ax - mx).abs() < 1e-14 && (ay + my).abs() < 1e-14,
            "case {k}: {ax} {ay} vs {mx} {my}"
        );
    }
    // In flight: mirrored release rates, mirrored camera → mirrored pointing.
    let fly = |rates: [f64; 3], p_y: f64| {
        let mut params = PlantParams::default();
        params.actuators.ideal_actuators = true;
        params.camera.position_from_joint_m[1] = p_y;
        let init = InitialState {
            payload_rates_dps: rates,
            ..InitialState::default()
        };
        let mut plant = Plant::new(&params, &init, 0, 0.01).unwrap();
        while plant.time_s() < 30.0 - 1e-9 {
            plant.step().unwrap();
        }
        plant.truth()
    };
    let a = fly([6.0, -3.0, 4.0], 0.125);
    let b = fly([-6.0, -3.0, -4.0], -0.125);
    assert!(a.camera_alpha_y_rad.abs() > 1e-3, "α_y = {}", a.camera_alpha_y_rad);
    assert!((a.camera_alpha_x_rad - b.camera_alpha_x_rad).abs() < 1e-9);
    assert!((a.camera_alpha_y_rad + b.camera_alpha_y_rad).abs() < 1e-9);
}
