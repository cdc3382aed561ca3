//! Flight-software parameters: one documented struct, checked once.
//!
//! Keys are stable: scenario files set them under `[fsw]` (serde, `no_std`); unknown keys
//! are refused by the loader.

use serde::{Deserialize, Serialize};

use crate::attitude::AttitudeLawParams;
use crate::control::MotorControlParams;
use crate::estimation::density::DensityEkfParams;
use crate::estimation::wind::WindEstimatorParams;
use crate::estimation::wind_prediction::WindPredictorParams;
use crate::guidance::GuidanceParams;
use crate::model::VehicleParams;
use crate::nav::NavParams;

/// Parameters of the flight software.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FswConfig {
    /// \[s\] A navigation fix older than this is stale. Default 0.5 (5 fix periods), range (0, 60].
    pub nav_fix_timeout_s: f32,
    /// On-board model of the vehicle used by the NDI law (its own parameters, so the
    /// truth can be dispersed away from it). Defaults: thesis values.
    pub vehicle: VehicleParams,
    /// Guidance mode and gains.
    pub guidance: GuidanceParams,
    /// Motor voltage loops.
    pub motors: MotorControlParams,
    /// Navigation filter (or the pass-through of the thesis' "every state known").
    pub nav: NavParams,
    /// Wind estimation by direct computation (thesis 13.1.1–13.1.2, 13.35).
    pub wind_estimation: WindEstimatorParams,
    /// Forward prediction of the wind below (thesis 13.1.4).
    pub wind_prediction: WindPredictorParams,
    /// Density extended Kalman filter (thesis 13.2, Table 13.2).
    pub density: DensityEkfParams,
    /// Payload attitude law (thesis 12.55–12.56); off by default.
    pub attitude: AttitudeLawParams,
    /// The fix-bias filter on the payload camera's target observations (issue 21); off by
    /// default.
    pub camera_nav: crate::nav::camera::CameraNavParams,
}

impl Default for FswConfig {
    fn default() -> Self {
        Self {
            nav_fix_timeout_s: 0.5,
            vehicle: VehicleParams::default(),
            guidance: GuidanceParams::default(),
            motors: MotorControlParams::default(),
            nav: NavParams::default(),
            wind_estimation: WindEstimatorParams::default(),
            wind_prediction: WindPredictorParams::default(),
            density: DensityEkfParams::default(),
            attitude: AttitudeLawParams::default(),
            camera_nav: crate::nav::camera::CameraNavParams::default(),
        }
    }
}

/// A parameter out of its range: its dotted key under `[fsw]`, the rule, the value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfigError {
    /// Dotted key, e.g. `fsw.guidance.yaw_rate_bandwidth_radps`.
    pub key: &'static str,
    /// The allowed range or rule.
    pub expected: &'static str,
    /// The value given.
    pub value: f32,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} = {} is out of range: expected {}",
            self.key, self.value, self.expected
        )
    }
}

/// `core::error::Error` (`no_std`): a [`ConfigError`] goes into `Box<dyn Error>` and error
/// chains like any error; it has no source.
impl core::error::Error for ConfigError {}

/// `Ok` when `ok` holds and `value` is not NaN.
pub(crate) fn check(key: &'static str, value: f32, ok: bool, expected: &'static str) -> Result<(), ConfigError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(ConfigError { key, expected, value })
    }
}

impl FswConfig {
    /// Check every parameter against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::nav::check_fix_timeout(self.nav_fix_timeout_s)?;
        self.vehicle.validate()?;
        self.guidance.validate()?;
        self.motors.validate()?;
        self.nav.validate()?;
        self.wind_estimation.validate()?;
        self.wind_prediction.validate()?;
        self.density.validate()?;
        self.attitude.validate()?;
        self.camera_nav.validate()?;
        if self.camera_nav.enabled {
            check(
                "fsw.camera_nav.enabled",
                1.0,
                self.guidance.mode == crate::guidance::GuidanceMode::LandingSite,
                "0 (false) unless fsw.guidance.mode = \"landing_site\" (the landmarks are about the landing target)",
            )?;
        }
        if self.attitude.point_at_target {
            check(
                "fsw.attitude.point_at_target",
                1.0,
                self.guidance.mode == crate::guidance::GuidanceMode::LandingSite,
                "0 (false) unless fsw.guidance.mode = \"landing_site\" (the target is the landing target)",
            )?;
        }
        Ok(())
    }

    /// [`FswConfig::validate`], and on success the proof of it that the infallible
    /// constructor [`crate::Fsw::from_valid`] takes.
    pub fn validated(&self) -> Result<ValidConfig<'_>, ConfigError> {
        self.validate()?;
        Ok(ValidConfig(self))
    }
}

/// A configuration that has passed [`FswConfig::validate`] (only
/// [`FswConfig::validated`] makes one).
///
/// With it the fsw is built by an infallible constructor, so that a flight computer can
/// build the state (≈ 11 kB) straight into its static storage: a fallible constructor
/// returns the whole state inside a `Result`, and every `?` on the way holds another
/// copy on the stack.
#[derive(Debug, Clone, Copy)]
pub struct ValidConfig<'a>(&'a FswConfig);

impl<'a> ValidConfig<'a> {
    /// The configuration.
    #[must_use]
    pub fn get(&self) -> &'a FswConfig {
        self.0
    }
}
