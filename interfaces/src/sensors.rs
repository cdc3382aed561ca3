//! Inertial and actuator sensor samples (plant → fsw).

use serde::{Deserialize, Serialize};

use crate::Header;

/// Payload rate gyro, thesis eq. 12.23–12.24 (scale factor, bias random walk, white noise).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GyroSample {
    /// Header.
    pub header: Header,
    /// [rad/s] payload body frame, measured angular velocity of the payload w.r.t. G.
    /// Invalid: `valid == false`.
    pub omega_payload_body_radps: [f32; 3],
    /// Sample is usable.
    pub valid: bool,
}

/// Canopy and payload attitude and rates, as the thesis' autopilot state knowledge
/// (Table 13.1: σ = 1 deg on angles).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AttitudeSample {
    /// Header.
    pub header: Header,
    /// \[rad\] canopy Euler angles [φ, θ, ψ] (3-2-1, G → canopy body), ψ in (-π, π].
    pub euler_canopy_rad: [f32; 3],
    /// [rad/s] canopy body frame, canopy angular velocity [p, q, r].
    pub omega_canopy_body_radps: [f32; 3],
    /// \[rad\] payload Euler angles [φ, θ, ψ] (3-2-1, G → payload body), ψ in (-π, π].
    pub euler_payload_rad: [f32; 3],
    /// [rad/s] payload body frame, payload angular velocity [p, q, r].
    pub omega_payload_body_radps: [f32; 3],
    /// Sample is usable.
    pub valid: bool,
}

/// Motor and pulley telemetry, one entry per motor: index 0 = left, 1 = right.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MotorTelemetry {
    /// Header.
    pub header: Header,
    /// \[rad\] pulley angle, positive reels the line in; 0 at rigging.
    pub pulley_angle_rad: [f32; 2],
    /// [rad/s] pulley angular rate.
    pub pulley_rate_radps: [f32; 2],
    /// \[A\] motor armature current.
    pub motor_current_a: [f32; 2],
    /// Sample is usable (false when the plant has no motors in the loop).
    pub valid: bool,
}

/// Reaction-wheel telemetry (thesis §12.5), one entry per wheel along the payload body
/// axes x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WheelTelemetry {
    /// Header.
    pub header: Header,
    /// [N·m·s] angular momentum of each wheel about its spin axis (payload body x, y, z),
    /// relative to the payload.
    pub wheel_momentum_nms: [f32; 3],
    /// Sample is usable (false when the plant flies no reaction wheels).
    pub valid: bool,
}
