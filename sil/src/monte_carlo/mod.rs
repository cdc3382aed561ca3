//! Monte Carlo campaigns: many runs of one scenario, each with its own seed and dispersed
//! parameters, in parallel; sharding over machines and merging the shards.
//!
//! - **Seeds**: run `k` of a campaign with base seed `S` flies with [`run_seed`]`(S, k)`
//!   = SplitMix64's output for the state `S ^ k·0x9E3779B97F4A7C15` (documented in
//!   `campaign.json`), the seed of its noise streams and of its dispersion draws.
//! - **Files** in the campaign directory: `campaign.json` ([`Campaign`]), `scenario.toml`
//!   (the exact source), `runs/run_KKKKK.json` ([`RunRecord`]), `runs/run_KKKKK.series.csv`
//!   (the run's 1 Hz series), `aggregate.json` and `curves.csv`.
//! - **Aggregates** are always computed by [`write_aggregate`] from the run files on disk,
//!   read in run-index order, so one machine and a merge of shards give the same bytes.
//!   Floats are written in shortest round-trip form (serde_json's), NaN as `NaN` in CSV.
//!   A shard's directory holds the aggregate of its own runs; `mc-merge` writes the whole.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dispersion::DrawnValue;
use crate::scenario::LoadedScenario;

mod aggregate;
mod curves;
mod directory;
mod error;
mod merge;
mod resume;
mod runner;
#[cfg(test)]
mod tests;

pub use aggregate::{percentile, stats, write_aggregate, Aggregate, LandingAggregate, Stats, WITHIN_RADIUS_M};
pub use curves::{fmt_f64, series_csv};
pub use directory::{read_campaign, read_records};
pub use error::MonteCarloError;
pub use merge::merge;
pub use resume::{interruption_path, Interruption, Unflown};
pub use runner::{
    run_campaign, run_campaign_with_stop, CampaignOptions, CampaignReport, RunOutcome, DEFAULT_WORKER_NICE,
};

/// SplitMix64's increment, the golden ratio in 64 bits.
pub const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// Version tag of the campaign files.
pub const FORMAT: &str = "sil-monte-carlo/1";

/// How a run's seed is derived (recorded in `campaign.json`).
pub const SEED_DERIVATION: &str =
    "splitmix64(base_seed ^ index * 0x9e3779b97f4a7c15): z = state + 0x9e3779b97f4a7c15; z = (z ^ z >> 30) * 0xbf58476d1ce4e5b9; z = (z ^ z >> 27) * 0x94d049bb133111eb; seed = z ^ z >> 31 (wrapping u64)";

/// Seed of run `index` of a campaign with base seed `base`: one SplitMix64 output for the
/// state `base ^ index·GOLDEN_GAMMA` (wrapping). Stable: part of the campaign format.
///
/// ```
/// assert_eq!(sil::monte_carlo::run_seed(0, 0), 0xE220_A839_7B1D_CDAF);
/// ```
#[must_use]
pub fn run_seed(base: u64, index: u64) -> u64 {
    let mut z = (base ^ index.wrapping_mul(GOLDEN_GAMMA)).wrapping_add(GOLDEN_GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// `--shard I/N`: this machine runs the indices ≡ I (mod N).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// I, 0 ≤ I < N.
    pub index: u64,
    /// N ≥ 1.
    pub count: u64,
}

impl Shard {
    /// The whole campaign.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Run `i` belongs to this shard.
    #[must_use]
    pub fn holds(&self, i: u64) -> bool {
        i % self.count == self.index
    }
}

impl std::str::FromStr for Shard {
    type Err = MonteCarloError;
    fn from_str(s: &str) -> Result<Self, MonteCarloError> {
        let bad = || MonteCarloError::BadShard { given: s.to_owned() };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = i.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `campaign.json`: what the campaign (or this shard of it) is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Campaign {
    /// [`FORMAT`].
    pub format: String,
    /// Scenario name.
    pub scenario: String,
    /// FNV-1a 64 of the scenario source, hex.
    pub scenario_fnv1a64: String,
    /// The exact scenario source (also in `scenario.toml`).
    pub scenario_source: String,
    /// `--seed`.
    pub base_seed: u64,
    /// First run index (`--first-run`).
    pub first_run: u64,
    /// Number of runs of the campaign (all shards): indices first_run .. first_run + runs.
    pub runs: u64,
    /// This directory's shard; 0/1 for a whole (or merged) campaign.
    pub shard: Shard,
    /// [`SEED_DERIVATION`].
    pub seed_derivation: String,
}

impl Campaign {
    /// The campaign of `loaded` with these parameters.
    #[must_use]
    pub fn new(loaded: &LoadedScenario, base_seed: u64, first_run: u64, runs: u64, shard: Shard) -> Self {
        Self {
            format: FORMAT.to_owned(),
            scenario: loaded.scenario.meta.name.clone(),
            scenario_fnv1a64: format!("{:016x}", fnv1a64(loaded.source.as_bytes())),
            scenario_source: loaded.source.clone(),
            base_seed,
            first_run,
            runs,
            shard,
            seed_derivation: SEED_DERIVATION.to_owned(),
        }
    }

    /// Run indices of the whole campaign.
    pub fn indices(&self) -> std::ops::Range<u64> {
        self.first_run..self.first_run.saturating_add(self.runs)
    }

    /// Run indices of this directory's shard, ascending.
    #[must_use]
    pub fn shard_indices(&self) -> Vec<u64> {
        self.indices().filter(|&i| self.shard.holds(i)).collect()
    }

    /// Differences that make `other` a different campaign (the shard aside).
    #[must_use]
    pub fn differences(&self, other: &Campaign) -> Vec<String> {
        let mut d = Vec::new();
        let mut cmp = |what: &str, a: String, b: String| {
            if a != b {
                d.push(format!("{what} {a} vs {b}"));
            }
        };
        cmp("format", self.format.clone(), other.format.clone());
        cmp("scenario", self.scenario.clone(), other.scenario.clone());
        cmp(
            "scenario source (FNV-1a)",
            self.scenario_fnv1a64.clone(),
            other.scenario_fnv1a64.clone(),
        );
        let same_hash_other_source =
            self.scenario_fnv1a64 == other.scenario_fnv1a64 && self.scenario_source != other.scenario_source;
        cmp(
            "scenario source",
            "(same FNV-1a)".to_owned(),
            if same_hash_other_source {
                "(other text)"
            } else {
                "(same FNV-1a)"
            }
            .to_owned(),
        );
        cmp("base seed", self.base_seed.to_string(), other.base_seed.to_string());
        cmp("first run", self.first_run.to_string(), other.first_run.to_string());
        cmp("runs", self.runs.to_string(), other.runs.to_string());
        cmp(
            "shard count",
            self.shard.count.to_string(),
            other.shard.count.to_string(),
        );
        cmp(
            "seed derivation",
            self.seed_derivation.clone(),
            other.seed_derivation.clone(),
        );
        d
    }
}

/// FNV-1a, 64 bits.
#[must_use]
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// `runs/run_KKKKK.json`: one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run index.
    pub index: u64,
    /// The run's seed ([`run_seed`]): `sil run --seed` with it flies the same noise.
    pub seed: u64,
    /// Dispersed values, in declaration order.
    pub dispersed: Vec<DrawnValue>,
    /// The run's summary (`sil run`'s, without the wall-clock time); null if it failed.
    pub summary: Option<serde_json::Value>,
    /// Why the run failed; null if it flew.
    pub error: Option<String>,
}

/// Path of run `index`'s record.
#[must_use]
pub fn record_path(dir: &Path, index: u64) -> PathBuf {
    dir.join("runs").join(format!("run_{index:05}.json"))
}

/// Path of run `index`'s MCAP log (`--log`).
#[must_use]
pub fn log_path(dir: &Path, index: u64) -> PathBuf {
    dir.join("runs").join(format!("run_{index:05}.mcap"))
}

/// Path of run `index`'s series.
#[must_use]
pub fn series_path(dir: &Path, index: u64) -> PathBuf {
    dir.join("runs").join(format!("run_{index:05}.series.csv"))
}
