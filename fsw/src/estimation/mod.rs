//! On-board estimation of the atmosphere (thesis ch. 13): the wind by direct computation
//! with its predicted error ([`wind`]), the forward prediction of the wind below
//! ([`wind_prediction`]) and the density extended Kalman filter ([`density`]).

pub mod density;
pub mod wind;
pub mod wind_prediction;

use interfaces::{AtmosphereTelemetry, Header};

use crate::config::ConfigError;
use crate::FswInputs;
use density::{DensityEkf, DensityEkfParams, DensityMeasurement};
use wind::{WindEstimate, WindEstimator, WindEstimatorParams, WindMeasurement};
use wind_prediction::{WindPredictor, WindPredictorInput, WindPredictorParams, WindSample};

/// Input of one tick of the atmosphere estimators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtmosphereInput<'a> {
    /// The tick's samples (the fix and the air data are used).
    pub inputs: &'a FswInputs,
    /// Header of the telemetry this tick publishes.
    pub header: Header,
    /// [m/s] velocity of the air-data point relative to the fix's point, NED,
    /// T_Pᵀ(ω_P × r_CP), when the canopy attitude is known; added to the fix's ground
    /// velocity when `lever_arm_compensation` is on.
    pub air_point_velocity_ned_mps: Option<[f32; 3]>,
}

/// The atmosphere estimators and when they run: the wind (13.2) at every navigation fix
/// that comes with air data (10 Hz: fixes and air data share the tick grid), its forward
/// prediction refitted at the configured times (13.1.4; each fit spread over the ticks
/// that follow, published when done, see [`WindPredictor::step_fit`]), and the density EKF
/// (13.2) at every air-data sample.
///
/// First step: every estimate is invalid (NaN) until its first usable sample; the wind
/// filter starts at the first fix with air data, the profile fit at the first update time
/// with enough samples, the density once it has corrected for `settle_time_s`.
#[derive(Debug, Clone)]
pub struct AtmosphereEstimator {
    wind: WindEstimator,
    density: DensityEkf,
    predictor: WindPredictor,
    last_wind_time_us: Option<u64>,
    last_wind: WindEstimate,
}

impl AtmosphereEstimator {
    /// Build the estimators, checking their parameters.
    pub fn new(
        wind: &WindEstimatorParams,
        prediction: &WindPredictorParams,
        density: &DensityEkfParams,
    ) -> Result<Self, ConfigError> {
        wind.validate()?;
        prediction.validate()?;
        density.validate()?;
        Ok(Self::from_checked(wind, prediction, density))
    }

    /// [`AtmosphereEstimator::new`] for parameters already checked (part of a validated
    /// [`crate::FswConfig`]).
    #[inline(always)]
    pub(crate) fn from_checked(
        wind: &WindEstimatorParams,
        prediction: &WindPredictorParams,
        density: &DensityEkfParams,
    ) -> Self {
        Self {
            wind: WindEstimator::with_checked_params(wind),
            density: DensityEkf::from_checked(density),
            predictor: WindPredictor::with_checked_params(prediction),
            last_wind_time_us: None,
            last_wind: WindEstimate::INVALID,
        }
    }

    /// Whether the wind estimate takes the lever-arm velocity of the air-data point
    /// (`fsw.wind_estimation.lever_arm_compensation`).
    #[must_use]
    pub fn lever_arm_compensation(&self) -> bool {
        self.wind.params().lever_arm_compensation
    }

    /// Back to the state right after [`AtmosphereEstimator::new`].
    pub fn reset(&mut self) {
        self.wind.reset();
        self.density.reset();
        self.predictor.reset();
        self.last_wind_time_us = None;
        self.last_wind = WindEstimate::INVALID;
    }

    /// One tick: take the tick's fix and air data when both arrived, start or advance the
    /// refit of the profile (an update time reached, a fit job running), and report (the
    /// latest estimates are held between updates).
    pub fn step(&mut self, input: &AtmosphereInput<'_>) -> AtmosphereTelemetry {
        let inputs = input.inputs;
        let now_us = inputs.tick.header.time_us;
        let time_s = (now_us as f64 * 1e-6) as f32;
        let mut sample = None;
        if let (Some(fix), Some(air)) = (&inputs.nav_fix, &inputs.air_data) {
            let dt_s = self
                .last_wind_time_us
                .map_or(0.0, |t| (now_us.saturating_sub(t) as f64 * 1e-6) as f32);
            let mut ground_velocity_ned_mps = fix.velocity_ned_mps;
            if let Some(d) = input
                .air_point_velocity_ned_mps
                .filter(|_| self.wind.params().lever_arm_compensation)
            {
                for (v, dv) in ground_velocity_ned_mps.iter_mut().zip(d) {
                    *v += dv;
                }
            }
            let est = self.wind.step(
                &WindMeasurement {
                    ground_velocity_ned_mps,
                    airspeed_mps: air.airspeed_mps,
                    flight_path_angle_rad: air.flight_path_angle_rad,
                    heading_angle_rad: air.heading_angle_rad,
                },
                dt_s,
            );
            self.last_wind_time_us = Some(now_us);
            if est.valid {
                self.last_wind = est;
                let w = est.wind_filtered_ned_mps;
                sample = Some(WindSample {
                    altitude_m: -fix.position_ned_m[2],
                    wind_ne_mps: [w[0], w[1]],
                });
            }
        }
        // The sample, then the incremental refit: at most FIT_EVALUATIONS_PER_STEP sample
        // evaluations per tick (the whole fit in one tick would be ≈ 27 ms on a 168 MHz
        // Cortex-M4F). Refused samples and fits are counted by the predictor.
        let prediction = self.predictor.step(&WindPredictorInput { time_s, sample });
        // The density EKF's estimate after this tick's air-data sample, if any.
        let rho = match &inputs.air_data {
            Some(air) => self.density.step(&DensityMeasurement::from(air)),
            None => self.density.telemetry(),
        };
        AtmosphereTelemetry {
            header: input.header,
            wind_raw_ned_mps: self.last_wind.wind_raw_ned_mps,
            wind_filtered_ned_mps: self.last_wind.wind_filtered_ned_mps,
            wind_predicted_error_mps: self.last_wind.predicted_error_mps,
            wind_profile_fit: prediction
                .fit
                .map_or([f32::NAN; 4], |f| [f.a1_mps, f.a2_km, f.a3_km, f.direction_rad]),
            wind_profile_updates: prediction.updates_done,
            wind_profile_failed_fits: prediction.failed_fits,
            wind_profile_samples_rejected: prediction.rejected_samples,
            wind_samples_rejected: self.wind.rejected_count(),
            density_est_kg_m3: if rho.valid { rho.density_kg_m3 } else { f32::NAN },
            density_sigma_kg_m3: if rho.valid { rho.sigma_kg_m3 } else { f32::NAN },
        }
    }
}
