//! Truth model (f64) of the Titan parafoil and payload.
#![warn(missing_docs)]

pub mod actuators;
pub mod attitude;
pub mod camera;
pub mod environment;
pub mod faults;
pub mod model;
pub mod params;
pub mod plant;
pub mod sensors;
pub mod target_camera;
pub mod wind;

pub use params::{InitialState, ParamError, PlantParams, TargetCameraParams};
pub use plant::{HeldInputs, Plant, PlantError, Touchdown, Truth};
pub use sensors::Sensors;
pub use target_camera::TargetCamera;
