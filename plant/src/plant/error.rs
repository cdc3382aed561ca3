//! Why the plant stopped.

use crate::model::ModelError;
use crate::params::ParamError;

/// Why the plant stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantError {
    /// A parameter is out of range.
    Param(ParamError),
    /// The model could not be evaluated.
    Model {
        /// \[s\] simulation time.
        time_s: f64,
        /// What failed.
        error: ModelError,
    },
    /// The state became non-finite (diverged).
    NonFinite {
        /// \[s\] simulation time.
        time_s: f64,
    },
}

impl core::fmt::Display for PlantError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlantError::Param(e) => write!(f, "{e}"),
            PlantError::Model { time_s, error } => write!(f, "plant model failed at t = {time_s:.3} s: {error:?}"),
            PlantError::NonFinite { time_s } => {
                write!(f, "plant state became non-finite at t = {time_s:.3} s (the simulation diverged; check the initial state and parameters)")
            }
        }
    }
}

impl std::error::Error for PlantError {}

impl From<ParamError> for PlantError {
    fn from(e: ParamError) -> Self {
        PlantError::Param(e)
    }
}
