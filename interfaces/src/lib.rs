//! Messages, rates and wire format shared by the plant (truth) and the flight software.
//!
//! Nothing else crosses the plant ↔ fsw boundary. Every message carries a [`Header`]
//! (sequence number and tick time of validity); the wire format is postcard, followed by
//! a CRC-32 of the postcard bytes, COBS-encoded and terminated by a single `0x00`
//! (see [`wire`]).
//!
//! Conventions used by every field:
//! - NED: local North-East-Down geographical frame G of thesis §2.2, origin at the
//!   projection of the release point on the surface (so `down = -altitude`).
//! - Body frames follow thesis §2.2 (x forward, y right, z down); Euler angles are the
//!   3-2-1 (yaw ψ, pitch θ, roll φ) sequence of thesis eq. 2.3, G → body, passive.
//! - "invalid" is stated per field; a message whose `valid` flag is false must be ignored.
//!
//! [`thesis`] holds the thesis' numbers (vehicle, aerodynamics, environment, actuators,
//! wind and sensor noise) from which both the plant's and the flight software's defaults
//! are built.
#![no_std]
#![warn(missing_docs)]

pub mod camera;
pub mod commands;
pub mod messages;
pub mod nav;
pub mod rates;
pub mod sensors;
pub mod telemetry;
pub mod thesis;
pub mod wire;

pub use camera::{CameraNavTelemetry, LandmarkDetection, TargetObservation, MAX_LANDMARKS};
pub use commands::{ActuatorCommand, PayloadTorqueCommand};
pub use messages::{BusMessage, Header, TickSync, Topic};
pub use nav::{AirData, NavFix};
pub use sensors::{AttitudeSample, GyroSample, MotorTelemetry, WheelTelemetry};
pub use telemetry::{
    AtmosphereTelemetry, FswMode, FswTelemetry, LandingPhase, LandingTelemetry, NavTelemetry, RetargetReason,
};

/// Version of the message schema. Bump on any change of a message's fields or order;
/// it is written into every log so a replay can refuse a log it cannot decode.
pub const SCHEMA_VERSION: u32 = 7;
