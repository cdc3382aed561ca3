//! `aggregate.json`: statistics of every summary key and dispersed value over the runs.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::curves::curves_csv;
use super::directory::{read_records, write_file};
use super::{Campaign, MonteCarloError, RunRecord, Shard, FORMAT};

/// Statistics of one quantity over the runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Runs with a finite value.
    pub count: u64,
    /// Runs where it is null or NaN (not counted in the statistics).
    pub skipped: u64,
    /// Mean (null without values).
    pub mean: Option<f64>,
    /// Sample standard deviation, n − 1 (null with fewer than 2 values).
    pub std: Option<f64>,
    /// Smallest value.
    pub min: Option<f64>,
    /// Run index of the smallest value (the first such run).
    pub min_run: Option<u64>,
    /// Largest value.
    pub max: Option<f64>,
    /// Run index of the largest value (the first such run).
    pub max_run: Option<u64>,
}

/// Statistics of (run index, value) pairs, in the order given (run-index order).
#[must_use]
pub fn stats(values: &[(u64, Option<f64>)]) -> Stats {
    let ok: Vec<(u64, f64)> = values
        .iter()
        .filter_map(|&(i, v)| v.filter(|x| !x.is_nan()).map(|x| (i, x)))
        .collect();
    let n = ok.len();
    let mean = (n > 0).then(|| ok.iter().map(|p| p.1).sum::<f64>() / n as f64);
    let std = mean
        .filter(|_| n > 1)
        .map(|m| (ok.iter().map(|p| (p.1 - m) * (p.1 - m)).sum::<f64>() / (n - 1) as f64).sqrt());
    let mut min: Option<(u64, f64)> = None;
    let mut max: Option<(u64, f64)> = None;
    for &(i, x) in &ok {
        if min.is_none_or(|m| x < m.1) {
            min = Some((i, x));
        }
        if max.is_none_or(|m| x > m.1) {
            max = Some((i, x));
        }
    }
    Stats {
        count: n as u64,
        skipped: (values.len() - n) as u64,
        mean,
        std,
        min: min.map(|m| m.1),
        min_run: min.map(|m| m.0),
        max: max.map(|m| m.1),
        max_run: max.map(|m| m.0),
    }
}

/// `aggregate.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Aggregate {
    /// [`FORMAT`].
    pub format: String,
    /// Scenario name.
    pub scenario: String,
    /// FNV-1a 64 of the scenario source.
    pub scenario_fnv1a64: String,
    /// Base seed.
    pub base_seed: u64,
    /// First run index.
    pub first_run: u64,
    /// Runs of the campaign (all shards).
    pub runs: u64,
    /// The shard aggregated here (0/1: the whole campaign, merged or not).
    pub shard: Shard,
    /// Runs aggregated here (the shard's).
    pub runs_aggregated: u64,
    /// Runs that flew.
    pub runs_ok: u64,
    /// Indices of the runs that failed (see their records' `error`).
    pub failed_runs: Vec<u64>,
    /// Every numeric summary key (booleans as 0/1), over the runs that flew.
    pub summary: BTreeMap<String, Stats>,
    /// Every dispersed key (the values flown), over all runs.
    pub dispersed: BTreeMap<String, Stats>,
    /// The landing accuracy (`landing_site` runs), flattened into the top level.
    #[serde(flatten)]
    pub landing: LandingAggregate,
}

/// \[m\] the radius of [`LandingAggregate::runs_within_1km`].
pub const WITHIN_RADIUS_M: f64 = 1000.0;

/// The landing accuracy of a campaign, over the runs whose summary has a finite
/// `miss_distance_m` (runs of guidance mode `landing_site` that touched down); every key
/// null when no run has one. The miss statistics are over the runs that flew to the
/// target (not retargeted): a retargeted run's target was outside its reachable
/// footprint, and its accuracy is the miss of the point it chose
/// (`retargeted_miss_from_aim_max_m`). Percentiles interpolate linearly between the sorted
/// values (the value at rank (n − 1)·p, counted from 0: numpy's default), so CEP50 is the
/// median.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct LandingAggregate {
    /// Runs with a miss distance.
    pub runs_with_miss: Option<u64>,
    /// \[m\] circular error probable: the median miss distance (runs not retargeted).
    pub miss_cep50_m: Option<f64>,
    /// \[m\] the 90th percentile of the miss distance (runs not retargeted).
    pub miss_cep90_m: Option<f64>,
    /// \[m\] the 95th percentile of the miss distance (runs not retargeted).
    pub miss_p95_m: Option<f64>,
    /// \[m\] the largest miss distance (runs not retargeted).
    pub miss_max_m: Option<f64>,
    /// Runs (all) that touched down within [`WITHIN_RADIUS_M`] = 1 km of the target.
    pub runs_within_1km: Option<u64>,
    /// Runs whose last landing message was retargeted (`retargeted` true).
    pub runs_retargeted: Option<u64>,
    /// \[m\] the largest distance between a retargeted run's touchdown and the point it
    /// chose (`miss_from_aim_m`); null without a retargeted run.
    pub retargeted_miss_from_aim_max_m: Option<f64>,
}

/// The `p`-quantile (0 ≤ p ≤ 1) of ascending `sorted` values, linear between ranks;
/// `None` for no value.
#[must_use]
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    let last = sorted.len().checked_sub(1)?;
    let rank = p.clamp(0.0, 1.0) * last as f64;
    let lo = rank.floor() as usize;
    let hi = (lo + 1).min(last);
    let (a, b) = (sorted[lo], sorted[hi]);
    Some(a + (b - a) * (rank - lo as f64))
}

impl LandingAggregate {
    /// From (miss distance \[m\], retargeted, miss from the aim point \[m\]) of each run
    /// that has a miss distance, in run-index order (non-finite distances are left out).
    #[must_use]
    pub fn from_misses(misses: &[(f64, bool, f64)]) -> Self {
        let ok: Vec<(f64, bool, f64)> = misses.iter().copied().filter(|m| m.0.is_finite()).collect();
        if ok.is_empty() {
            return Self::default();
        }
        let mut d: Vec<f64> = ok.iter().filter(|m| !m.1).map(|m| m.0).collect();
        d.sort_by(f64::total_cmp);
        let count = |f: &dyn Fn(&(f64, bool, f64)) -> bool| Some(ok.iter().filter(|m| f(m)).count() as u64);
        Self {
            runs_with_miss: Some(ok.len() as u64),
            miss_cep50_m: percentile(&d, 0.5),
            miss_cep90_m: percentile(&d, 0.9),
            miss_p95_m: percentile(&d, 0.95),
            miss_max_m: d.last().copied(),
            runs_within_1km: count(&|m| m.0 <= WITHIN_RADIUS_M),
            runs_retargeted: count(&|m| m.1),
            retargeted_miss_from_aim_max_m: ok.iter().filter(|m| m.1).map(|m| m.2).reduce(f64::max),
        }
    }

    /// From the run records (index order): the summaries' `miss_distance_m`,
    /// `retargeted` and `miss_from_aim_m`.
    #[must_use]
    pub fn from_records(records: &[RunRecord]) -> Self {
        let misses: Vec<(f64, bool, f64)> = records
            .iter()
            .filter_map(|r| {
                let s = r.summary.as_ref()?;
                let d = s.get("miss_distance_m")?.as_f64()?;
                let retargeted = s
                    .get("retargeted")
                    .and_then(serde_json::Value::as_bool)
                    .unwrap_or(false);
                let from_aim = s
                    .get("miss_from_aim_m")
                    .and_then(serde_json::Value::as_f64)
                    .unwrap_or(f64::NAN);
                Some((d, retargeted, from_aim))
            })
            .collect();
        Self::from_misses(&misses)
    }
}

/// Compute `aggregate.json` and `curves.csv` of the campaign in `dir` from its run files
/// (read in run-index order) and write them. The one code path of both `monte-carlo` and
/// `mc-merge`.
pub fn write_aggregate(dir: &Path, campaign: &Campaign) -> Result<(), MonteCarloError> {
    let records = read_records(dir, campaign)?;
    let (aggregate, curves) = aggregate(dir, campaign, &records)?;
    write_file(&dir.join("aggregate.json"), &aggregate)?;
    write_file(&dir.join("curves.csv"), &curves)
}

/// The text of `aggregate.json` and `curves.csv` from the records (index order).
fn aggregate(dir: &Path, campaign: &Campaign, records: &[RunRecord]) -> Result<(String, String), MonteCarloError> {
    let mut summary: BTreeMap<String, Vec<(u64, Option<f64>)>> = BTreeMap::new();
    let mut dispersed: BTreeMap<String, Vec<(u64, Option<f64>)>> = BTreeMap::new();
    // Every key seen in any record, so that a key missing from a run counts as skipped.
    for r in records {
        if let Some(serde_json::Value::Object(m)) = &r.summary {
            for (k, v) in m {
                if k != "seed" && (v.is_number() || v.is_boolean() || v.is_null()) {
                    summary.entry(k.clone()).or_default();
                }
            }
        }
        for d in &r.dispersed {
            dispersed.entry(d.key.clone()).or_default();
        }
    }
    for r in records {
        if let Some(serde_json::Value::Object(m)) = &r.summary {
            for (k, list) in &mut summary {
                let v = m.get(k).and_then(|v| match v {
                    serde_json::Value::Bool(b) => Some(f64::from(u8::from(*b))),
                    other => other.as_f64(),
                });
                list.push((r.index, v));
            }
        }
        for (k, list) in &mut dispersed {
            list.push((r.index, r.dispersed.iter().find(|d| &d.key == k).map(|d| d.value)));
        }
    }
    let failed_runs: Vec<u64> = records
        .iter()
        .filter(|r| r.summary.is_none())
        .map(|r| r.index)
        .collect();
    let agg = Aggregate {
        format: FORMAT.to_owned(),
        scenario: campaign.scenario.clone(),
        scenario_fnv1a64: campaign.scenario_fnv1a64.clone(),
        base_seed: campaign.base_seed,
        first_run: campaign.first_run,
        runs: campaign.runs,
        shard: campaign.shard,
        runs_aggregated: records.len() as u64,
        runs_ok: records.len() as u64 - failed_runs.len() as u64,
        failed_runs,
        summary: summary.iter().map(|(k, v)| (k.clone(), stats(v))).collect(),
        dispersed: dispersed.iter().map(|(k, v)| (k.clone(), stats(v))).collect(),
        landing: LandingAggregate::from_records(records),
    };
    let aggregate = serde_json::to_string_pretty(&agg)? + "\n";

    let curves = curves_csv(dir, records)?;
    Ok((aggregate, curves))
}
