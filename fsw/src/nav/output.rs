//! What navigation hands on: the estimate, the model state and the payload attitude.

use crate::model::ModelState;

/// Vehicle state as known on board.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavEstimate {
    /// \[m\] NED position of C. Invalid: NaN.
    pub position_ned_m: [f32; 3],
    /// [m/s] NED ground velocity of C. Invalid: NaN.
    pub velocity_ned_mps: [f32; 3],
    /// \[rad\] canopy yaw ψ in (−π, π]. Invalid: NaN.
    pub heading_rad: f32,
    /// [m/s] airspeed. Invalid: NaN.
    pub airspeed_mps: f32,
}

impl NavEstimate {
    /// Nothing known (all NaN).
    #[must_use]
    pub const fn nan() -> Self {
        Self {
            position_ned_m: [f32::NAN; 3],
            velocity_ned_mps: [f32::NAN; 3],
            heading_rad: f32::NAN,
            airspeed_mps: f32::NAN,
        }
    }
}

/// The payload's attitude as navigation knows it: the input of the payload attitude law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadAttitudeEstimate {
    /// \[rad\] payload [φ, θ, ψ] (ψ in (−π, π]); `None` before the first attitude sample.
    pub euler_rad: Option<[f32; 3]>,
    /// [rad/s] payload body rates out of the eq. 12.25 gyro low-pass (raw gyro scale);
    /// `None` before the first gyro sample.
    pub gyro_filtered_radps: Option<[f32; 3]>,
    /// [rad/s] the last payload gyro sample, unfiltered; `None` before the first.
    pub gyro_radps: Option<[f32; 3]>,
    /// [rad/s] gyro-bias estimate, body axes (zero in pass-through and before the first
    /// attitude sample).
    pub gyro_bias_radps: [f32; 3],
}

/// What navigation hands on after one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavOutput {
    /// Position, velocity, heading and airspeed (NaN where nothing is known yet).
    pub estimate: NavEstimate,
    /// The state the on-board model needs; `None` until attitude, air data and a fix have
    /// all arrived.
    pub model_state: Option<ModelState>,
    /// A finite navigation fix has been received at least once.
    pub has_fix: bool,
    /// Ticks counted stale so far.
    pub stale_ticks: u32,
    /// \[rad\] latest measured left, right pulley angle (`None` before the first sample).
    pub pulley_angles_rad: Option<[f32; 2]>,
    /// The payload attitude for the attitude law.
    pub payload: PayloadAttitudeEstimate,
}
