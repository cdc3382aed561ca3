//! The initial state of the descent (thesis §5.1).

use interfaces::thesis;
use serde::{Deserialize, Serialize};

/// Initial state of the descent (thesis §5.1: h = 40 km, V_C = [10, 0, 3] m/s, the rest 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialState {
    /// \[m\] altitude of joint C above the surface. Default 40 000, range (0, 500 000].
    pub altitude_m: f64,
    /// [m/s] NED ground velocity of joint C. Default [10, 0, 3].
    pub velocity_ned_mps: [f64; 3],
    /// \[deg\] canopy Euler angles [φ, θ, ψ]. Default 0.
    pub canopy_euler_deg: [f64; 3],
    /// \[deg\] payload Euler angles [φ, θ, ψ]. Default 0.
    pub payload_euler_deg: [f64; 3],
    /// [deg/s] canopy body rates [p, q, r]. Default 0.
    pub canopy_rates_dps: [f64; 3],
    /// [deg/s] payload body rates [p, q, r]. Default 0.
    pub payload_rates_dps: [f64; 3],
    /// \[deg\] latitude of the release point. Default 0.
    pub latitude_deg: f64,
    /// \[deg\] longitude of the release point. Default 0.
    pub longitude_deg: f64,
}

impl Default for InitialState {
    fn default() -> Self {
        Self {
            altitude_m: thesis::RELEASE_ALTITUDE_M,
            velocity_ned_mps: thesis::RELEASE_VELOCITY_NED_MPS,
            canopy_euler_deg: [0.0; 3],
            payload_euler_deg: [0.0; 3],
            canopy_rates_dps: [0.0; 3],
            payload_rates_dps: [0.0; 3],
            latitude_deg: 0.0,
            longitude_deg: 0.0,
        }
    }
}
