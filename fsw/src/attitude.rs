//! Payload attitude law: PD on the payload Euler angles and filtered body rates
//! (thesis §12.5.2 eq. 12.55, §12.6 eq. 12.56–12.57), with a discrete-time design for the
//! 100 Hz fsw tick.
//!
//! **Law and signs.** The thesis PD acts on Euler-angle errors and the filtered *body*
//! rates [p, q, r] (not Euler-angle rates), desired rates zero. 12.56 gives the torque on the
//! payload, M_c = −(k·(Θ − Θ_d) + c·(ω − ω_d)), summed into the payload moment equation B3
//! (12.57): a positive roll error gives a negative roll torque. 12.55 writes the reaction
//! wheel command τ_d with a plus sign: it is the torque on the wheels, whose reaction on the
//! payload is −τ_d (12.39–12.40), the same payload torque as 12.56. This module always
//! returns the torque on the payload, in the payload body frame; a wheel driver commands
//! −`torque_payload_body_nm`. The yaw error is wrapped to (−π, π]. Euler angles
//! [φ, θ, ψ] are 3-2-1 (G → payload body), as in `interfaces::AttitudeSample`.
//! θ_d = −0.0366 rad is the payload's ballistic equilibrium pitch (§12.5.2).
//!
//! **Why the thesis ideal-torque gains cannot be flown.** Per axis, I·θ̈ = τ − k_p·θ + d with
//! I = 8.33 kg·m² (the 0.5 m cube of 200 kg), k_p = m·g·R_B = 200·1.352·0.31 = 83.8 N·m/rad
//! for roll and pitch (suspension pendulum, ω_p = 3.17 rad/s), 0 for yaw. With k = c = 18000
//! the continuous poles are ≈ −1 and −2160 rad/s. Discretised with a zero-order hold over
//! T (Φ = e^(A·T), Γ = ∫e^(A·s)B ds) and the law evaluated on the samples:
//! (a) command computed at t_k from the samples at t_k and held over [t_k, t_k+1) (the SIL
//!     lockstep): poles eig(Φ − Γ·K);
//! (b) plus one tick of computation delay, u_k = −K·x_{k−1}: poles eig([[Φ, Γ], [−K, 0]]).
//! The thesis roll gains give a largest pole radius of 20.7 (a) and 4.66 (b) at 100 Hz, still
//! 9.8 (a) at the fast loop's 200 Hz (|1 − c·T/I| < 1 needs T < 0.93 ms); the thesis yaw gains
//! (1000/1000) give 0.990 (a) but 1.098 (b). No rate in the system makes them stable, so
//! [`AttitudeLawParams::discrete_ideal_torque`] is a discrete redesign for the 100 Hz tick
//! that keeps the thesis' pointing requirement (|α_x|, |α_y| ≤ 2.5 mrad, rates ≤ 3 mrad/s,
//! peak torque ≤ 36 N·m). The thesis reaction-wheel gains (0.5/0.1/0.5) are stable but slow
//! (radius 0.9997) and limited to 0.4 N·m (12.52).
//!
//! **Discrete design (roll, pitch).** K_p = 12000 N·m/rad (the thesis' k2), so the static
//! stiffness K_p + k_p = 12084 N·m/rad holds the thesis' peak 30 N·m (12.61) as a constant
//! disturbance to 2.48 mrad; K_d = 450 N·m·s/rad minimises the largest pole radius over (a)
//! and (b) together: (a) z = 0.693 ± 0.226j (|z| = 0.729), (b) z = 0.615, 0.692 ± 0.531j
//! (|z| = 0.872). Gain margins (all gains scaled): ×3.7 in (a), ×1.48 in (b). Stable for
//! payload inertias 6–27.5 kg·m² (27.5 = I + m·R_B², rotation about the joint).
//! **Yaw:** K_p = 1000 (thesis k3, no pendulum), K_d = 165: (a) |z| = 0.899, (b) 0.875, gain
//! margin ×5.3 in (b). The torque is bounded at 100 N·m on every axis: an authority
//! bound for the acquisition of θ_d from a level start (the first seconds); in the gusts
//! after it the law stays below the thesis' 36 N·m bar by itself (asserted by the tests,
//! which the bound does not decide).
//! The camera angles follow the payload attitude (α ≈ attitude error for the 0.76 m camera
//! offset of 12.26), so these numbers assume attitude and rate knowledge well below a
//! milliradian: the thesis feeds the true Euler angles (§12.5.2); with the 1 deg attitude
//! noise of Table 13.1 no gain meets 2.5 mrad.
//!
//! **Why 100 Hz is not enough for the rate bar, and the fast loop.** The gust process of
//! §12.1 is interpolated linearly between knots 0.1 s apart, so the wind's rate, and with
//! it the apparent-mass and joint forces, jumps at every knot: the payload receives torque
//! steps of ≈ 1–3 N·m. Whatever the gains, a step grows the rate for a whole period before
//! the law answers, by d·T/I = 3.6 mrad/s for 3 N·m at 100 Hz, and the tick design then
//! rings at its 38 rad/s crossover (through the 27° lag of the 10 Hz low-pass): measured on
//! every plant step the payload rate peaks at 6.7 mrad/s in `gust_attitude`, over the
//! 3 mrad/s bar. With `fast_loop` the law runs on every payload gyro sample at
//! `interfaces::rates::ATTITUDE_FAST_RATE_HZ` = 200 Hz (the plant then steps at this rate), on the gyro rate
//! itself (`rate_input = gyro`: its white noise is 0.0045 mrad/s, the low-pass is not
//! needed against it); [`AttitudeLawParams::fast_loop_ideal_torque`] is the design for it:
//! K_d = 1500 N·m·s/rad (K_d·T/I = 0.90, close to deadbeat on the rate), K_p = 30000 N·m/rad
//! (static stiffness 30084 N·m/rad: the thesis' 30 N·m peak torque as a constant
//! disturbance is 1.0 mrad). Poles (T = 5 ms): (a) |z| = 0.892, (b) with a whole period of
//! delay 0.978; stable in (a) for payload inertias 6–27.5 kg·m². Yaw K_p = 1000, K_d = 300:
//! (a) 0.982, (b) 0.982.

use crate::guidance::wrap_pi;
use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};

/// Which actuator the law drives (selects nothing else: gains and limits are explicit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeActuator {
    /// Law off: zero torque.
    #[default]
    None,
    /// Three reaction wheels (§12.5); the wheel torque is −`torque_payload_body_nm`.
    ReactionWheels,
    /// Ideal external torque on the payload (§12.6, 12.57).
    IdealTorque,
}

/// Which payload rate the law's rate term uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeRateInput {
    /// The output of the gyro low-pass 12.25 (f_cut = `fsw.nav.gyro_cutoff_hz`), as the
    /// thesis' law 12.55–12.56 writes it.
    #[default]
    Filtered,
    /// The gyro samples themselves (bias-compensated). The 10 Hz low-pass lags 27° at the
    /// 30 rad/s the discrete loops cross over at; against noise it is not needed (the
    /// gyro's white noise σ_gv/√Δt is 0.0045 mrad/s at 200 Hz).
    Gyro,
}

/// Parameters of the payload attitude law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AttitudeLawParams {
    /// Actuator. Default `none` (law off).
    pub actuator: AttitudeActuator,
    /// \[rad\] desired payload roll φ_d. Default 0, range [−π, π].
    pub phi_desired_rad: f32,
    /// \[rad\] desired payload pitch θ_d (§12.5.2: equilibrium pitch). Default −0.0366, range [−π/2, π/2].
    pub theta_desired_rad: f32,
    /// \[rad\] desired payload yaw ψ_d. Default 0, range [−π, π].
    pub psi_desired_rad: f32,
    /// [N·m/rad] proportional gains k1..k3 (roll, pitch, yaw). Default: discrete design
    /// [12000, 12000, 1000], each in [0, 1e6].
    pub kp_nm_per_rad: [f32; 3],
    /// [N·m·s/rad] rate gains c1..c3 on the filtered body rates. Default: discrete design
    /// [450, 450, 165], each in [0, 1e6].
    pub kd_nms_per_rad: [f32; 3],
    /// [N·m] torque limit per axis (∞ = none). Default 100, each in (0, ∞].
    pub max_torque_nm: [f32; 3],
    /// Rate term input. Default `filtered` (12.55–12.56).
    pub rate_input: AttitudeRateInput,
    /// Run the law in the fast attitude loop: on every payload gyro sample at
    /// `interfaces::rates::ATTITUDE_FAST_RATE_HZ` (the harness then adds the attitude
    /// sub-ticks), not only once per fsw tick. Default false.
    pub fast_loop: bool,
}

impl Default for AttitudeLawParams {
    fn default() -> Self {
        Self {
            actuator: AttitudeActuator::None,
            ..Self::discrete_ideal_torque()
        }
    }
}

impl AttitudeLawParams {
    /// Thesis §12.5.2 (12.55): reaction wheels, k = c = [0.5, 0.1, 0.5], |τ| ≤ 0.4 N·m (12.52).
    #[must_use]
    pub fn thesis_reaction_wheels() -> Self {
        Self {
            actuator: AttitudeActuator::ReactionWheels,
            phi_desired_rad: 0.0,
            theta_desired_rad: -0.0366,
            psi_desired_rad: 0.0,
            kp_nm_per_rad: [0.5, 0.1, 0.5],
            kd_nms_per_rad: [0.5, 0.1, 0.5],
            max_torque_nm: [0.4; 3],
            rate_input: AttitudeRateInput::Filtered,
            fast_loop: false,
        }
    }

    /// Thesis §12.6 (12.56): ideal torque, k = c = [18000, 12000, 1000], no limit.
    /// Unstable at any sample rate of this system (see the module doc).
    #[must_use]
    pub fn thesis_ideal_torque() -> Self {
        Self {
            actuator: AttitudeActuator::IdealTorque,
            kp_nm_per_rad: [18000.0, 12000.0, 1000.0],
            kd_nms_per_rad: [18000.0, 12000.0, 1000.0],
            max_torque_nm: [f32::INFINITY; 3],
            ..Self::thesis_reaction_wheels()
        }
    }

    /// Our discrete design of 12.56 for the 100 Hz tick: K_p = [12000, 12000, 1000],
    /// K_d = [450, 450, 165], |τ| ≤ 100 N·m (poles in the module doc).
    #[must_use]
    pub fn discrete_ideal_torque() -> Self {
        Self {
            actuator: AttitudeActuator::IdealTorque,
            kp_nm_per_rad: [12000.0, 12000.0, 1000.0],
            kd_nms_per_rad: [450.0, 450.0, 165.0],
            max_torque_nm: [100.0; 3],
            ..Self::thesis_reaction_wheels()
        }
    }

    /// Our discrete design of 12.56 for the fast (200 Hz) attitude loop, on the gyro rate:
    /// K_p = [30000, 30000, 1000], K_d = [1500, 1500, 300], |τ| ≤ 100 N·m (module doc).
    #[must_use]
    pub fn fast_loop_ideal_torque() -> Self {
        Self {
            actuator: AttitudeActuator::IdealTorque,
            kp_nm_per_rad: [30000.0, 30000.0, 1000.0],
            kd_nms_per_rad: [1500.0, 1500.0, 300.0],
            max_torque_nm: [100.0; 3],
            rate_input: AttitudeRateInput::Gyro,
            fast_loop: true,
            ..Self::thesis_reaction_wheels()
        }
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use core::f32::consts::{FRAC_PI_2, PI};
        let a = self.phi_desired_rad;
        check("fsw.attitude.phi_desired_rad", a, a.abs() <= PI, "[-pi, pi]")?;
        let a = self.theta_desired_rad;
        check(
            "fsw.attitude.theta_desired_rad",
            a,
            a.abs() <= FRAC_PI_2,
            "[-pi/2, pi/2]",
        )?;
        let a = self.psi_desired_rad;
        check("fsw.attitude.psi_desired_rad", a, a.abs() <= PI, "[-pi, pi]")?;
        for k in self.kp_nm_per_rad {
            check("fsw.attitude.kp_nm_per_rad", k, (0.0..=1e6).contains(&k), "[0, 1e6]")?;
        }
        for k in self.kd_nms_per_rad {
            check("fsw.attitude.kd_nms_per_rad", k, (0.0..=1e6).contains(&k), "[0, 1e6]")?;
        }
        for t in self.max_torque_nm {
            check("fsw.attitude.max_torque_nm", t, t > 0.0, "(0, inf]")?;
        }
        Ok(())
    }
}

/// Output of the attitude law for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeCommandOut {
    /// [N·m] payload body frame, torque to apply to the payload (12.56–12.57). Zero when
    /// the law is off or the inputs are invalid.
    pub torque_payload_body_nm: [f32; 3],
    /// At least one axis was clipped to `max_torque_nm`.
    pub saturated: bool,
    /// The inputs were finite (false: zero torque).
    pub valid: bool,
}

/// Payload torque of the PD law 12.56: τ = −(k·(Θ − Θ_d) + c·ω), clipped per axis.
/// `euler_payload_rad` = [φ, θ, ψ] (3-2-1, G → payload body); `omega_payload_filtered_radps`
/// = [p, q, r] payload body rates after the low-pass filter (12.25).
#[must_use]
pub fn payload_torque_command(
    params: &AttitudeLawParams,
    euler_payload_rad: [f32; 3],
    omega_payload_filtered_radps: [f32; 3],
) -> AttitudeCommandOut {
    let finite = euler_payload_rad
        .iter()
        .chain(omega_payload_filtered_radps.iter())
        .all(|v| v.is_finite());
    let mut out = AttitudeCommandOut {
        torque_payload_body_nm: [0.0; 3],
        saturated: false,
        valid: finite,
    };
    if !finite || params.actuator == AttitudeActuator::None {
        return out;
    }
    let [phi, theta, psi] = euler_payload_rad;
    let err = [
        wrap_pi(phi - params.phi_desired_rad),
        theta - params.theta_desired_rad,
        wrap_pi(psi - params.psi_desired_rad),
    ];
    for (i, tau) in out.torque_payload_body_nm.iter_mut().enumerate() {
        let (Some(e), Some(w), Some(kp), Some(kd), Some(lim)) = (
            err.get(i),
            omega_payload_filtered_radps.get(i),
            params.kp_nm_per_rad.get(i),
            params.kd_nms_per_rad.get(i),
            params.max_torque_nm.get(i),
        ) else {
            continue;
        };
        // 12.56: M_c = −(k·(Θ − Θ_d) + c·(ω − ω_d)), ω_d = 0.
        let raw = -(kp * e + kd * w);
        let clipped = raw.clamp(-*lim, *lim);
        out.saturated |= clipped != raw;
        *tau = if clipped.is_finite() { clipped } else { 0.0 };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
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
}
