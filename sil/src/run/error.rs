//! Why a run failed.

use interfaces::wire;

use crate::log::LogError;
use crate::pil::PilError;

/// Why a run failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum RunError {
    /// The plant could not be built or diverged.
    Plant(plant::PlantError),
    /// The flight-software configuration is invalid.
    FswConfig(fsw::ConfigError),
    /// Writing the log failed.
    Log(LogError),
    /// Recording the flight failed at a flight time (the log holds the flight up to
    /// about then, see `log::CRASH_LOSS_BOUND_S`).
    LogAt {
        /// \[s\] flight time of the message that could not be written.
        time_s: f64,
        /// Why.
        source: LogError,
    },
    /// An environment variable of the harness has a value it cannot use.
    BadEnv {
        /// The variable.
        name: &'static str,
        /// Its value.
        value: String,
        /// What it takes.
        expected: &'static str,
    },
    /// A frame could not be encoded (a bug: every message fits `MAX_FRAME_LEN`).
    Encode(wire::EncodeError),
    /// A frame from the fsw could not be decoded.
    BadFrame {
        /// \[s\] time of the tick.
        time_s: f64,
        /// Why.
        error: wire::DecodeError,
    },
    /// The fsw sent no actuator command in a tick.
    MissingCommand {
        /// \[s\] time of the tick.
        time_s: f64,
    },
    /// The fsw sent an actuator command on an attitude sub-tick (only the payload torque
    /// belongs there).
    UnexpectedCommand {
        /// \[s\] time of the sub-tick.
        time_s: f64,
    },
    /// A thread stopped unexpectedly.
    Thread(&'static str),
    /// The processor-in-the-loop link failed (QEMU or the firmware).
    Pil(PilError),
}

impl core::fmt::Display for RunError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RunError::Plant(e) => write!(f, "plant: {e}"),
            RunError::FswConfig(e) => write!(f, "fsw configuration ([fsw] table): {e}"),
            RunError::Log(e) => write!(f, "{e}"),
            RunError::LogAt { time_s, source } => write!(f, "recording the flight failed at t = {time_s:.2} s: {source}"),
            RunError::BadEnv { name, value, expected } => write!(
                f,
                "{name}={value}: not a value it takes ({expected})\n  = help: unset {name} or give it such a value"
            ),
            RunError::Encode(e) => write!(f, "encoding a frame: {e}"),
            RunError::BadFrame { time_s, error } => write!(f, "bad frame from the fsw at t = {time_s:.3} s: {error}"),
            RunError::MissingCommand { time_s } => write!(f, "the fsw sent no actuator command at t = {time_s:.3} s"),
            RunError::UnexpectedCommand { time_s } => write!(
                f,
                "the fsw sent an actuator command on the attitude sub-tick at t = {time_s:.4} s (only a payload torque belongs there)"
            ),
            RunError::Thread(which) => write!(f, "the {which} thread stopped unexpectedly"),
            RunError::Pil(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<LogError> for RunError {
    fn from(e: LogError) -> Self {
        RunError::Log(e)
    }
}

impl From<plant::PlantError> for RunError {
    fn from(e: plant::PlantError) -> Self {
        RunError::Plant(e)
    }
}
