//! The attitude law's discrete design checked: pole radii of the thesis' and our gains,
//! disturbance rejection, signs, saturation, non-finite inputs.

#![allow(clippy::unwrap_used)]

use super::*;

/// The PD core of the law for `p`.
fn payload_torque_command(p: &AttitudeLawParams, euler: [f32; 3], omega: [f32; 3]) -> AttitudeCommandOut {
    AttitudeLaw::from_checked(p).pd_torque(euler, omega)
}
use nalgebra::{Matrix2, Matrix3, Vector2};

const INERTIA: f64 = 8.33;
const K_PEND: f64 = 200.0 * 1.352 * 0.31;
const DT: f64 = 0.01;

/// Exact ZOH of I·θ̈ = τ − k_p·θ: (Φ, Γ).
fn zoh(inertia: f64, k_pend: f64, dt: f64) -> (Matrix2<f64>, Vector2<f64>) {
    let w2 = k_pend / inertia;
    if w2 > 0.0 {
        let w = w2.sqrt();
        let (s, c) = ((w * dt).sin(), (w * dt).cos());
        (
            Matrix2::new(c, s / w, -w * s, c),
            Vector2::new((1.0 - c) / (w2 * inertia), s / (w * inertia)),
        )
    } else {
        (
            Matrix2::new(1.0, dt, 0.0, 1.0),
            Vector2::new(dt * dt / (2.0 * inertia), dt / inertia),
        )
    }
}

/// Largest closed-loop pole radius: (a) no delay, (b) one extra tick of delay.
fn pole_radius(inertia: f64, k_pend: f64, dt: f64, kp: f64, kd: f64) -> (f64, f64) {
    let (phi, gam) = zoh(inertia, k_pend, dt);
    let k = nalgebra::RowVector2::new(kp, kd);
    let a = phi - gam * k;
    let ra = a
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re.hypot(z.im))
        .fold(0.0, f64::max);
    let b = Matrix3::new(
        phi[(0, 0)],
        phi[(0, 1)],
        gam[0],
        phi[(1, 0)],
        phi[(1, 1)],
        gam[1],
        -kp,
        -kd,
        0.0,
    );
    let rb = b
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re.hypot(z.im))
        .fold(0.0, f64::max);
    (ra, rb)
}

fn gains(p: &AttitudeLawParams, axis: usize) -> (f64, f64) {
    (f64::from(p.kp_nm_per_rad[axis]), f64::from(p.kd_nms_per_rad[axis]))
}

#[test]
fn presets_validate_and_default_is_off() {
    for p in [
        AttitudeLawParams::default(),
        AttitudeLawParams::thesis_reaction_wheels(),
        AttitudeLawParams::thesis_ideal_torque(),
        AttitudeLawParams::discrete_ideal_torque(),
        AttitudeLawParams::fast_loop_ideal_torque(),
    ] {
        assert!(p.validate().is_ok());
    }
    let p = AttitudeLawParams::default();
    assert_eq!(p.actuator, AttitudeActuator::None);
    let out = payload_torque_command(&p, [0.1, 0.2, 0.3], [0.1, 0.1, 0.1]);
    assert_eq!(out.torque_payload_body_nm, [0.0; 3]);
    assert!(out.valid && !out.saturated);
    let bad = AttitudeLawParams {
        max_torque_nm: [36.0, 0.0, 36.0],
        ..Default::default()
    };
    assert_eq!(bad.validate().map_err(|e| e.key), Err("fsw.attitude.max_torque_nm"));
    let bad = AttitudeLawParams {
        kd_nms_per_rad: [f32::NAN; 3],
        ..Default::default()
    };
    assert_eq!(bad.validate().map_err(|e| e.key), Err("fsw.attitude.kd_nms_per_rad"));
}

#[test]
fn thesis_ideal_torque_gains_are_unstable_at_100_and_200_hz() {
    let p = AttitudeLawParams::thesis_ideal_torque();
    for axis in 0..2 {
        let (kp, kd) = gains(&p, axis);
        let (ra, rb) = pole_radius(INERTIA, K_PEND, DT, kp, kd);
        assert!(ra > 1.0 && rb > 1.0, "axis {axis}: {ra} {rb}");
        let (ra200, _) = pole_radius(INERTIA, K_PEND, 0.005, kp, kd);
        assert!(ra200 > 1.0, "axis {axis} at 200 Hz: {ra200}");
    }
    let (ra, rb) = pole_radius(INERTIA, K_PEND, DT, 18000.0, 18000.0);
    assert!((ra - 20.70).abs() < 0.05 && (rb - 4.66).abs() < 0.05, "{ra} {rb}");
    // Yaw 1000/1000: marginal without delay, unstable with it.
    let (kp, kd) = gains(&p, 2);
    let (ra, rb) = pole_radius(INERTIA, 0.0, DT, kp, kd);
    assert!(ra < 1.0 && rb > 1.0, "yaw: {ra} {rb}");
}

#[test]
fn thesis_reaction_wheel_gains_are_stable_but_slow() {
    let p = AttitudeLawParams::thesis_reaction_wheels();
    for axis in 0..3 {
        let (kp, kd) = gains(&p, axis);
        let kpend = if axis < 2 { K_PEND } else { 0.0 };
        let (ra, rb) = pole_radius(INERTIA, kpend, DT, kp, kd);
        assert!(ra < 1.0 && rb < 1.0 && ra > 0.999, "axis {axis}: {ra} {rb}");
    }
}

#[test]
fn discrete_design_poles_inside_unit_circle_with_and_without_delay() {
    let p = AttitudeLawParams::discrete_ideal_torque();
    for axis in 0..3 {
        let (kp, kd) = gains(&p, axis);
        let kpend = if axis < 2 { K_PEND } else { 0.0 };
        let (ra, rb) = pole_radius(INERTIA, kpend, DT, kp, kd);
        assert!(ra < 0.9 && rb < 0.9, "axis {axis}: {ra} {rb}");
        // Robust to the inertia seen by the law (own CM .. about the joint).
        for inertia in [6.0, 27.5] {
            let (ra, rb) = pole_radius(inertia, kpend, DT, kp, kd);
            assert!(ra < 1.0 && rb < 1.0, "axis {axis}, I {inertia}: {ra} {rb}");
        }
    }
    let (ra, rb) = pole_radius(INERTIA, K_PEND, DT, 12000.0, 450.0);
    assert!((ra - 0.729).abs() < 2e-3 && (rb - 0.872).abs() < 2e-3, "{ra} {rb}");
    // Gain margin in the delayed loop: ×1.4 stable, ×1.55 not.
    let (_, rb) = pole_radius(INERTIA, K_PEND, DT, 1.4 * 12000.0, 1.4 * 450.0);
    assert!(rb < 1.0, "{rb}");
    let (_, rb) = pole_radius(INERTIA, K_PEND, DT, 1.55 * 12000.0, 1.55 * 450.0);
    assert!(rb > 1.0, "{rb}");
}

#[test]
fn fast_loop_design_poles_at_200_hz() {
    let p = AttitudeLawParams::fast_loop_ideal_torque();
    let dt = 1.0 / f64::from(interfaces::rates::ATTITUDE_FAST_RATE_HZ);
    assert!((dt - 0.005).abs() < 1e-12);
    for axis in 0..3 {
        let (kp, kd) = gains(&p, axis);
        let kpend = if axis < 2 { K_PEND } else { 0.0 };
        let (ra, rb) = pole_radius(INERTIA, kpend, dt, kp, kd);
        assert!(ra < 0.99 && rb < 0.99, "axis {axis}: {ra} {rb}");
        for inertia in [6.0, 27.5] {
            let (ra, _) = pole_radius(inertia, kpend, dt, kp, kd);
            assert!(ra < 1.0, "axis {axis}, I {inertia}: {ra}");
        }
    }
    let (ra, rb) = pole_radius(INERTIA, K_PEND, dt, 30000.0, 1500.0);
    assert!((ra - 0.892).abs() < 2e-3 && (rb - 0.978).abs() < 2e-3, "{ra} {rb}");
}

/// Peak |ω| of one axis after a torque step `d` at t = 0 (the law at `law_dt` on exact
/// samples, the plant on 20 substeps of it), over 1 s.
fn step_kick_peak_rate(p: &AttitudeLawParams, law_dt: f64, d: f64) -> f64 {
    let (phi, gam) = zoh(INERTIA, K_PEND, law_dt / 20.0);
    let mut x = Vector2::new(0.0, 0.0);
    let mut peak = 0.0f64;
    for _ in 0..(1.0 / law_dt).round() as usize {
        let euler = [0.0, (f64::from(p.theta_desired_rad) + x[0]) as f32, 0.0];
        let tau = payload_torque_command(p, euler, [0.0, x[1] as f32, 0.0]).torque_payload_body_nm[1];
        for _ in 0..20 {
            x = phi * x + gam * (f64::from(tau) + d);
            peak = peak.max(x[1].abs());
        }
    }
    peak
}

#[test]
fn a_gust_torque_step_kicks_the_rate_for_one_period() {
    // 3 N·m at once: the rate grows d·T/I before the law can answer.
    let tick = step_kick_peak_rate(&AttitudeLawParams::discrete_ideal_torque(), DT, 3.0);
    let fast = step_kick_peak_rate(&AttitudeLawParams::fast_loop_ideal_torque(), 0.005, 3.0);
    let first_period = |dt: f64| 3.0 * dt / INERTIA;
    assert!(tick > first_period(DT) && tick < 1.6 * first_period(DT), "{tick}");
    assert!(fast > first_period(0.005) && fast < 1.2 * first_period(0.005), "{fast}");
    // 3.6 → 1.8 mrad/s for the first period; the tick design overshoots on top.
    assert!(fast < 0.5 * tick, "{fast} vs {tick}");
}

/// Fly one axis of I·θ̈ = τ − k_p·θ + d at 200 Hz (finer than the law) with the law at
/// 100 Hz, optionally delayed one tick; returns the history (t, θ, ω, τ).
fn fly_axis(
    p: &AttitudeLawParams,
    axis: usize,
    delay: bool,
    dist: impl Fn(f64) -> f64,
    t_end: f64,
) -> std::vec::Vec<(f64, f64, f64, f64, bool)> {
    let kpend = if axis < 2 { K_PEND } else { 0.0 };
    let (phi, gam) = zoh(INERTIA, kpend, DT / 2.0);
    let theta_d = [f64::from(p.phi_desired_rad), f64::from(p.theta_desired_rad), 0.0];
    let td = theta_d.get(axis).copied().unwrap_or(0.0);
    // x = deviation from the desired attitude; the pendulum equilibrium is Θ_d.
    let mut x = Vector2::new(0.0, 0.0);
    let mut pending = 0.0f32;
    let mut hist = std::vec::Vec::new();
    let n = (t_end / DT) as usize;
    for k in 0..n {
        let t = k as f64 * DT;
        let mut euler = [0.0f32; 3];
        let mut omega = [0.0f32; 3];
        euler[1] = p.theta_desired_rad;
        euler[axis] = (td + x[0]) as f32;
        omega[axis] = x[1] as f32;
        let out = payload_torque_command(p, euler, omega);
        let now = out.torque_payload_body_nm[axis];
        let tau = if delay {
            core::mem::replace(&mut pending, now)
        } else {
            now
        };
        for sub in 0..2 {
            let ts = t + sub as f64 * DT / 2.0;
            // Disturbance held over the substep, like the torque.
            x = phi * x + gam * (f64::from(tau) + dist(ts));
        }
        hist.push((t + DT, x[0], x[1], f64::from(tau), out.saturated));
    }
    hist
}

extern crate std;

#[test]
fn constant_30_nm_disturbance_held_within_2_5_mrad() {
    let p = AttitudeLawParams::discrete_ideal_torque();
    for axis in 0..2 {
        for delay in [false, true] {
            let h = fly_axis(&p, axis, delay, |_| 30.0, 5.0);
            let last = h.last().copied().unwrap_or_default();
            // Static error d/(K_p + k_p) = 30/12083.8 = 2.483 mrad.
            assert!(
                (last.1 - 30.0 / (12000.0 + K_PEND)).abs() < 1e-5,
                "axis {axis}: {}",
                last.1
            );
            assert!(last.1.abs() <= 2.5e-3 && last.2.abs() < 1e-6, "axis {axis}: {last:?}");
            // The law carries K_p·e = 29.79 N·m, the pendulum the rest.
            assert!(
                (last.3 + 12000.0 * last.1).abs() < 0.01 && !last.4,
                "axis {axis}: {last:?}"
            );
            // A sudden 30 N·m step is answered with at most twice its size (60.2 N·m
            // with the delay), inside the 100 N·m bound: no saturation. (The gusts are
            // no steps: there the law stays under 36 N·m, `tests/estimation.rs`.)
            let peak = h.iter().fold(0.0f64, |a, s| a.max(s.3.abs()));
            assert!(peak <= 61.0 && h.iter().all(|s| !s.4), "axis {axis}: peak {peak}");
        }
    }
    // Yaw (K_p = 1000): 2 N·m → 2.0 mrad.
    let h = fly_axis(&p, 2, true, |_| 2.0, 5.0);
    let last = h.last().copied().unwrap_or_default();
    assert!((last.1 - 2.0e-3).abs() < 1e-5, "yaw: {last:?}");
}

#[test]
fn gust_torque_30_nm_at_1_radps_meets_pointing_and_rate() {
    // Sinusoidal disturbance of the thesis' peak size at 1 rad/s (gust correlation
    // times are 10–35 s, Table 12.1): |θ| ≤ 2.5 mrad, |ω| ≤ 3 mrad/s, |τ| ≤ 36 N·m.
    let p = AttitudeLawParams::discrete_ideal_torque();
    for axis in 0..2 {
        let h = fly_axis(&p, axis, true, |t| 30.0 * t.sin(), 20.0);
        let max = |f: fn(&(f64, f64, f64, f64, bool)) -> f64| {
            h.iter()
                .filter(|s| s.0 > 2.0)
                .map(f)
                .fold(0.0, |a: f64, b| a.max(b.abs()))
        };
        let (th, om, tq) = (max(|s| s.1), max(|s| s.2), max(|s| s.3));
        std::eprintln!("axis {axis}: |θ−θd| {th:.6} rad, |ω| {om:.6} rad/s, |τ| {tq:.3} N·m");
        assert!(th <= 2.5e-3 && om <= 3e-3 && tq <= 36.0, "axis {axis}: {th} {om} {tq}");
    }
}

#[test]
fn positive_errors_and_rates_give_negative_torque() {
    let p = AttitudeLawParams::discrete_ideal_torque();
    let th_d = p.theta_desired_rad;
    let at_rest = payload_torque_command(&p, [0.0, th_d, 0.0], [0.0; 3]);
    assert_eq!(at_rest.torque_payload_body_nm, [0.0; 3]);
    let t = payload_torque_command(&p, [1e-3, th_d + 1e-3, 1e-3], [0.0; 3]).torque_payload_body_nm;
    assert!(
        (t[0] + 12.0).abs() < 1e-3 && (t[1] + 12.0).abs() < 1e-3 && (t[2] + 1.0).abs() < 1e-3,
        "{t:?}"
    );
    let t = payload_torque_command(&p, [0.0, th_d, 0.0], [0.01, -0.01, 0.01]).torque_payload_body_nm;
    assert!(
        (t[0] + 4.5).abs() < 1e-3 && (t[1] - 4.5).abs() < 1e-3 && (t[2] + 1.65).abs() < 1e-3,
        "{t:?}"
    );
    // Pitch at zero is above θ_d = −0.0366: pitch down (negative torque).
    let t = payload_torque_command(&p, [0.0; 3], [0.0; 3]).torque_payload_body_nm;
    assert!(t[1] < 0.0 && (t[1] + 100.0).abs() < 1e-3, "{t:?}");
}

#[test]
fn yaw_error_is_wrapped() {
    let p = AttitudeLawParams {
        psi_desired_rad: -3.13,
        ..AttitudeLawParams::discrete_ideal_torque()
    };
    // ψ = 3.13 is 23 mrad *behind* ψ_d = −3.13 across ±π: positive torque.
    let t = payload_torque_command(&p, [0.0, p.theta_desired_rad, 3.13], [0.0; 3]).torque_payload_body_nm;
    let e = wrap_pi(3.13 - -3.13);
    assert!(e < 0.0 && e > -0.03 && (t[2] - 1000.0 * -e).abs() < 0.01, "{e} {t:?}");
}

#[test]
fn reaction_wheels_saturate_at_0_4_nm() {
    let p = AttitudeLawParams::thesis_reaction_wheels();
    let out = payload_torque_command(&p, [1.0, -5.0, 0.0], [0.0; 3]);
    assert_eq!(out.torque_payload_body_nm[0], -0.4);
    assert_eq!(out.torque_payload_body_nm[1], 0.4);
    assert!(out.saturated);
    let out = payload_torque_command(&p, [0.1, p.theta_desired_rad, 0.0], [0.0; 3]);
    assert!((out.torque_payload_body_nm[0] + 0.05).abs() < 1e-6 && !out.saturated);
}

#[test]
fn non_finite_input_gives_zero_torque() {
    let p = AttitudeLawParams::discrete_ideal_torque();
    for (e, w) in [
        ([f32::NAN, 0.0, 0.0], [0.0; 3]),
        ([0.0; 3], [0.0, f32::INFINITY, 0.0]),
        ([0.0, 0.0, f32::NEG_INFINITY], [0.0; 3]),
    ] {
        let out = payload_torque_command(&p, e, w);
        assert_eq!(out.torque_payload_body_nm, [0.0; 3]);
        assert!(!out.valid && !out.saturated);
    }
    // Unlimited thesis gains stay finite.
    let out = payload_torque_command(&AttitudeLawParams::thesis_ideal_torque(), [1.0; 3], [1.0; 3]);
    assert!(out.torque_payload_body_nm.iter().all(|t| t.is_finite()) && !out.saturated);
}

/// `landing_site_camera`'s yaw-only pointing on the reaction wheels (K_p = 1 N·m/rad,
/// K_d = 4 N·m·s/rad, no roll or pitch torque: the suspension pendulum is left to hang, the
/// wheels would only store the momentum of its steady offsets): the yaw loop is stable at
/// 100 Hz with and without a tick of delay, ω_n = √(K_p/I) = 0.35 rad/s, ζ = K_d/(2√(K_p·I))
/// = 0.69; 20° of bearing error asks 0.35 N·m, within the wheels' 0.4 N·m.
#[test]
fn target_pointing_yaw_gains_are_stable_and_within_the_wheel_torque() {
    let (ra, rb) = pole_radius(INERTIA, 0.0, DT, 1.0, 4.0);
    assert!(ra < 1.0 && rb < 1.0, "{ra} {rb}");
    let zeta = 4.0 / (2.0 * (1.0 * INERTIA).sqrt());
    assert!((zeta - 0.693).abs() < 1e-3, "{zeta}");
    assert!(1.0 * 20f64.to_radians() < 0.4);
}

/// The pointing bearing: from North towards East, towards the target; held within the
/// hold radius and on a non-finite position; `None` with nothing to hold.
#[test]
fn the_pointing_bearing_looks_at_the_target_and_holds_overhead() {
    use core::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let b = |p: [f32; 2], held| bearing_to_target_rad(p, [1000.0, -500.0], 30.0, held);
    assert!((b([0.0, -1500.0], None).unwrap() - FRAC_PI_4).abs() < 1e-6);
    assert!((b([1000.0, 0.0], None).unwrap() + FRAC_PI_2).abs() < 1e-6);
    assert!((b([2000.0, -500.0], None).unwrap().abs() - PI).abs() < 1e-6);
    assert_eq!(b([990.0, -480.0], Some(0.25)), Some(0.25));
    assert_eq!(b([990.0, -480.0], None), None);
    assert_eq!(b([f32::NAN, 0.0], Some(-1.0)), Some(-1.0));
}

/// The law turns the payload towards the ψ_d it is given (a bearing of 90° with the
/// payload at 80°: positive yaw torque), and reports that ψ_d; without one, the parameter's.
#[test]
fn the_law_yaws_towards_a_given_bearing() {
    let p = AttitudeLawParams {
        kp_nm_per_rad: [0.0, 0.0, 1.0],
        kd_nms_per_rad: [0.0, 0.0, 4.0],
        max_torque_nm: [0.4; 3],
        point_at_target: true,
        ..AttitudeLawParams::thesis_reaction_wheels()
    };
    p.validate().unwrap();
    let law = AttitudeLaw::from_checked(&p);
    let payload = PayloadAttitudeEstimate {
        euler_rad: Some([0.0, -0.0366, 80f32.to_radians()]),
        gyro_filtered_radps: Some([0.0; 3]),
        gyro_radps: None,
        gyro_bias_radps: [0.0; 3],
    };
    let out = law.step(&payload, Some(90f32.to_radians()));
    assert!(out.valid);
    let tau = out.torque_payload_body_nm;
    assert!((tau[2] - 10f32.to_radians()).abs() < 1e-5, "{tau:?}");
    assert_eq!((tau[0], tau[1]), (0.0, 0.0));
    assert_eq!(out.psi_desired_rad, 90f32.to_radians());
    let out = law.step(&payload, None);
    assert_eq!(out.psi_desired_rad, 0.0);
    assert!(out.torque_payload_body_nm[2] < -0.4 + 1e-6);
}

/// Pointing needs an actuator.
#[test]
fn pointing_without_an_actuator_is_refused() {
    let p = AttitudeLawParams {
        point_at_target: true,
        ..AttitudeLawParams::default()
    };
    assert_eq!(p.validate().unwrap_err().key, "fsw.attitude.point_at_target");
    let p = AttitudeLawParams {
        pointing_hold_radius_m: -1.0,
        ..AttitudeLawParams::default()
    };
    assert_eq!(p.validate().unwrap_err().key, "fsw.attitude.pointing_hold_radius_m");
}
