//! Sensor noise (thesis Table 13.1, eq. 12.23–12.24).

use interfaces::thesis;
use serde::{Deserialize, Serialize};

/// Sensor noise. With `perfect_sensors` every sensor reports the truth exactly (thesis' idealised
/// knowledge, "all states known").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// Report truth without noise. Default false.
    pub perfect_sensors: bool,
    /// \[m\] navigation-fix position noise σ per axis. Default 1.0 (thesis gives none; see docs/navigation.md).
    pub nav_position_sigma_m: f64,
    /// \[m\] 1 σ per horizontal axis (North, East) of the navigation fix's constant bias: the
    /// release state known from orbit determination and dead reckoning, not from satellites
    /// (Titan has none; issue 21). Drawn once per run from the seed (its own random stream).
    /// Default 0 (the ideal fix of the thesis scenarios), range [0, 1e5].
    pub nav_fix_bias_sigma_m: f64,
    /// [m/√s] random-walk density of the fix bias per horizontal axis: the bias wanders by
    /// this·√t (1 σ) over t seconds. Default 0, range [0, 100].
    pub nav_fix_bias_walk_m_per_sqrt_s: f64,
    /// [m/s] navigation-fix ground-velocity noise σ per axis (Table 13.1). Default 0.1.
    pub nav_velocity_sigma_mps: f64,
    /// [m/s] airspeed noise σ_Va (Table 13.1). Default 0.2.
    pub airspeed_sigma_mps: f64,
    /// \[deg\] flight-path and heading angle noise σ_γa = σ_χa (Table 13.1). Default 1.
    pub air_angle_sigma_deg: f64,
    /// \[deg\] attitude (Euler angle) noise σ, canopy and payload (Table 13.1 "orientation"). Default 1.
    pub attitude_sigma_deg: f64,
    /// [deg/s] canopy and payload rate noise σ of the attitude sample. Default 0.1.
    pub rate_sigma_dps: f64,
    /// [rad/s^0.5] gyro rate-noise density σ_gv (eq. 12.23). Default √10·1e-7.
    pub gyro_sigma_v: f64,
    /// [rad/s^1.5] gyro bias random-walk density σ_gu (eq. 12.24). Default √10·1e-10.
    pub gyro_sigma_u: f64,
    /// Gyro scale-factor error χ_g (eq. 12.23). Default 0.005.
    pub gyro_scale_factor: f64,
    /// [deg/h] initial gyro bias β_g(0), each axis (eq. 12.24). Default 1.
    pub gyro_initial_bias_dph: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            perfect_sensors: false,
            nav_position_sigma_m: 1.0,
            nav_fix_bias_sigma_m: 0.0,
            nav_fix_bias_walk_m_per_sqrt_s: 0.0,
            nav_velocity_sigma_mps: thesis::GROUND_VELOCITY_SIGMA_MPS,
            airspeed_sigma_mps: thesis::AIRSPEED_SIGMA_MPS,
            air_angle_sigma_deg: thesis::ORIENTATION_SIGMA_DEG,
            attitude_sigma_deg: thesis::ORIENTATION_SIGMA_DEG,
            rate_sigma_dps: 0.1,
            gyro_sigma_v: thesis::GYRO_SIGMA_V_RAD_PER_SQRT_S,
            gyro_sigma_u: thesis::GYRO_SIGMA_U_RAD_PER_S_SQRT_S,
            gyro_scale_factor: thesis::GYRO_SCALE_FACTOR,
            gyro_initial_bias_dph: thesis::GYRO_INITIAL_BIAS_DEG_PER_H,
        }
    }
}
