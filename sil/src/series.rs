//! Time series of one run, sampled at [`SERIES_RATE_HZ`] on the tick grid: what Monte
//! Carlo campaigns turn into per-time-step mean/min/max curves.
//!
//! The channel set is fixed ([`CHANNELS`]) so that every run of every scenario yields
//! rows of the same shape; a channel that does not apply to a run (no estimator, no
//! camera control) is NaN in every row.

use serde::Serialize;

/// [Hz] sample rate of a run's series (a divisor of the fsw rate).
pub const SERIES_RATE_HZ: u32 = 1;

/// Channel names, with unit, in column order.
pub const CHANNELS: [&str; 12] = [
    "altitude_m",
    "lateral_offset_m",
    "delta_a_cmd_m",
    "nav_position_error_m",
    "nav_velocity_error_mps",
    "nav_heading_error_deg",
    "wind_error_mps",
    "wind_error_predicted_mps",
    "wind_prediction_error_pct",
    "density_error_pct",
    "camera_alpha_x_mrad",
    "camera_alpha_y_mrad",
];

/// Index of a channel in [`CHANNELS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Channel {
    AltitudeM = 0,
    LateralOffsetM,
    DeltaACmdM,
    NavPositionErrorM,
    NavVelocityErrorMps,
    NavHeadingErrorDeg,
    WindErrorMps,
    WindErrorPredictedMps,
    WindPredictionErrorPct,
    DensityErrorPct,
    CameraAlphaXMrad,
    CameraAlphaYMrad,
}

/// One row: the time and one value per channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeriesRow {
    /// [s] time since release (a whole multiple of 1 / [`SERIES_RATE_HZ`]).
    pub time_s: f64,
    /// Values in [`CHANNELS`] order; NaN where the channel does not apply.
    pub values: [f64; CHANNELS.len()],
}

impl SeriesRow {
    /// A row at `time_s` with every channel NaN.
    #[must_use]
    pub fn empty(time_s: f64) -> Self {
        Self {
            time_s,
            values: [f64::NAN; CHANNELS.len()],
        }
    }

    /// Set one channel.
    pub fn set(&mut self, channel: Channel, value: f64) {
        self.values[channel as usize] = value;
    }

    /// Value of one channel.
    #[must_use]
    pub fn get(&self, channel: Channel) -> f64 {
        self.values[channel as usize]
    }
}

/// A run's series, in time order.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Series {
    /// Rows at [`SERIES_RATE_HZ`], the first at t = 0.
    pub rows: Vec<SeriesRow>,
}
