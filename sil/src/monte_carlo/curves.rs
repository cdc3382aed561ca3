//! The CSV files of a campaign: each run's series (`runs/run_KKKKK.series.csv`) and the
//! campaign's `curves.csv`, floats in shortest round-trip form.

use std::fmt::Write as _;
use std::path::Path;

use super::{series_path, MonteCarloError, RunRecord};
use crate::series::{Series, CHANNELS, SERIES_RATE_HZ};

/// A float in shortest round-trip form (`NaN`, `inf`, `-inf` for the others).
#[must_use]
pub fn fmt_f64(x: f64) -> String {
    if x.is_finite() {
        serde_json::to_string(&x).unwrap_or_else(|_| format!("{x:?}"))
    } else if x.is_nan() {
        "NaN".to_owned()
    } else if x > 0.0 {
        "inf".to_owned()
    } else {
        "-inf".to_owned()
    }
}

pub(super) fn series_header() -> String {
    let mut h = String::from("time_s");
    for c in CHANNELS {
        h.push(',');
        h.push_str(c);
    }
    h
}

/// A series as CSV: `time_s` then [`CHANNELS`], one row per sample.
#[must_use]
pub fn series_csv(series: &Series) -> String {
    let mut s = series_header();
    s.push('\n');
    for row in &series.rows {
        s.push_str(&fmt_f64(row.time_s));
        for v in row.values {
            s.push(',');
            s.push_str(&fmt_f64(v));
        }
        s.push('\n');
    }
    s
}

/// Rows of a series CSV written by [`series_csv`]: (time, values).
pub(super) fn read_series(path: &Path) -> Result<Vec<(f64, Vec<f64>)>, MonteCarloError> {
    let text = std::fs::read_to_string(path).map_err(|source| MonteCarloError::ReadSeries {
        path: path.to_path_buf(),
        source,
    })?;
    let mut lines = text.lines();
    if lines.next() != Some(series_header().as_str()) {
        return Err(MonteCarloError::SeriesHeader {
            path: path.to_path_buf(),
        });
    }
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        let fields: Result<Vec<f64>, _> = line.split(',').map(str::parse::<f64>).collect();
        match fields {
            Ok(f) if f.len() == CHANNELS.len() + 1 => rows.push((f[0], f[1..].to_vec())),
            _ => {
                return Err(MonteCarloError::SeriesRow {
                    path: path.to_path_buf(),
                    line: n + 2,
                })
            }
        }
    }
    Ok(rows)
}

/// Per time step and channel: sum, count, min, max of the finite values.
#[derive(Clone, Copy)]
struct Cell {
    sum: f64,
    n: u64,
    min: f64,
    max: f64,
}

/// The text of `curves.csv` from the series of the records that flew (index order).
pub(super) fn curves_csv(dir: &Path, records: &[RunRecord]) -> Result<String, MonteCarloError> {
    // Curves: per time step (row k at t = k / SERIES_RATE_HZ), over the runs that have it.
    let empty = Cell {
        sum: 0.0,
        n: 0,
        min: f64::INFINITY,
        max: f64::NEG_INFINITY,
    };
    let mut steps: Vec<(f64, u64, Vec<Cell>)> = Vec::new();
    for r in records.iter().filter(|r| r.summary.is_some()) {
        let rows = read_series(&series_path(dir, r.index))?;
        for (k, (t, values)) in rows.iter().enumerate() {
            let step = (t * f64::from(SERIES_RATE_HZ)).round();
            if step != k as f64 {
                return Err(MonteCarloError::SeriesTime {
                    path: series_path(dir, r.index),
                    line: k + 2,
                    time_s: *t,
                    sample: k,
                });
            }
            if steps.len() <= k {
                steps.push((*t, 0, vec![empty; CHANNELS.len()]));
            }
            let s = &mut steps[k];
            s.1 += 1;
            for (cell, &x) in s.2.iter_mut().zip(values) {
                if !x.is_nan() {
                    cell.sum += x;
                    cell.n += 1;
                    cell.min = cell.min.min(x);
                    cell.max = cell.max.max(x);
                }
            }
        }
    }
    let mut curves = String::from("time_s,runs");
    for c in CHANNELS {
        let _ = write!(curves, ",{c}_mean,{c}_min,{c}_max");
    }
    curves.push('\n');
    for (t, runs, cells) in &steps {
        let _ = write!(curves, "{},{runs}", fmt_f64(*t));
        for c in cells {
            if c.n == 0 {
                curves.push_str(",NaN,NaN,NaN");
            } else {
                let _ = write!(
                    curves,
                    ",{},{},{}",
                    fmt_f64(c.sum / c.n as f64),
                    fmt_f64(c.min),
                    fmt_f64(c.max)
                );
            }
        }
        curves.push('\n');
    }
    Ok(curves)
}
