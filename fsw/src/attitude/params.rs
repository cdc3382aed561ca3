//! Parameters of the payload attitude law, `[fsw.attitude]`, and the thesis' and our gain
//! sets (the module doc of [`crate::attitude`] gives their poles).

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
    /// Point the payload camera at the landing target (issue 21): in guidance mode
    /// `landing_site`, ψ_d is the bearing from the estimated position to the target
    /// (`[fsw.guidance.landing]`), instead of `psi_desired_rad`, so that the boresight (in
    /// the payload's x–z plane) looks towards it; held while the target is within
    /// `pointing_hold_radius_m` (the bearing is ill-defined overhead). Roll and pitch keep
    /// their desired values. Needs an actuator and guidance mode `landing_site`. Default false.
    pub point_at_target: bool,
    /// \[m\] horizontal distance to the target within which the pointing bearing is held.
    /// Default 30, range [0, 1e4].
    pub pointing_hold_radius_m: f32,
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
            point_at_target: false,
            pointing_hold_radius_m: 30.0,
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
        let r = self.pointing_hold_radius_m;
        check(
            "fsw.attitude.pointing_hold_radius_m",
            r,
            (0.0..=1e4).contains(&r),
            "[0, 1e4]",
        )?;
        if self.point_at_target {
            check(
                "fsw.attitude.point_at_target",
                1.0,
                self.actuator != AttitudeActuator::None,
                "0 (false) unless fsw.attitude.actuator is set",
            )?;
        }
        Ok(())
    }
}
