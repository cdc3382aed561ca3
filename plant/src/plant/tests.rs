use super::eval::{same_bits, EVAL_KEY_LEN};
use super::point_mass::{point_mass_acceleration, point_mass_kg, WindAxes};
use super::*;
use crate::actuators::{LEFT, RIGHT};
use crate::attitude::AttitudeActuatorKind;
use crate::model::STATE_LEN;
use crate::params::WindApplication;

/// Point-mass parameters with `bank_profile` and no wind.
fn point_mass_params(bank_profile: &[(f64, f64)]) -> PlantParams {
    let mut p = PlantParams {
        dynamics: Dynamics::PointMass,
        wind_application: WindApplication::Advective,
        ..PlantParams::default()
    };
    p.actuators.ideal_actuators = true;
    p.point_mass.bank_profile = bank_profile
        .iter()
        .map(|&(start_time_s, bank_deg)| crate::params::BankStep { start_time_s, bank_deg })
        .collect();
    p
}

fn fly_point_mass(p: &PlantParams, dt_s: f64, until_s: f64) -> Plant {
    let mut plant = Plant::new(p, &InitialState::default(), 1, dt_s).unwrap();
    while plant.time_s() < until_s - 0.5 * dt_s {
        assert!(!plant.step().unwrap());
    }
    plant
}

#[test]
fn point_mass_acceleration_is_eq_3_9() {
    let p = point_mass_params(&[(0.0, 35.0)]);
    let m = point_mass_kg(&p);
    let g = p.environment.gravity_mps2;
    for (speed, gamma_deg, chi_deg) in [(18.0, -25.0, 30.0), (12.0, -40.0, -120.0), (25.0, 10.0, 170.0)] {
        let (gamma, chi) = (f64::to_radians(gamma_deg), f64::to_radians(chi_deg));
        let v = Vector3::new(gamma.cos() * chi.cos(), gamma.cos() * chi.sin(), -gamma.sin()) * speed;
        let mut x = fly_point_mass(&p, 0.01, 0.0).state;
        x.velocity_ned_mps = v;
        let axes = WindAxes::new(&v);
        assert!((axes.gamma_rad() - gamma).abs() < 1e-12 && (axes.chi_rad() - chi).abs() < 1e-12);
        let (a, rho) = point_mass_acceleration(&p, 35f64.to_radians(), &x, &axes);
        let q_s = 0.5 * rho * speed * speed * p.geometry.canopy_area_m2;
        let (lift, drag) = (q_s * 0.5825, q_s * 0.2783);
        let phi = 35f64.to_radians();
        // 3.9 as printed.
        let v_dot = -(drag + m * g * gamma.sin()) / m;
        let gamma_dot = (lift * phi.cos() - m * g * gamma.cos()) / (m * speed);
        let chi_dot = lift * phi.sin() / (m * speed * gamma.cos());
        assert!((a.dot(&axes.x_w) - v_dot).abs() < 1e-12);
        assert!((-a.dot(&axes.z_w) / speed - gamma_dot).abs() < 1e-12);
        assert!((a.dot(&axes.y_w) / (speed * gamma.cos()) - chi_dot).abs() < 1e-12);
    }
}

#[test]
fn point_mass_glides_at_its_steady_state_and_reports_wind_axes() {
    let p = point_mass_params(&[]);
    let plant = fly_point_mass(&p, 0.01, 600.0);
    let x = plant.state();
    let axes = WindAxes::new(&x.velocity_ned_mps);
    // Steady glide of 3.9: tan γ = −C_D/C_L and L = m·g·cos γ.
    let gamma_ss = -(0.2783f64 / 0.5825).atan();
    let rho = crate::environment::density_kg_m3(&p.environment, x.altitude_m());
    let speed_ss = (2.0 * point_mass_kg(&p) * p.environment.gravity_mps2 * gamma_ss.cos()
        / (rho * p.geometry.canopy_area_m2 * 0.5825))
        .sqrt();
    assert!(
        (axes.gamma_rad() - gamma_ss).abs() < 0.5f64.to_radians(),
        "γ {}",
        axes.gamma_rad().to_degrees()
    );
    assert!(
        (axes.speed_mps / speed_ss - 1.0).abs() < 0.01,
        "V {} vs {speed_ss}",
        axes.speed_mps
    );
    // Body = wind axes, α = β = 0, no turn.
    assert_eq!(x.euler_canopy_rad, Vector3::new(0.0, axes.gamma_rad(), axes.chi_rad()));
    assert_eq!(x.euler_payload_rad, x.euler_canopy_rad);
    assert!(x.omega_canopy_body_radps.norm() < 1e-3);
    assert_eq!(plant.diagnostics().alpha_rad, 0.0);
    assert!(x.position_ned_m.y.abs() < 1e-9);
}

#[test]
fn point_mass_descent_matches_an_independent_integration_of_3_9() {
    // A separate RK4 integration of 3.9 in (x, h, V_a, γ_a) with Δt = 0.05 s (Python,
    // same mass, area, C_L, C_D, density and g, from [10, 0, 3] m/s at 40 km) lands
    // after 8261.55 s, 83.7092 km downrange, at 3.0303 m/s down and 6.3486 m/s along.
    let p = point_mass_params(&[]);
    let mut plant = Plant::new(&p, &InitialState::default(), 1, 0.005).unwrap();
    while !plant.step().unwrap() {}
    let td = plant.touchdown().unwrap();
    let v = td.state.velocity_ned_mps;
    assert!((td.time_s - 8261.55).abs() < 0.5, "descent {} s", td.time_s);
    assert!(
        (td.state.position_ned_m.x - 83_709.2).abs() < 5.0,
        "range {}",
        td.state.position_ned_m.x
    );
    assert!(
        (v.z - 3.0303).abs() < 1e-3 && (v.x - 6.3486).abs() < 1e-3,
        "touchdown {v:?}"
    );
}

#[test]
fn point_mass_bank_turns_mirror_and_converge_when_the_step_halves() {
    let right = fly_point_mass(&point_mass_params(&[(100.0, 50.0), (300.0, 0.0)]), 0.01, 400.0);
    let left = fly_point_mass(&point_mass_params(&[(100.0, -50.0), (300.0, 0.0)]), 0.01, 400.0);
    let (r, l) = (right.state(), left.state());
    assert!(
        r.position_ned_m.y > 100.0,
        "a right bank turns right: east {}",
        r.position_ned_m.y
    );
    assert!((r.position_ned_m.y + l.position_ned_m.y).abs() < 1e-9);
    assert!((r.position_ned_m.x - l.position_ned_m.x).abs() < 1e-9);
    assert!((r.position_ned_m.z - l.position_ned_m.z).abs() < 1e-9);
    // In the bank: χ̇ of 3.9 is reported as the yaw rate, and the point mass descends
    // faster than straight (the rise of the ch. 13 predicted error comes from this).
    let mid = fly_point_mass(&point_mass_params(&[(100.0, 50.0)]), 0.01, 200.0);
    let straight = fly_point_mass(&point_mass_params(&[]), 0.01, 200.0);
    let x = mid.state();
    assert_eq!(x.euler_canopy_rad.x, 50f64.to_radians());
    let axes = WindAxes::new(&x.velocity_ned_mps);
    let rho = mid.diagnostics().density_kg_m3;
    let lift = 0.5 * rho * axes.speed_mps.powi(2) * mid.model().params().geometry.canopy_area_m2 * 0.5825;
    let chi_dot =
        lift * 50f64.to_radians().sin() / (point_mass_kg(mid.model().params()) * axes.speed_mps * axes.cos_gamma);
    let psi_dot = crate::model::euler_rates(&x.euler_canopy_rad, &x.omega_canopy_body_radps).z;
    assert!((psi_dot / chi_dot - 1.0).abs() < 1e-9, "ψ̇ {psi_dot} vs χ̇ {chi_dot}");
    let straight_axes = WindAxes::new(&straight.state().velocity_ned_mps);
    assert!(axes.speed_mps > 1.1 * straight_axes.speed_mps);
    assert!(axes.gamma_rad() < straight_axes.gamma_rad() - 5f64.to_radians());
    // Halving the step changes the turned trajectory by less than a millimetre.
    let half = fly_point_mass(&point_mass_params(&[(100.0, 50.0), (300.0, 0.0)]), 0.005, 400.0);
    let d = (half.state().position_ned_m - r.position_ned_m).norm();
    assert!(d < 1e-3, "step halving moved the point by {d} m");
}

/// Fly 3000 plant steps in gusts and drift wind with an ideal payload torque, each held
/// input (both voltages, δa, δs, each torque axis) changing on its own at random steps;
/// with `cached` false the step-end evaluation is forgotten before every step.
fn fly(ideal_actuators: bool, cached: bool) -> Plant {
    let mut p = PlantParams::default();
    p.gust_wind.enabled = true;
    p.drift_wind.enabled = true;
    p.actuators.ideal_actuators = ideal_actuators;
    p.attitude_actuator.kind = AttitudeActuatorKind::IdealTorque;
    let mut plant = Plant::new(&p, &InitialState::default(), 7, 0.005).unwrap();
    let mut lcg: u64 = 12345;
    let mut draw = || {
        lcg = lcg.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (lcg >> 33) as f64 / f64::from(1u32 << 31)
    };
    let mut command = interfaces::ActuatorCommand {
        valid: true,
        ..Default::default()
    };
    let mut torque = [0.0; 3];
    for _ in 0..3000 {
        // Each input changes with probability 0.2 on a step, independently of the others.
        let change = |value: &mut f32, scale: f64, u: f64, v: f64| {
            if u < 0.2 {
                *value = ((v - 0.5) * scale) as f32;
            }
        };
        change(&mut command.motor_voltage_v[LEFT], 0.2, draw(), draw());
        change(&mut command.motor_voltage_v[RIGHT], 0.2, draw(), draw());
        change(&mut command.delta_a_m, 0.2, draw(), draw());
        change(&mut command.delta_s_m, 0.1, draw(), draw());
        for axis in &mut torque {
            if draw() < 0.2 {
                *axis = (draw() - 0.5) * 4.0;
            }
        }
        plant.apply_command(&command);
        plant.apply_payload_torque_command(torque, true);
        if !cached {
            plant.step_end_eval = None;
        }
        plant.step().unwrap();
    }
    plant
}

#[test]
fn the_step_end_evaluation_is_reused_only_where_it_changes_nothing() {
    for ideal_actuators in [false, true] {
        let with_cache = fly(ideal_actuators, true);
        let without = fly(ideal_actuators, false);
        let a = with_cache.state().to_vector();
        let b = without.state().to_vector();
        assert!(
            a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()),
            "ideal_actuators = {ideal_actuators}: the cache changed the flight"
        );
        assert_eq!(with_cache.diagnostics(), without.diagnostics());
        if !ideal_actuators {
            // The motors moved, so the voltages reached the dynamics.
            assert!(with_cache.state().pulley_angle_rad.iter().all(|&a| a != 0.0));
        }
    }
}

#[test]
fn the_key_tells_inputs_apart_bit_for_bit() {
    let mut a = [0.0; EVAL_KEY_LEN];
    let b = a;
    assert!(same_bits(&a, &b));
    a[STATE_LEN + 8] = -0.0;
    assert!(!same_bits(&a, &b));
    a[STATE_LEN + 8] = f64::NAN;
    assert!(!same_bits(&a, &a));
}
