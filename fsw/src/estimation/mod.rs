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
use wind_prediction::{WindPredictor, WindPredictorParams};

/// The atmosphere estimators and when they run: the wind (13.2) at every navigation fix
/// that comes with air data (10 Hz: fixes and air data share the tick grid), its forward
/// prediction refitted at the configured times (13.1.4; each fit spread over the ticks
/// that follow, published when done, see [`WindPredictor::step_fit`]), and the density EKF
/// (13.2) at every air-data sample.
#[derive(Debug, Clone)]
pub struct AtmosphereEstimator {
    wind: WindEstimator,
    density: DensityEkf,
    density_params: DensityEkfParams,
    predictor: WindPredictor,
    last_wind_time_us: Option<u64>,
    last_wind: WindEstimate,
    lever_arm_compensation: bool,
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
        Ok(Self::with_checked_params(wind, prediction, density))
    }

    /// [`AtmosphereEstimator::new`] for parameters already checked (part of a validated
    /// [`crate::FswConfig`]).
    #[inline(always)]
    pub(crate) fn with_checked_params(
        wind: &WindEstimatorParams,
        prediction: &WindPredictorParams,
        density: &DensityEkfParams,
    ) -> Self {
        Self {
            wind: WindEstimator::with_checked_params(wind),
            density: DensityEkf::initial(density),
            density_params: density.clone(),
            predictor: WindPredictor::with_checked_params(prediction),
            last_wind_time_us: None,
            last_wind: WindEstimate::INVALID,
            lever_arm_compensation: wind.lever_arm_compensation,
        }
    }

    /// Back to the state right after [`AtmosphereEstimator::new`].
    pub fn reset(&mut self) {
        self.wind.reset();
        self.density.reset(&self.density_params);
        self.predictor.reset();
        self.last_wind_time_us = None;
        self.last_wind = WindEstimate::INVALID;
    }

    /// One tick: take the tick's fix and air data when both arrived, start or advance the
    /// refit of the profile (an update time reached, a fit job running), and report (the
    /// latest estimates are held between updates). `air_point_velocity_ned_mps` is the
    /// velocity of the air-data point relative to the fix's point, T_Pᵀ(ω_P × r_CP), when
    /// the canopy attitude is known; it is added to the fix's ground velocity when
    /// `lever_arm_compensation` is on.
    pub fn step(
        &mut self,
        inputs: &FswInputs,
        header: Header,
        air_point_velocity_ned_mps: Option<[f32; 3]>,
    ) -> AtmosphereTelemetry {
        let now_us = inputs.tick.header.time_us;
        let time_s = (now_us as f64 * 1e-6) as f32;
        if let (Some(fix), Some(air)) = (&inputs.nav_fix, &inputs.air_data) {
            let dt_s = self
                .last_wind_time_us
                .map_or(0.0, |t| (now_us.saturating_sub(t) as f64 * 1e-6) as f32);
            let mut ground_velocity_ned_mps = fix.velocity_ned_mps;
            if let Some(d) = air_point_velocity_ned_mps.filter(|_| self.lever_arm_compensation) {
                for (v, dv) in ground_velocity_ned_mps.iter_mut().zip(d) {
                    *v += dv;
                }
            }
            let est = self.wind.update(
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
                // `false`: the sample was refused (non-finite, or older than the last one)
                // and counted (`WindPredictor::rejected_count`); nothing else to do here.
                let _ = self.predictor.push(-fix.position_ned_m[2], time_s, [w[0], w[1]]);
            }
        }
        // Incremental refit: at most FIT_EVALUATIONS_PER_STEP sample evaluations per tick
        // (the whole fit in one tick would be ≈ 27 ms on a 168 MHz Cortex-M4F). `true` when
        // a fit was accepted in this call: it is read below through `fit()` and
        // `updates_done()` at every tick anyway; a refused fit keeps the previous one and
        // is counted (`WindPredictor::failed_fits`).
        let _ = self.predictor.step_fit(time_s);
        // The density EKF's estimate after this tick's air-data sample, if any (`update`
        // returns `telemetry` of the new state).
        let rho = match &inputs.air_data {
            Some(air) => self
                .density
                .update(&self.density_params, &DensityMeasurement::from(air)),
            None => self.density.telemetry(&self.density_params),
        };
        let fit = self.predictor.fit();
        AtmosphereTelemetry {
            header,
            wind_raw_ned_mps: self.last_wind.wind_raw_ned_mps,
            wind_filtered_ned_mps: self.last_wind.wind_filtered_ned_mps,
            wind_predicted_error_mps: self.last_wind.predicted_error_mps,
            wind_profile_fit: fit.map_or([f32::NAN; 4], |f| [f.a1_mps, f.a2_km, f.a3_km, f.direction_rad]),
            wind_profile_updates: self.predictor.updates_done(),
            density_est_kg_m3: if rho.valid { rho.density_kg_m3 } else { f32::NAN },
            density_sigma_kg_m3: if rho.valid { rho.sigma_kg_m3 } else { f32::NAN },
        }
    }
}
