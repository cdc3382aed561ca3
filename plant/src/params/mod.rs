//! Plant parameters: one struct, thesis defaults (the numbers of [`interfaces::thesis`]),
//! checked once by [`PlantParams::validate`].
//!
//! Keys are stable: scenario files set them under `[plant]` (unknown keys are errors).
//!
//! One file per concern: the vehicle (`vehicle.rs`: Table 9.1 and §5.1), Titan and its
//! winds (`environment.rs`), the sensors (`sensors.rs`), the point mass (`point_mass.rs`),
//! the payload camera as a sensor of the landing target (`target_camera.rs`), the initial
//! state (`initial.rs`) and every range (`validate.rs`); all re-exported here.

use serde::{Deserialize, Serialize};

mod environment;
mod initial;
mod point_mass;
mod sensors;
mod target_camera;
#[cfg(test)]
mod tests;
mod validate;
mod vehicle;

pub use environment::{DriftWind, Environment, GustBand, GustWind};
pub use initial::InitialState;
pub use point_mass::{BankStep, PointMassParams, MAX_BANK_STEPS};
pub use sensors::SensorParams;
pub use target_camera::TargetCameraParams;
pub use validate::ParamError;
pub use vehicle::{AeroCoefficients, Geometry};

/// Every parameter of the truth model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(Default)]
pub struct PlantParams {
    /// Canopy and payload geometry and mass (thesis Table 9.1).
    pub geometry: Geometry,
    /// Canopy aerodynamic coefficients (thesis §5.1).
    pub aero: AeroCoefficients,
    /// Titan environment (thesis §2.1).
    pub environment: Environment,
    /// Deterministic drift wind (thesis eq. 7.1).
    pub drift_wind: DriftWind,
    /// Stochastic gust wind (thesis §12.1, Table 12.1).
    pub gust_wind: GustWind,
    /// Sensor noise (thesis Table 13.1, eq. 12.23–12.24).
    pub sensors: SensorParams,
    /// Motors, pulleys and lines (thesis ch. 11, Table 11.1).
    pub actuators: crate::actuators::ActuatorParams,
    /// How the wind acts on the vehicle. Default `aerodynamic`.
    pub wind_application: WindApplication,
    /// Payload attitude actuator (thesis §12.5–12.6). Default `kind = "none"`.
    pub attitude_actuator: crate::attitude::AttitudeActuatorParams,
    /// Payload camera geometry and pointing reference (thesis §12.3).
    pub camera: crate::camera::CameraParams,
    /// The payload camera as a sensor of the landing target (issue 21). Default off.
    pub target_camera: TargetCameraParams,
    /// Which equations of motion fly. Default `nine_dof`.
    pub dynamics: Dynamics,
    /// The point mass of `dynamics = "point_mass"` (thesis 3.9–3.10).
    pub point_mass: PointMassParams,
}

/// Which equations of motion the plant integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// The 9-DOF canopy + payload model of ch. 9 (every scenario but the point-mass ones).
    #[default]
    NineDof,
    /// The thesis' 3-DOF point mass in wind axes (3.9–3.10), which its ch. 13 wind
    /// estimation campaigns fly: state V_a, γ_a, χ_a, the bank angle φ_a imposed by
    /// `point_mass.bank_profile`, total C_L and C_D, no inertia, apparent mass or
    /// buoyancy; the wind only advects the position (3.10). Body and wind axes coincide
    /// (R_BW = I, §3.2.2): the attitude reported is [φ_a, γ_a, χ_a] for canopy and payload,
    /// α = β = 0. Deflections, motors and attitude actuators have no effect.
    PointMass,
}

/// How the wind (drift and gust) acts on the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindApplication {
    /// The wind enters the air-relative velocities of canopy and payload (9.34, 9.36):
    /// the physical case. V_C is the velocity over ground.
    #[default]
    Aerodynamic,
    /// The wind only advects the position (as in eq. 3.10; the thesis' §10.4 figures are
    /// consistent with this): the aerodynamics see still air, V_C is air-relative and the
    /// ground velocity is V_C + W.
    Advective,
}
