//! Time series of one run, sampled at [`SERIES_RATE_HZ`] on the tick grid: what Monte
//! Carlo campaigns turn into per-time-step mean/min/max curves.
//!
//! The channel set is fixed ([`CHANNELS`]) so that every run of every scenario yields
//! rows of the same shape; a channel that does not apply to a run (no estimator, no
//! camera control) is NaN in every row.

use serde::Serialize;

/// \[Hz\] sample rate of a run's series (a divisor of the fsw rate).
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
    /// \[s\] time since release (a whole multiple of 1 / [`SERIES_RATE_HZ`]).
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

impl Series {
    /// Mean of `channel` over the rows with t0 ≤ t < t1 \[s\], NaN samples left out; `None`
    /// when there is none.
    #[must_use]
    pub fn mean_over(&self, channel: Channel, t0_s: f64, t1_s: f64) -> Option<f64> {
        let (sum, n) = self
            .rows
            .iter()
            .filter(|r| r.time_s >= t0_s && r.time_s < t1_s)
            .map(|r| r.get(channel))
            .filter(|v| v.is_finite())
            .fold((0.0, 0u32), |(sum, n), v| (sum + v, n + 1));
        (n > 0).then(|| sum / f64::from(n))
    }
}

/// How a turn changes the wind-estimation error (thesis §13.1.3.3): a turning flight
/// against its straight twin (same seed, same wind), each ratio turning ÷ straight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TurnErrorRatios {
    /// Real error |ŵ − w| during the turn window (same times).
    pub during_real: f64,
    /// Predicted error 13.14 during the turn window.
    pub during_predicted: f64,
    /// Real error after the turn, each sample against the twin's at the nearest altitude
    /// (after the turn the turning flight is lower at any given time).
    pub after_real: f64,
    /// Predicted error after the turn, altitude-matched likewise.
    pub after_predicted: f64,
}

impl TurnErrorRatios {
    /// The mean of each ratio over several pairs of flights (e.g. one pair per seed: the
    /// sensor noise moves one run's real error over a 200 s window by a few per cent).
    /// `None` for no pairs.
    #[must_use]
    pub fn mean(pairs: &[TurnErrorRatios]) -> Option<TurnErrorRatios> {
        if pairs.is_empty() {
            return None;
        }
        let n = pairs.len() as f64;
        let mean = |f: fn(&TurnErrorRatios) -> f64| pairs.iter().map(f).sum::<f64>() / n;
        Some(TurnErrorRatios {
            during_real: mean(|r| r.during_real),
            during_predicted: mean(|r| r.during_predicted),
            after_real: mean(|r| r.after_real),
            after_predicted: mean(|r| r.after_predicted),
        })
    }
}

/// [`TurnErrorRatios`] of `turning` against `straight` over the turn window `during` and
/// the window `after` \[s\] (t0 ≤ t < t1). `None` if a window has no finite samples.
#[must_use]
pub fn turn_error_ratios(
    straight: &Series,
    turning: &Series,
    during: (f64, f64),
    after: (f64, f64),
) -> Option<TurnErrorRatios> {
    let ratio_during = |channel: Channel| {
        Some(turning.mean_over(channel, during.0, during.1)? / straight.mean_over(channel, during.0, during.1)?)
    };
    let ratio_after = |channel: Channel| {
        let (mut num, mut den) = (0.0, 0.0);
        for r in turning
            .rows
            .iter()
            .filter(|r| r.time_s >= after.0 && r.time_s < after.1)
        {
            let h = r.get(Channel::AltitudeM);
            let twin = straight
                .rows
                .iter()
                .filter(|t| t.get(Channel::AltitudeM).is_finite())
                .min_by(|a, b| {
                    (a.get(Channel::AltitudeM) - h)
                        .abs()
                        .total_cmp(&(b.get(Channel::AltitudeM) - h).abs())
                })?;
            let (v, w) = (r.get(channel), twin.get(channel));
            if v.is_finite() && w.is_finite() {
                num += v;
                den += w;
            }
        }
        (den > 0.0).then(|| num / den)
    };
    Some(TurnErrorRatios {
        during_real: ratio_during(Channel::WindErrorMps)?,
        during_predicted: ratio_during(Channel::WindErrorPredictedMps)?,
        after_real: ratio_after(Channel::WindErrorMps)?,
        after_predicted: ratio_after(Channel::WindErrorPredictedMps)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1 Hz series over [0, 4000) s descending at `rate_mps` from 40 km, with the real
    /// and predicted wind errors given by `error(t, altitude)`.
    fn descent(rate_mps: impl Fn(f64) -> f64, error: impl Fn(f64, f64) -> (f64, f64)) -> Series {
        let mut altitude_m = 40_000.0;
        let rows = (0..4000)
            .map(|k| {
                let t = f64::from(k);
                let mut row = SeriesRow::empty(t);
                let (real, predicted) = error(t, altitude_m);
                row.set(Channel::AltitudeM, altitude_m);
                row.set(Channel::WindErrorMps, real);
                row.set(Channel::WindErrorPredictedMps, predicted);
                altitude_m -= rate_mps(t);
                row
            })
            .collect();
        Series { rows }
    }

    #[test]
    fn turn_ratios_compare_equal_times_in_the_turn_and_equal_altitudes_after_it() {
        // Errors that depend on altitude alone, raised by 10 % (real) and 5 % (predicted)
        // in the turn, which also descends twice as fast: after it the turning flight is
        // lower, so at equal times its (altitude-driven) errors differ, at equal altitudes not.
        let by_altitude = |h: f64| (0.3 + h * 1e-5, 0.4 + h * 1e-5);
        let straight = descent(|_| 5.0, |_, h| by_altitude(h));
        let in_turn = |t: f64| (500.0..1500.0).contains(&t);
        let turning = descent(
            |t| if in_turn(t) { 10.0 } else { 5.0 },
            |t, h| {
                let (real, predicted) = by_altitude(h);
                if in_turn(t) {
                    (real * 1.1, predicted * 1.05)
                } else {
                    (real, predicted)
                }
            },
        );
        let r = turn_error_ratios(&straight, &turning, (500.0, 700.0), (2000.0, 3000.0)).expect("samples");
        // In the turn: ×1.1 and ×1.05 on errors that are only slightly lower (≤ 1000 m lower).
        assert!((1.05..1.1).contains(&r.during_real), "{r:?}");
        assert!((1.0..1.05).contains(&r.during_predicted), "{r:?}");
        // After: equal altitudes give equal errors (the 1 Hz rows are 5 m apart in altitude).
        assert!((r.after_real - 1.0).abs() < 1e-4, "{r:?}");
        assert!((r.after_predicted - 1.0).abs() < 1e-4, "{r:?}");
        // At equal times the turning flight would look 5 000 m lower, i.e. ≈ 8 % less error.
        let same_time = turning.mean_over(Channel::WindErrorMps, 2000.0, 3000.0).unwrap()
            / straight.mean_over(Channel::WindErrorMps, 2000.0, 3000.0).unwrap();
        assert!(same_time < 0.95, "{same_time}");
        // No samples in a window: no ratio, no panic.
        assert_eq!(
            turn_error_ratios(&straight, &turning, (5000.0, 6000.0), (2000.0, 3000.0)),
            None
        );
        assert_eq!(straight.mean_over(Channel::WindErrorMps, 10.0, 10.0), None);
    }

    #[test]
    fn the_mean_of_turn_ratios_averages_each_ratio() {
        let r = |x: f64| TurnErrorRatios {
            during_real: x,
            during_predicted: 2.0 * x,
            after_real: 3.0 * x,
            after_predicted: 4.0 * x,
        };
        assert_eq!(TurnErrorRatios::mean(&[r(1.0), r(2.0), r(6.0)]), Some(r(3.0)));
        assert_eq!(TurnErrorRatios::mean(&[r(1.5)]), Some(r(1.5)));
        assert_eq!(TurnErrorRatios::mean(&[]), None);
    }
}
