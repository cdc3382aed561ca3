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
    };
    let aggregate = serde_json::to_string_pretty(&agg)? + "\n";

    let curves = curves_csv(dir, records)?;
    Ok((aggregate, curves))
}
