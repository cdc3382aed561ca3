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

pub mod params;
#[cfg(test)]
mod tests;

pub use params::{AttitudeActuator, AttitudeLawParams, AttitudeRateInput};

use crate::config::ConfigError;
use crate::math::wrap_pi;
use crate::nav::PayloadAttitudeEstimate;

/// Output of the attitude law for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeCommandOut {
    /// [N·m] payload body frame, torque to apply to the payload (12.56–12.57). Zero when
    /// the law is off or the inputs are invalid.
    pub torque_payload_body_nm: [f32; 3],
    /// At least one axis was clipped to `max_torque_nm`.
    pub saturated: bool,
    /// \[rad\] the yaw ψ_d the torque was computed for.
    pub psi_desired_rad: f32,
    /// The inputs were known and finite (false: zero torque).
    pub valid: bool,
}

impl AttitudeCommandOut {
    /// No torque: the law off or its inputs unknown.
    const NONE: Self = Self {
        torque_payload_body_nm: [0.0; 3],
        saturated: false,
        psi_desired_rad: 0.0,
        valid: false,
    };
}

/// \[rad\] The bearing ψ_d (from North, positive towards East, (−π, π]) from the
/// estimated position `position_ne_m` to the landing target `target_ne_m` (both \[m\]
/// North, East), which points the payload's x axis, and with it the camera's boresight
/// (docs/camera.md), at the target; `held` (the last bearing) while the target is within
/// `hold_radius_m` horizontally, where the bearing is ill-defined, or the position is not
/// finite. `None` only when there is nothing to hold yet.
#[must_use]
pub fn bearing_to_target_rad(
    position_ne_m: [f32; 2],
    target_ne_m: [f32; 2],
    hold_radius_m: f32,
    held: Option<f32>,
) -> Option<f32> {
    let d_n = target_ne_m[0] - position_ne_m[0];
    let d_e = target_ne_m[1] - position_ne_m[1];
    let distance_m = libm::hypotf(d_n, d_e);
    if distance_m.is_finite() && distance_m > hold_radius_m && distance_m > 0.0 {
        Some(libm::atan2f(d_e, d_n))
    } else {
        held
    }
}

/// The payload attitude law 12.56 with its parameters. Stateless (a PD on the current
/// estimate): the first step is like any other, [`AttitudeLaw::reset`] has nothing to clear.
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeLaw {
    params: AttitudeLawParams,
}

impl AttitudeLaw {
    /// The law with its parameters, checked.
    pub fn new(params: &AttitudeLawParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// [`AttitudeLaw::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &AttitudeLawParams) -> Self {
        Self { params: params.clone() }
    }

    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &AttitudeLawParams {
        &self.params
    }

    /// Back to the state after `new` (the law holds no state).
    pub fn reset(&mut self) {}

    /// One step on navigation's payload attitude estimate: the rate term takes the
    /// low-pass-filtered (12.25) or the raw gyro rate (`rate_input`), less the gyro-bias
    /// estimate. ψ_d is `psi_desired_rad` when given (the bearing to the landing target,
    /// [`bearing_to_target_rad`]), else the parameter's. Invalid (zero torque) when the law
    /// is off or the angles or rates are not known yet.
    #[must_use]
    pub fn step(&self, payload: &PayloadAttitudeEstimate, psi_desired_rad: Option<f32>) -> AttitudeCommandOut {
        let (Some(euler), Some(filtered)) = (payload.euler_rad, payload.gyro_filtered_radps) else {
            return AttitudeCommandOut::NONE;
        };
        let rate = match self.params.rate_input {
            AttitudeRateInput::Filtered => filtered,
            AttitudeRateInput::Gyro => payload.gyro_radps.unwrap_or(filtered),
        };
        let bias = payload.gyro_bias_radps;
        let rate = [rate[0] - bias[0], rate[1] - bias[1], rate[2] - bias[2]];
        let psi_d = psi_desired_rad.unwrap_or(self.params.psi_desired_rad);
        let out = self.pd_torque_to(euler, rate, psi_d);
        AttitudeCommandOut {
            valid: out.valid && self.params.actuator != AttitudeActuator::None,
            ..out
        }
    }

    /// Payload torque of the PD law 12.56: τ = −(k·(Θ − Θ_d) + c·ω), clipped per axis.
    /// `euler_payload_rad` = [φ, θ, ψ] (3-2-1, G → payload body, [`crate::math`]);
    /// `omega_payload_radps` = [p, q, r] payload body rates (bias-compensated). `valid`
    /// says whether the inputs were finite; zero torque when they are not or the law is off.
    #[must_use]
    pub fn pd_torque(&self, euler_payload_rad: [f32; 3], omega_payload_radps: [f32; 3]) -> AttitudeCommandOut {
        self.pd_torque_to(euler_payload_rad, omega_payload_radps, self.params.psi_desired_rad)
    }

    /// [`AttitudeLaw::pd_torque`] towards the yaw `psi_desired_rad` instead of the
    /// parameter's.
    fn pd_torque_to(
        &self,
        euler_payload_rad: [f32; 3],
        omega_payload_radps: [f32; 3],
        psi_desired_rad: f32,
    ) -> AttitudeCommandOut {
        let params = &self.params;
        let finite = euler_payload_rad
            .iter()
            .chain(omega_payload_radps.iter())
            .all(|v| v.is_finite());
        let mut out = AttitudeCommandOut {
            valid: finite,
            psi_desired_rad,
            ..AttitudeCommandOut::NONE
        };
        if !finite || params.actuator == AttitudeActuator::None {
            return out;
        }
        let [phi, theta, psi] = euler_payload_rad;
        let err = [
            wrap_pi(phi - params.phi_desired_rad),
            theta - params.theta_desired_rad,
            wrap_pi(psi - psi_desired_rad),
        ];
        for (i, tau) in out.torque_payload_body_nm.iter_mut().enumerate() {
            let (Some(e), Some(w), Some(kp), Some(kd), Some(lim)) = (
                err.get(i),
                omega_payload_radps.get(i),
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
}
