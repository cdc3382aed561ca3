//! Actuator commands (fsw → plant).

use serde::{Deserialize, Serialize};

use crate::Header;

/// Actuator command for one fsw tick; the plant holds it (zero-order hold) until the next.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ActuatorCommand {
    /// Header; `time_us` is the tick the command was computed for.
    pub header: Header,
    /// \[V\] supply voltage of the left and right motor (index 0 = left), used when the
    /// plant flies its motors. Positive reels the line in.
    pub motor_voltage_v: [f32; 2],
    /// \[m\] asymmetric deflection δa demanded; the plant applies it directly when it runs
    /// with ideal actuators (thesis ch. 10 set-up). Positive = right line pulled.
    pub delta_a_m: f32,
    /// \[m\] symmetric deflection δs demanded (ideal actuators).
    pub delta_s_m: f32,
    /// Command is usable; an invalid command makes the plant hold zero deflection/voltage.
    pub valid: bool,
}

/// Payload attitude-control command for one fsw tick (thesis 12.55–12.57); the plant
/// holds it until the next and realises it with its attitude actuator (an ideal torque,
/// or reaction wheels within their torque and momentum limits).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PayloadTorqueCommand {
    /// Header; `time_us` is the tick the command was computed for.
    pub header: Header,
    /// [N·m] payload body frame, control torque demanded on the payload.
    pub torque_payload_body_nm: [f32; 3],
    /// The law limited the demand to its torque bound this tick.
    pub saturated: bool,
    /// \[rad\] the yaw ψ_d the torque was computed for (telemetry: `[fsw.attitude]
    /// psi_desired_rad`, or the bearing to the landing target with `point_at_target`).
    /// The plant ignores it.
    pub psi_desired_rad: f32,
    /// Command is usable; an invalid command (law off, attitude unknown) makes the plant
    /// apply no control torque.
    pub valid: bool,
}
