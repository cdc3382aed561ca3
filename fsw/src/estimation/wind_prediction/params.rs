//! Parameters of the wind predictor, `[fsw.wind_prediction]` (thesis §13.1.4).

use heapless::Vec;
use serde::{Deserialize, Serialize};

use super::{HISTORY_CAPACITY, MAX_UPDATE_TIMES};
use crate::config::{check, ConfigError};

/// Parameters of the wind predictor (keys under `fsw.wind_prediction`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindPredictorParams {
    /// \[s\] times Tf at which the profile is refitted (§13.1.4), strictly increasing, each ≥ 0,
    /// at most 16. Default [300, 650, 1100, 1650, 2200, 3000].
    pub update_times_s: Vec<f32, MAX_UPDATE_TIMES>,
    /// [m/s] lower bound of a1. Thesis 15, range [−1000, 1000].
    pub a1_min_mps: f32,
    /// [m/s] upper bound of a1. Thesis 35, range [a1_min, 1000].
    pub a1_max_mps: f32,
    /// \[km\] lower bound of a2. Thesis 20, range [−100, 1000].
    pub a2_min_km: f32,
    /// \[km\] upper bound of a2. Thesis 38, range [a2_min, 1000].
    pub a2_max_km: f32,
    /// \[km\] lower bound of a3. Thesis 1, range (0, 1000].
    pub a3_min_km: f32,
    /// \[km\] upper bound of a3. Thesis 11, range [a3_min, 1000].
    pub a3_max_km: f32,
    /// \[s\] initial length of the averaging bins of the history. Default 5, range (0, 3600].
    pub sample_interval_s: f32,
    /// Fewest samples for a fit. Default 8, range [4, 256].
    pub min_samples: u32,
    /// Most Levenberg–Marquardt iterations per fit. Default 50, range [1, 1000].
    pub max_iterations: u32,
    /// [m/s] a fit whose RMS vector residual exceeds this is refused (the previous fit stays).
    /// Default 3, range (0, 1000].
    pub max_residual_rms_mps: f32,
}

impl Default for WindPredictorParams {
    fn default() -> Self {
        let mut update_times_s = Vec::new();
        for t in [300.0, 650.0, 1100.0, 1650.0, 2200.0, 3000.0] {
            // Capacity 16 > 6: cannot fail.
            let _ = update_times_s.push(t);
        }
        Self {
            update_times_s,
            a1_min_mps: 15.0,
            a1_max_mps: 35.0,
            a2_min_km: 20.0,
            a2_max_km: 38.0,
            a3_min_km: 1.0,
            a3_max_km: 11.0,
            sample_interval_s: 5.0,
            min_samples: 8,
            max_iterations: 50,
            max_residual_rms_mps: 3.0,
        }
    }
}

impl WindPredictorParams {
    /// Check every parameter against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut last = f32::NEG_INFINITY;
        for &t in &self.update_times_s {
            check(
                "fsw.wind_prediction.update_times_s",
                t,
                t.is_finite() && t >= 0.0 && t > last,
                ">= 0 and strictly increasing",
            )?;
            last = t;
        }
        let (lo, hi) = (self.a1_min_mps, self.a1_max_mps);
        check(
            "fsw.wind_prediction.a1_min_mps",
            lo,
            (-1000.0..=1000.0).contains(&lo),
            "[-1000, 1000]",
        )?;
        check(
            "fsw.wind_prediction.a1_max_mps",
            hi,
            hi >= lo && hi <= 1000.0,
            "[a1_min_mps, 1000]",
        )?;
        let (lo, hi) = (self.a2_min_km, self.a2_max_km);
        check(
            "fsw.wind_prediction.a2_min_km",
            lo,
            (-100.0..=1000.0).contains(&lo),
            "[-100, 1000]",
        )?;
        check(
            "fsw.wind_prediction.a2_max_km",
            hi,
            hi >= lo && hi <= 1000.0,
            "[a2_min_km, 1000]",
        )?;
        let (lo, hi) = (self.a3_min_km, self.a3_max_km);
        check(
            "fsw.wind_prediction.a3_min_km",
            lo,
            lo > 0.0 && lo <= 1000.0,
            "(0, 1000]",
        )?;
        check(
            "fsw.wind_prediction.a3_max_km",
            hi,
            hi >= lo && hi <= 1000.0,
            "[a3_min_km, 1000]",
        )?;
        let s = self.sample_interval_s;
        check(
            "fsw.wind_prediction.sample_interval_s",
            s,
            s > 0.0 && s <= 3600.0,
            "(0, 3600]",
        )?;
        let n = self.min_samples;
        check(
            "fsw.wind_prediction.min_samples",
            n as f32,
            (4..=HISTORY_CAPACITY as u32).contains(&n),
            "[4, 256]",
        )?;
        let n = self.max_iterations;
        check(
            "fsw.wind_prediction.max_iterations",
            n as f32,
            (1..=1000).contains(&n),
            "[1, 1000]",
        )?;
        let r = self.max_residual_rms_mps;
        check(
            "fsw.wind_prediction.max_residual_rms_mps",
            r,
            r > 0.0 && r <= 1000.0,
            "(0, 1000]",
        )?;
        Ok(())
    }

    pub(super) fn lower(&self) -> [f32; 3] {
        [self.a1_min_mps, self.a2_min_km, self.a3_min_km]
    }

    pub(super) fn upper(&self) -> [f32; 3] {
        [self.a1_max_mps, self.a2_max_km, self.a3_max_km]
    }
}
