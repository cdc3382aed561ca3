//! Truth model (f64) of the Titan parafoil and payload.
#![warn(missing_docs)]

pub mod params;

pub use params::{InitialState, ParamError, PlantParams};
