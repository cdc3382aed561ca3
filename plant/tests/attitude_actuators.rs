//! Payload attitude actuators (thesis §12.5–12.6): `none` unchanged bit for bit, the ideal
//! torque through the 9.48 solve, reaction wheels against momentum conservation, the ideal
//! torque, their limits and the step size.

use nalgebra::{Matrix3, Vector3};
use plant::attitude::AttitudeActuatorKind;
use plant::model::{rotation_g_to_body, skew, EvalInputs, Model, State, System948};
use plant::{InitialState, Plant, PlantParams};

/// Bits of the state after 20 s (2000 steps of 0.01 s) of the flight of `golden_flight`,
/// and of the derivative at that state, recorded with the plant before the attitude
/// actuators existed (plant/examples/golden_bits.rs, first 26 components).
const FLIGHT_STATE_BITS: [u64; 26] = [
    0x4055e306bada588f,
    0x405f88eb80bf4917,
    0xc0e360867e2bedca,
    0x3f018d8154e9e1b4,
    0x3f094ab1eec89948,
    0x3fea9736c7fa0810,
    0x402efc95dec94285,
    0x4038261988406a72,
    0x401a73d57d7dfadf,
    0xbff0651a591700da,
    0xc019489fdb1f1ccc,
    0xbfee5d3ee4cc0fb1,
    0xbfdd2bd23db6f297,
    0x3ff6c327dd4e2978,
    0xbfdde08014815b7f,
    0xbfa2daf1a17b5c70,
    0xbfd0ed8805d9f324,
    0x3fa7ae1a0e65aff6,
    0xbfe10c9bcc6f7fea,
    0x3faacee9f37bebd6,
    0x4014fb06ea85ff2f,
    0xbfd1745d1745d17b,
    0xbf952a7ef3d69e43,
    0xbfd1745d1745d173,
    0x401035aab55e5804,
    0xc015c481a676a6fa,
];
const DERIVATIVE_BITS: [u64; 26] = [
    0x3fea9736c7fa0810,
    0x402efc95dec94285,
    0x4038261988406a72,
    0x3e9553d788631d02,
    0x3ed8da771b5eeb13,
    0x3ffb81b415d20616,
    0xbfe6c074f025ee5b,
    0x3ff959b06143c434,
    0xbfa229cc4fb78ce8,
    0x3faa093c79fe55b2,
    0xbfe02716519f4a50,
    0xbfc72aa2a3128658,
    0xbfd12453d16d0dd0,
    0x3fe08509e8ac17b9,
    0xc03b65a6c23b2c9d,
    0x40555e7238a32ee6,
    0xc019e61d0eeb437e,
    0xc00a1b69235c77db,
    0x3fd9743b31d7dec3,
    0xbc4eb851eb851eb8,
    0,
    0,
    0,
    0,
    0,
    0,
];

fn golden_params() -> PlantParams {
    let mut p = PlantParams::default();
    p.gust_wind.enabled = true;
    p.drift_wind.enabled = true;
    p
}

fn golden_initial() -> InitialState {
    InitialState {
        payload_euler_deg: [3.0, -4.0, 10.0],
        payload_rates_dps: [2.0, -1.0, 3.0],
        canopy_rates_dps: [1.0, 0.5, -2.0],
        ..InitialState::default()
    }
}

fn with_kind(kind: AttitudeActuatorKind) -> PlantParams {
    let mut p = PlantParams::default();
    p.actuators.ideal_actuators = true;
    p.attitude_actuator.kind = kind;
    p
}

fn fly(plant: &mut Plant, seconds: f64) {
    while plant.time_s() < seconds - 1e-9 {
        plant.step().unwrap();
    }
}

#[test]
fn kind_none_reproduces_the_plant_before_attitude_actuators_bit_for_bit() {
    let p = golden_params();
    assert_eq!(p.attitude_actuator.kind, AttitudeActuatorKind::None);
    let mut plant = Plant::new(&p, &golden_initial(), 7, 0.01).unwrap();
    plant.hold(plant::HeldInputs {
        delta_a_m: 0.02,
        delta_s_m: 0.0,
        supply_voltage_v: [0.05, -0.03],
    });
    // With kind none a torque demand is ignored.
    plant.apply_payload_torque_command([5.0, -3.0, 1.0], true);
    for k in 0..2000 {
        plant.step().unwrap();
        assert_eq!(plant.payload_control_torque_nm(), [0.0; 3], "step {k}");
    }
    let s = *plant.state();
    let v = s.to_vector();
    for (i, bits) in FLIGHT_STATE_BITS.iter().enumerate() {
        assert_eq!(v[i].to_bits(), *bits, "state component {i}: {}", v[i]);
    }
    assert_eq!(s.wheel_momentum_body_nms, Vector3::zeros());
    let u = EvalInputs {
        delta_a_m: 0.03,
        delta_s_m: 0.01,
        payload_control_torque_body_nm: Vector3::new(7.0, 8.0, 9.0), // ignored
        ..EvalInputs::default()
    };
    let (dx, _) = Model::new(&p).derivatives(&s, &u).unwrap();
    for (i, bits) in DERIVATIVE_BITS.iter().enumerate() {
        assert_eq!(dx[i].to_bits(), *bits, "derivative component {i}: {}", dx[i]);
    }
    assert_eq!([dx[26], dx[27], dx[28]], [0.0; 3]);
    let t = plant.truth();
    assert_eq!(t.payload_control_torque_nm, [0.0; 3]);
    assert_eq!(t.wheel_momentum_nms, [0.0; 3]);
    assert_eq!(t.wheel_speed_radps, [0.0; 3]);
}

/// A state along the glide, payload swinging, for derivative checks.
fn glide_state() -> State {
    let mut plant = Plant::new(&with_kind(AttitudeActuatorKind::None), &golden_initial(), 0, 0.01).unwrap();
    fly(&mut plant, 30.0);
    *plant.state()
}

#[test]
fn ideal_yaw_torque_adds_tau_over_izz_to_the_payload_yaw_acceleration() {
    let p = with_kind(AttitudeActuatorKind::IdealTorque);
    let model = Model::new(&p);
    let x = glide_state();
    let tau = 2.0;
    let (d0, _) = model.derivatives(&x, &EvalInputs::default()).unwrap();
    let u = EvalInputs {
        payload_control_torque_body_nm: Vector3::new(0.0, 0.0, tau),
        ..EvalInputs::default()
    };
    let (d1, _) = model.derivatives(&x, &u).unwrap();
    // r_CB lies on the payload z axis, so a z torque leaves F_C alone (the 9.48 solve):
    // ṙ_B changes by τ / I_zz = 2 / 8.3333, nothing else changes.
    let i_zz = model.payload_inertia[(2, 2)];
    assert!((i_zz - 200.0 / 12.0 * 0.5).abs() < 1e-12);
    let dr = d1[19] - d0[19];
    assert!((dr - tau / i_zz).abs() < 1e-12, "Δṙ_B = {dr} vs {}", tau / i_zz);
    for i in (0..29).filter(|&i| i != 19) {
        assert!(
            (d1[i] - d0[i]).abs() < 1e-12,
            "component {i} changed by {}",
            d1[i] - d0[i]
        );
    }

    // Finite difference of the plant: two plants from the same state, one with the torque.
    let init = golden_initial();
    let dt = 0.001;
    let mut a = Plant::new(&with_kind(AttitudeActuatorKind::None), &init, 0, dt).unwrap();
    let mut b = Plant::new(&p, &init, 0, dt).unwrap();
    b.apply_payload_torque_command([0.0, 0.0, tau], true);
    assert_eq!(b.payload_control_torque_nm(), [0.0, 0.0, tau]);
    a.step().unwrap();
    b.step().unwrap();
    let fd = (b.state().omega_payload_body_radps.z - a.state().omega_payload_body_radps.z) / dt;
    assert!((fd / (tau / i_zz) - 1.0).abs() < 1e-6, "finite difference {fd}");
    assert_eq!(b.truth().payload_control_torque_nm, [0.0, 0.0, tau]);
}

#[test]
fn ideal_roll_torque_response_equals_the_9_48_solve_of_the_torque_alone() {
    // The system is linear in its right-hand side: the change of [ω̇_B, ω̇_P, V̇_C, F_C]
    // caused by M_c is the solution for the right-hand side [0, 0, M_c, 0].
    let p = with_kind(AttitudeActuatorKind::IdealTorque);
    let model = Model::new(&p);
    let x = glide_state();
    let m_c = Vector3::new(3.0, -1.5, 0.5);
    let (d0, diag0) = model.derivatives(&x, &EvalInputs::default()).unwrap();
    let u = EvalInputs {
        payload_control_torque_body_nm: m_c,
        ..EvalInputs::default()
    };
    let (d1, diag1) = model.derivatives(&x, &u).unwrap();
    let rho = diag0.density_kg_m3;
    let system = System948 {
        m_b: p.geometry.payload_mass_kg,
        mass_p: Matrix3::from_diagonal_element(model.canopy_moving_mass_kg(rho)) + model.apparent_mass(rho),
        inertia_b: model.payload_inertia,
        inertia_p: model.canopy_inertia(rho) + model.apparent_inertia(rho),
        s_rcb: skew(&model.r_cb_m),
        s_rcp: skew(&model.r_cp_m),
        t_b: rotation_g_to_body(&x.euler_payload_rad),
        t_p: rotation_g_to_body(&x.euler_canopy_rad),
        rhs: [Vector3::zeros(), Vector3::zeros(), m_c, Vector3::zeros()],
    };
    let [dw_b, dw_p, dv_c, f_c] = system.solve().unwrap();
    let diff = |i: usize| Vector3::new(d1[i] - d0[i], d1[i + 1] - d0[i + 1], d1[i + 2] - d0[i + 2]);
    assert!((diff(17) - dw_b).norm() < 1e-10, "{} vs {dw_b}", diff(17));
    assert!((diff(14) - dw_p).norm() < 1e-10);
    assert!((diff(5) - dv_c).norm() < 1e-10);
    assert!(((diag1.joint_force_ned_n - diag0.joint_force_ned_n) - f_c).norm() < 1e-8);
    // The pendulum joint makes the payload roll about C, not about B: a smaller response
    // than m_c.x / I_xx (the effective inertia is larger than I_xx = 8.33 kg·m²).
    let i_eff_x = m_c.x / dw_b.x;
    assert!(i_eff_x > model.payload_inertia[(0, 0)], "I_eff,x = {i_eff_x}");
}

/// Fly 20 s of glide from rest rates with a constant yaw demand, ideal torque or wheels.
fn yaw_run(kind: AttitudeActuatorKind, demand_z: f64, h_max: f64) -> (Plant, Vec<plant::Truth>) {
    let mut p = with_kind(kind);
    p.attitude_actuator.wheel_max_momentum_nms = h_max;
    let mut plant = Plant::new(&p, &InitialState::default(), 0, 0.01).unwrap();
    plant.apply_payload_torque_command([0.0, 0.0, demand_z], true);
    let mut log = vec![plant.truth()];
    for _ in 0..2000 {
        plant.step().unwrap();
        log.push(plant.truth());
    }
    (plant, log)
}

#[test]
fn wheels_conserve_yaw_momentum_and_match_the_ideal_torque_below_the_limits() {
    let tau = 0.3;
    let (wheels, wl) = yaw_run(AttitudeActuatorKind::ReactionWheels, tau, 100.0);
    let (ideal, il) = yaw_run(AttitudeActuatorKind::IdealTorque, tau, 100.0);
    let i_zz = wheels.model().payload_inertia[(2, 2)];
    let i_w = wheels.model().params().attitude_actuator.wheel_inertia_kg_m2;
    assert_eq!(i_w, 2.096);
    for (k, (w, i)) in wl.iter().zip(&il).enumerate() {
        // The motor reaction is the demanded torque (0.3 < τ_max = 0.4).
        assert_eq!(w.payload_control_torque_nm, [0.0, 0.0, tau], "sample {k}");
        // Same payload yaw response: ṙ_B = τ / I_zz in both (isotropic I_B, r_CB on z).
        let r_w = w.omega_payload_body_dps[2].to_radians();
        let r_i = i.omega_payload_body_dps[2].to_radians();
        assert!((r_w - r_i).abs() < 1e-12, "sample {k}: r_B {r_w} vs {r_i}");
        assert!((r_w - tau * w.time_s / i_zz).abs() < 1e-12, "sample {k}: r_B {r_w}");
    }
    // Wheel momentum = −∫τ dt; relative momentum J_w·ω_w = h_w − I_w·ω_B; total about the
    // payload z axis I_zz·r_B + h_w,z conserved (it starts at 0).
    let s = wheels.state();
    let t = wheels.time_s();
    assert!(
        (s.wheel_momentum_body_nms.z + tau * t).abs() < 1e-12,
        "h_w,z = {}",
        s.wheel_momentum_body_nms.z
    );
    assert_eq!((s.wheel_momentum_body_nms.x, s.wheel_momentum_body_nms.y), (0.0, 0.0));
    let total = i_zz * s.omega_payload_body_radps.z + s.wheel_momentum_body_nms.z;
    assert!(total.abs() < 1e-12, "total yaw momentum {total}");
    let tr = wheels.truth();
    let h_rel = -tau * t - i_w * s.omega_payload_body_radps.z;
    assert!((tr.wheel_momentum_nms[2] - h_rel).abs() < 1e-12);
    assert!((tr.wheel_speed_radps[2] - h_rel / i_w).abs() < 1e-12);
    assert_eq!(wheels.wheel_momentum_nms(), tr.wheel_momentum_nms);
    // Roll and pitch differ only through the gyroscopic coupling −ω_B × h_w: the ideal
    // torque gives the payload spin momentum I_zz·r_B, the wheels cancel it (total 0), and
    // a spinning pendulum swings differently. The difference starts at zero and grows as
    // ∫∫ q·h_w,z ∝ t⁴: 4e-6° at 0.1 s, 4e-3° at 0.5 s (≈ 8° after 20 s of swinging).
    let diff = |k: usize| {
        (Vector3::from(wl[k].euler_payload_deg) - Vector3::from(il[k].euler_payload_deg))
            .xy()
            .norm()
    };
    assert!(diff(10) < 1e-5, "t = 0.1 s: {}°", diff(10));
    assert!(diff(50) < 1e-2, "t = 0.5 s: {}°", diff(50));
    assert_eq!(ideal.truth().wheel_momentum_nms, [0.0; 3]);
}

#[test]
fn wheel_derivative_is_the_ideal_one_with_the_gyroscopic_torque_added() {
    // Reading 3 of attitude.rs: wheels = ideal torque −τ_w plus −ω_B × h_w, ḣ_w = τ_w.
    let mut x = glide_state();
    x.wheel_momentum_body_nms = Vector3::new(12.0, -30.0, 55.0);
    let tau = Vector3::new(0.25, -0.1, 0.4);
    let wheels = Model::new(&with_kind(AttitudeActuatorKind::ReactionWheels));
    let ideal = Model::new(&with_kind(AttitudeActuatorKind::IdealTorque));
    let u = |m: Vector3<f64>| EvalInputs {
        payload_control_torque_body_nm: m,
        ..EvalInputs::default()
    };
    let (dw, _) = wheels.derivatives(&x, &u(tau)).unwrap();
    let gyro = -x.omega_payload_body_radps.cross(&x.wheel_momentum_body_nms);
    let (di, _) = ideal.derivatives(&x, &u(tau + gyro)).unwrap();
    for i in 0..26 {
        assert!(
            (dw[i] - di[i]).abs() <= 1e-14 * (1.0 + di[i].abs()),
            "component {i}: {} vs {}",
            dw[i],
            di[i]
        );
    }
    assert_eq!([dw[26], dw[27], dw[28]], [-0.25, 0.1, -0.4]);
    assert_eq!([di[26], di[27], di[28]], [0.0; 3]);
    assert!(gyro.norm() > 0.1, "the state's gyroscopic torque {gyro}");
}

/// Payload, canopy and wheel angular momentum about the system's mass centre (G frame).
fn system_angular_momentum(plant: &Plant) -> Vector3<f64> {
    let model = plant.model();
    let x = plant.state();
    let m_b = model.params().geometry.payload_mass_kg;
    let m_p = model.canopy_moving_mass_kg(0.0);
    let t_b = rotation_g_to_body(&x.euler_payload_rad).transpose();
    let t_p = rotation_g_to_body(&x.euler_canopy_rad).transpose();
    let r_b = t_b * model.r_cb_m;
    let r_p = t_p * model.r_cp_m;
    let v_b = x.velocity_ned_mps + t_b * x.omega_payload_body_radps.cross(&model.r_cb_m);
    let v_p = x.velocity_ned_mps + t_p * x.omega_canopy_body_radps.cross(&model.r_cp_m);
    let m = m_b + m_p;
    let r_cm = (r_b * m_b + r_p * m_p) / m;
    let v_cm = (v_b * m_b + v_p * m_p) / m;
    t_b * (model.payload_inertia * x.omega_payload_body_radps + x.wheel_momentum_body_nms)
        + t_p * (model.canopy_inertia(0.0) * x.omega_canopy_body_radps)
        + (r_b - r_cm).cross(&(v_b - v_cm)) * m_b
        + (r_p - r_cm).cross(&(v_p - v_cm)) * m_p
}

#[test]
fn wheels_conserve_the_total_angular_momentum_when_only_the_wheel_torque_acts() {
    // Near-vacuum (ρ0 = 1e-12 kg/m³, no buoyancy): no aerodynamics, no apparent mass;
    // uniform gravity has no moment about the mass centre. Both bodies tumble, the wheels
    // torque on all three axes (below the limits): the total angular momentum of canopy,
    // payload and wheels about the mass centre stays put while the wheels exchange theirs.
    let mut p = with_kind(AttitudeActuatorKind::ReactionWheels);
    p.environment.surface_density_kg_m3 = 1e-12;
    p.environment.buoyancy = false;
    let init = InitialState {
        velocity_ned_mps: [0.0; 3],
        payload_euler_deg: [10.0, -5.0, 30.0],
        payload_rates_dps: [8.0, -5.0, 12.0],
        canopy_euler_deg: [-4.0, 6.0, 25.0],
        canopy_rates_dps: [-3.0, 4.0, 6.0],
        ..InitialState::default()
    };
    let mut plant = Plant::new(&p, &init, 0, 0.005).unwrap();
    let h0 = system_angular_momentum(&plant);
    let hw0 = plant.state().wheel_momentum_body_nms;
    plant.apply_payload_torque_command([0.3, -0.2, 0.35], true);
    fly(&mut plant, 10.0);
    let h1 = system_angular_momentum(&plant);
    let hw1 = plant.state().wheel_momentum_body_nms;
    assert!(
        (hw1 - hw0 - Vector3::new(-3.0, 2.0, -3.5)).norm() < 1e-9,
        "Δh_w = {}",
        hw1 - hw0
    );
    assert!(h0.norm() > 1.0, "|H| = {}", h0.norm());
    assert!((h1 - h0).norm() < 1e-8 * h0.norm(), "H {h0} → {h1}");
}

#[test]
fn wheel_torque_saturates_at_tau_max() {
    let (plant, log) = yaw_run(AttitudeActuatorKind::ReactionWheels, 5.0, 100.0);
    let i_zz = plant.model().payload_inertia[(2, 2)];
    for t in &log {
        assert_eq!(t.payload_control_torque_nm, [0.0, 0.0, 0.4]);
    }
    let s = plant.state();
    assert!((s.wheel_momentum_body_nms.z + 0.4 * 20.0).abs() < 1e-9);
    assert!((s.omega_payload_body_radps.z - 0.4 * 20.0 / i_zz).abs() < 1e-9);
}

#[test]
fn wheel_momentum_saturates_at_h_max_and_recovers_when_the_demand_reverses() {
    let h_max = 1.0;
    let (mut plant, log) = yaw_run(AttitudeActuatorKind::ReactionWheels, 0.4, h_max);
    // h_rel = −(0.4·t)(1 + I_w/I_zz) reaches −1 N·m·s near t = 2.0 s.
    let first = log
        .iter()
        .position(|t| t.payload_control_torque_nm[2] == 0.0)
        .expect("saturates");
    let t_sat = log[first].time_s;
    assert!((1.95..=2.05).contains(&t_sat), "saturated at {t_sat} s");
    let mut impulse = 0.0;
    for (k, t) in log.iter().enumerate() {
        let h = t.wheel_momentum_nms[2];
        // Overshoot at most the I_w·Δω_B of one step: 2.096·(0.4/8.33)·0.01 ≈ 1e-3.
        assert!(h >= -h_max - 1.1e-3, "sample {k}: h_rel = {h}");
        if k >= first {
            assert_eq!(t.payload_control_torque_nm[2], 0.0, "sample {k}");
        }
        if k + 1 < log.len() {
            impulse += t.payload_control_torque_nm[2] * 0.01;
        }
    }
    // h_w = −Σ τ·Δt exactly (the realised torque is held over each step).
    let hz = plant.state().wheel_momentum_body_nms.z;
    assert!((hz + impulse).abs() < 1e-12, "h_w,z {hz} vs −∫τ {}", -impulse);
    // Reversing the demand unloads the wheel at once.
    plant.apply_payload_torque_command([0.0, 0.0, -0.2], true);
    assert_eq!(plant.payload_control_torque_nm(), [0.0, 0.0, -0.2]);
    // Invalid or non-finite demands hold zero.
    plant.apply_payload_torque_command([0.0, 0.0, 0.3], false);
    assert_eq!(plant.payload_torque_demand_nm(), [0.0; 3]);
    plant.apply_payload_torque_command([f64::NAN, 0.0, 0.3], true);
    assert_eq!(plant.payload_torque_demand_nm(), [0.0; 3]);
}

#[test]
fn halving_the_step_converges_with_wheels() {
    let run = |dt: f64| {
        let mut plant = Plant::new(
            &with_kind(AttitudeActuatorKind::ReactionWheels),
            &golden_initial(),
            0,
            dt,
        )
        .unwrap();
        plant.apply_payload_torque_command([0.2, -0.3, 0.35], true);
        fly(&mut plant, 10.0);
        plant.state().to_vector()
    };
    let a = run(0.02);
    let b = run(0.01);
    let c = run(0.005);
    let e1 = (a - b).norm();
    let e2 = (b - c).norm();
    assert!(e2 < 1e-6, "dt 0.01 vs 0.005: {e2}");
    assert!(e1 / e2 > 10.0, "error ratio {} (RK4: 16)", e1 / e2);
}
