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

use std::collections::BTreeMap;
use std::fmt;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dispersion::{self, DispersionError, DrawnValue};
use crate::outputs::OutputError;
use crate::run::{run, RunOptions};
use crate::scenario::{LoadedScenario, ScenarioOrigin};
use crate::series::{Series, CHANNELS, SERIES_RATE_HZ};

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

fn series_header() -> String {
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
fn read_series(path: &Path) -> Result<Vec<(f64, Vec<f64>)>, MonteCarloError> {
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

/// How to run a campaign.
#[derive(Debug, Clone)]
pub struct CampaignOptions {
    /// Base seed.
    pub base_seed: u64,
    /// First run index.
    pub first_run: u64,
    /// Number of runs (all shards).
    pub runs: u64,
    /// This machine's shard.
    pub shard: Shard,
    /// Parallel runs.
    pub jobs: usize,
    /// Output directory.
    pub out: PathBuf,
    /// Progress bar on stderr (when it is a terminal).
    pub progress: bool,
    /// Replace a directory that holds another campaign.
    pub force: bool,
    /// Also record each run's MCAP log to `runs/run_KKKKK.mcap` (to review an outlier:
    /// `--first-run K --runs 1 --log`).
    pub record_logs: bool,
    /// Nice levels by which the worker threads lower their scheduling priority
    /// ([`DEFAULT_WORKER_NICE`]; 0 keeps the caller's). The results do not depend on it.
    pub worker_nice: u8,
}

/// Default of [`CampaignOptions::worker_nice`]. A campaign keeps every core busy; a
/// threaded `sil run` on the same machine hands the core between its plant and fsw
/// threads twice per tick and, beside as many busy threads of equal priority as there are
/// cores, waits for a scheduler slice at each handoff: on 2 cores, 300 s of
/// `blast_of_wind` took 15–43 s beside two 2-job campaigns and 0.7–1.2 s with their
/// workers at nice 10 (alone 0.37 s). Nice only weighs threads against each other, so a
/// campaign alone on a machine loses nothing.
pub const DEFAULT_WORKER_NICE: u8 = 10;

/// The campaign's `jobs` worker threads (`mc-0` …), each at `nice` levels below the caller.
fn worker_pool(jobs: usize, nice: u8) -> Result<rayon::ThreadPool, MonteCarloError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .thread_name(|i| format!("mc-{i}"))
        .start_handler(move |i| {
            if let Err(e) = crate::sched::lower_thread_priority(nice) {
                tracing::warn!("worker mc-{i} keeps its priority (nice +{nice} refused: {e})");
            }
        })
        .build()
        .map_err(|source| MonteCarloError::WorkerPool { jobs, source })
}

/// What a campaign (or a merge) did: per run (index, seed, error), in index order.
#[derive(Debug, Clone)]
pub struct CampaignReport {
    /// (index, seed, error if the run failed), ascending index.
    pub runs: Vec<RunOutcome>,
    /// The directory written.
    pub out: PathBuf,
}

impl CampaignReport {
    /// Indices of the failed runs.
    #[must_use]
    pub fn failed(&self) -> Vec<u64> {
        self.runs.iter().filter(|r| r.2.is_some()).map(|r| r.0).collect()
    }
}

/// [`MonteCarloError::Io`]: `what` (`write`, `remove`, …) failed on `path`.
fn io_err(what: &'static str, path: &Path, source: std::io::Error) -> MonteCarloError {
    MonteCarloError::Io {
        what,
        path: path.to_path_buf(),
        source,
    }
}

fn write_file(path: &Path, text: &str) -> Result<(), MonteCarloError> {
    std::fs::write(path, text).map_err(|e| io_err("write", path, e))
}

/// Read `campaign.json` of `dir`.
pub fn read_campaign(dir: &Path) -> Result<Campaign, MonteCarloError> {
    let path = dir.join("campaign.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(source) => return Err(MonteCarloError::ReadCampaign { path, source }),
    };
    serde_json::from_str(&text).map_err(|source| MonteCarloError::ParseCampaign { path, source })
}

fn campaign_json(c: &Campaign) -> String {
    serde_json::to_string_pretty(c).unwrap_or_default() + "\n"
}

/// Prepare `dir` for `campaign`: create it and `runs/`, refuse (without `force`) a
/// directory that is not this campaign's ([`refuse_foreign_dir`]), and remove the run
/// files of a previous one. Nothing is written when it refuses.
fn prepare_dir(dir: &Path, campaign: &Campaign, force: bool) -> Result<(), MonteCarloError> {
    if !force {
        refuse_foreign_dir(dir, campaign)?;
    }
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).map_err(|e| io_err("create the directory", &runs, e))?;
    let entries = std::fs::read_dir(&runs).map_err(|e| io_err("read the directory", &runs, e))?;
    for entry in entries.flatten() {
        let name = entry.file_name();
        if run_file_index(&name.to_string_lossy()).is_some() {
            let p = entry.path();
            std::fs::remove_file(&p).map_err(|e| io_err("remove the old run file", &p, e))?;
        }
    }
    for f in ["aggregate.json", "curves.csv"] {
        let p = dir.join(f);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| io_err("remove the old", &p, e))?;
        }
    }
    write_file(&dir.join("campaign.json"), &campaign_json(campaign))?;
    write_file(&dir.join("scenario.toml"), &campaign.scenario_source)
}

/// Without `--force`, a campaign is written only into a directory that does not exist,
/// is empty, or holds this campaign already (its `campaign.json` matches). A directory
/// without `campaign.json` may hold only what a campaign leaves before writing it (a
/// `runs/` of run files) and the default shard directories `shard-I-of-N` (so that
/// `mc-merge` writes `out/mc/NAME` beside its shards): anything else is someone else's,
/// and is refused, as is a file, an unreadable `campaign.json` or another campaign's.
fn refuse_foreign_dir(dir: &Path, campaign: &Campaign) -> Result<(), MonteCarloError> {
    let meta = match std::fs::metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err("examine the output directory", dir, e)),
    };
    if !meta.is_dir() {
        return Err(MonteCarloError::OutIsAFile { dir: dir.to_path_buf() });
    }
    if dir.join("campaign.json").exists() {
        let old = read_campaign(dir).map_err(|e| MonteCarloError::UnreadableCampaign {
            dir: dir.to_path_buf(),
            source: Box::new(e),
        })?;
        let mut diff = old.differences(campaign);
        if old.shard != campaign.shard {
            diff.push(format!("shard {} vs {}", old.shard, campaign.shard));
        }
        if !diff.is_empty() {
            return Err(MonteCarloError::OtherCampaign {
                dir: dir.to_path_buf(),
                differences: diff,
            });
        }
        return Ok(());
    }
    let entries = std::fs::read_dir(dir).map_err(|e| io_err("read the directory", dir, e))?;
    let mut foreign: Vec<String> = entries
        .flatten()
        .filter(|e| !is_campaign_leftover(&e.path()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    if foreign.is_empty() {
        return Ok(());
    }
    foreign.sort();
    Err(MonteCarloError::ForeignDir {
        dir: dir.to_path_buf(),
        entries: foreign,
    })
}

/// An entry of a directory without `campaign.json` that a campaign may write beside:
/// `runs/` holding only run files, or a default shard directory `shard-I-of-N`.
fn is_campaign_leftover(path: &Path) -> bool {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return false;
    };
    if !path.is_dir() {
        return false;
    }
    if name == "runs" {
        return std::fs::read_dir(path).is_ok_and(|entries| {
            entries
                .flatten()
                .all(|e| run_file_index(&e.file_name().to_string_lossy()).is_some())
        });
    }
    let shard = name
        .strip_prefix("shard-")
        .and_then(|rest| rest.split_once("-of-"))
        .and_then(|(i, n)| format!("{i}/{n}").parse::<Shard>().ok());
    shard.is_some_and(|s| name == format!("shard-{}-of-{}", s.index, s.count))
}

/// A path as a shell word: as it is when it is plain, else in single quotes.
fn shell_word(p: &Path) -> String {
    let s = p.display().to_string();
    let plain = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@%".contains(&b));
    if plain {
        s
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// How to repair run `index` of `campaign` whose record in `dir` is damaged or another
/// run's: re-fly it alone beside `dir` (the record and series come out byte for byte the
/// same) and copy its files back, or delete the record and re-run.
fn refly_help(dir: &Path, campaign: &Campaign, index: u64) -> String {
    let record = record_path(dir, index);
    let rerun = format!(
        "or delete {} and re-run the campaign (or its shard, or the merge) with the same arguments",
        record.display()
    );
    let scenario = dir.join("scenario.toml");
    let beside = match dir.file_name() {
        Some(name) => dir.with_file_name(format!("{}-run_{index:05}", name.to_string_lossy())),
        None => PathBuf::from(format!("run_{index:05}")),
    };
    let scenario_arg = if scenario.is_file() {
        shell_word(&scenario)
    } else {
        "SCENARIO".to_owned()
    };
    format!(
        "re-fly run {index} alone and copy its files back: `sil monte-carlo --scenario {scenario_arg} --seed {} --first-run {index} --runs 1 --out {out} && cp {out}/runs/run_{index:05}.* {runs}/`, {rerun}",
        campaign.base_seed,
        out = shell_word(&beside),
        runs = shell_word(&dir.join("runs")),
    )
}

/// `run_KKKKK.json`, `run_KKKKK.series.csv` or `run_KKKKK.mcap` → (index, is the record).
fn run_file_index(name: &str) -> Option<(u64, bool)> {
    let rest = name.strip_prefix("run_")?;
    let (digits, record) = if let Some(d) = rest.strip_suffix(".series.csv") {
        (d, false)
    } else if let Some(d) = rest.strip_suffix(".mcap") {
        (d, false)
    } else {
        (rest.strip_suffix(".json")?, true)
    };
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((digits.parse().ok()?, record))
}

/// (index, seed, error if the run failed).
pub type RunOutcome = (u64, u64, Option<String>);

/// Fly one run and write its files: its series, then its record, last, so that a record
/// on disk means a run flown to its end. `None` when `stop` cut the flight short: nothing
/// is kept of it (its partial log is removed), so that a re-run of the campaign flies it.
fn fly_one(
    loaded: &LoadedScenario,
    resolved: &[dispersion::Resolved],
    base_seed: u64,
    index: u64,
    dir: &Path,
    record_log: bool,
    stop: Option<&Arc<AtomicBool>>,
) -> Result<Option<RunOutcome>, MonteCarloError> {
    let seed = run_seed(base_seed, index);
    let (dispersed, scenario) = dispersion::disperse(loaded, resolved, seed);
    let outcome = scenario.and_then(|sc| {
        run(
            &sc,
            &RunOptions {
                seed,
                out: record_log.then(|| log_path(dir, index)),
                progress: false,
                single_thread: true,
                pil: None,
                stop: stop.cloned(),
            },
        )
        .map_err(|e| format!("the run failed: {e}"))
    });
    let (summary, error, series) = match outcome {
        Ok(out) if out.interrupted => {
            if record_log {
                let log = log_path(dir, index);
                match std::fs::remove_file(&log) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                        return Err(io_err("remove the log of the interrupted run", &log, e))
                    }
                    _ => {}
                }
            }
            return Ok(None);
        }
        Ok(out) => {
            let mut v = serde_json::to_value(&out.summary)?;
            if let serde_json::Value::Object(m) = &mut v {
                // Wall-clock time: not a result (results are bit-identical).
                m.remove("wall_time_s");
            }
            (Some(v), None, Some(out.series))
        }
        Err(e) => (None, Some(e), None),
    };
    let record = RunRecord {
        index,
        seed,
        dispersed,
        summary,
        error: error.clone(),
    };
    if let Some(series) = &series {
        write_file(&series_path(dir, index), &series_csv(series))?;
    }
    let text = serde_json::to_string_pretty(&record)? + "\n";
    write_file(&record_path(dir, index), &text)?;
    Ok(Some((index, seed, error)))
}

/// The outcome of run `index` when `dir` already holds its record (a re-run of the same
/// campaign after an interruption); `None` when it has none, or one that does not read
/// back as this run's (it is then flown again and its files replaced).
fn already_flown(dir: &Path, campaign: &Campaign, index: u64) -> Option<RunOutcome> {
    let text = std::fs::read_to_string(record_path(dir, index)).ok()?;
    let r: RunRecord = serde_json::from_str(&text).ok()?;
    let seed = run_seed(campaign.base_seed, index);
    let complete = r.index == index && r.seed == seed && (r.summary.is_none() || series_path(dir, index).is_file());
    complete.then_some((index, seed, r.error))
}

/// `interrupted.json` of a campaign directory: written when a stop signal ended the
/// campaign before all its runs were flown, removed when a run of the campaign starts.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Interruption {
    /// [`FORMAT`].
    pub format: String,
    /// The build that flew the runs recorded ([`crate::log::GIT_REVISION`]): only the same
    /// build resumes the campaign (another one flies it again from the start).
    pub git_revision: String,
    /// Runs recorded.
    pub runs_flown: u64,
    /// Runs without a record, ascending.
    pub not_flown: Vec<u64>,
    /// Of those, the runs in flight when the signal came (cut short, nothing kept).
    pub interrupted_in_flight: Vec<u64>,
    /// What to do.
    pub help: String,
}

/// Path of a campaign directory's [`Interruption`] note.
#[must_use]
pub fn interruption_path(dir: &Path) -> PathBuf {
    dir.join("interrupted.json")
}

/// Whether a campaign in `dir` resumes an interrupted one: `dir` holds the
/// [`Interruption`] note of this build and the `campaign.json` of the same campaign.
fn resumable(dir: &Path, campaign: &Campaign) -> bool {
    let Ok(text) = std::fs::read_to_string(interruption_path(dir)) else {
        return false;
    };
    let Ok(note) = serde_json::from_str::<Interruption>(&text) else {
        tracing::warn!(
            "{}: not an interruption note; the campaign is flown from the start",
            interruption_path(dir).display()
        );
        return false;
    };
    if note.git_revision != crate::log::GIT_REVISION {
        tracing::warn!(
            "{}: the interrupted campaign was flown by revision {}, this build is {}: it is flown again from the start",
            dir.display(),
            note.git_revision,
            crate::log::GIT_REVISION
        );
        return false;
    }
    read_campaign(dir).is_ok_and(|old| old == *campaign)
}

/// The runs of a campaign that a stop signal kept from being flown: none of them has a
/// record, so running the same command again flies them (and only them, as long as the
/// directory keeps the records of the others).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Unflown {
    /// Runs in flight when the signal came, cut short after their current tick (nothing of
    /// them is kept).
    pub interrupted: Vec<u64>,
    /// Runs not started.
    pub not_started: Vec<u64>,
}

impl Unflown {
    /// No run was left unflown.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.interrupted.is_empty() && self.not_started.is_empty()
    }

    /// Every run left unflown, ascending.
    #[must_use]
    pub fn all(&self) -> Vec<u64> {
        let mut v: Vec<u64> = self.interrupted.iter().chain(&self.not_started).copied().collect();
        v.sort_unstable();
        v
    }
}

/// Run a campaign (this machine's shard of it) into `options.out`, then write its
/// aggregate. Individual run failures are recorded, not fatal.
pub fn run_campaign(loaded: &LoadedScenario, options: &CampaignOptions) -> Result<CampaignReport, MonteCarloError> {
    run_campaign_with_stop(loaded, options, None).map(|(report, _)| report)
}

/// [`run_campaign`] that ends early once `stop` is set (by [`crate::signals`]): no run is
/// started after it, the runs in flight end after their current tick and are not recorded,
/// no aggregate is written, and `interrupted.json` ([`Interruption`]) lists the runs not
/// flown; the report holds the runs flown, [`Unflown`] the others. The same campaign run
/// again into that directory by the same build (without `force`) keeps the runs recorded
/// and flies only the others. Uninterrupted, or resumed to its end, it leaves the files
/// [`run_campaign`] writes, byte for byte.
pub fn run_campaign_with_stop(
    loaded: &LoadedScenario,
    options: &CampaignOptions,
    stop: Option<Arc<AtomicBool>>,
) -> Result<(CampaignReport, Unflown), MonteCarloError> {
    if options.runs == 0 {
        return Err(MonteCarloError::NoRuns);
    }
    if options.first_run.checked_add(options.runs).is_none() {
        return Err(MonteCarloError::IndexOverflow {
            first_run: options.first_run,
            runs: options.runs,
        });
    }
    let resolved = dispersion::resolve_all(&loaded.scenario).map_err(|error| MonteCarloError::Dispersion {
        origin: loaded.origin.clone(),
        error,
    })?;
    let campaign = Campaign::new(
        loaded,
        options.base_seed,
        options.first_run,
        options.runs,
        options.shard,
    );
    let indices = campaign.shard_indices();
    if indices.is_empty() {
        return Err(MonteCarloError::EmptyShard {
            shard: options.shard,
            first_run: options.first_run,
            runs: options.runs,
        });
    }
    let dir = options.out.as_path();
    // After an interruption (its note in the directory, the same campaign, the same
    // build) the runs recorded are kept and only the others flown; otherwise the
    // directory is prepared afresh.
    let resuming = !options.force && resumable(dir, &campaign);
    if !resuming {
        prepare_dir(dir, &campaign, options.force)?;
    }
    let note = interruption_path(dir);
    match std::fs::remove_file(&note) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io_err("remove", &note, e)),
        _ => {}
    }
    let done: BTreeMap<u64, RunOutcome> = if resuming {
        indices
            .iter()
            .filter_map(|&i| already_flown(dir, &campaign, i).map(|o| (i, o)))
            .collect()
    } else {
        BTreeMap::new()
    };
    let to_fly: Vec<u64> = indices.iter().copied().filter(|i| !done.contains_key(i)).collect();
    let pool = worker_pool(options.jobs, options.worker_nice)?;
    let bar = progress_bar(options.progress, to_fly.len() as u64, &campaign.scenario);
    let failed = AtomicU64::new(0);
    let stopped = || stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst));
    // (index, outcome): `None` for a run not flown (not started, or cut short).
    let results: Vec<(u64, Result<Option<RunOutcome>, MonteCarloError>, bool)> = pool.install(|| {
        to_fly
            .par_iter()
            .map(|&i| {
                if stopped() {
                    return (i, Ok(None), false);
                }
                let r = fly_one(
                    loaded,
                    &resolved,
                    options.base_seed,
                    i,
                    dir,
                    options.record_logs,
                    stop.as_ref(),
                );
                if let Some(b) = &bar {
                    if matches!(&r, Ok(Some((_, _, Some(_)))) | Err(_)) {
                        failed.fetch_add(1, Ordering::Relaxed);
                        b.set_message(format!("{} failed", failed.load(Ordering::Relaxed)));
                    }
                    b.inc(1);
                }
                (i, r, true)
            })
            .collect()
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut runs: Vec<RunOutcome> = done.into_values().collect();
    let mut unflown = Unflown::default();
    for (i, r, started) in results {
        match r? {
            Some(outcome) => runs.push(outcome),
            None if started => unflown.interrupted.push(i),
            None => unflown.not_started.push(i),
        }
    }
    runs.sort_by_key(|r| r.0);
    if unflown.is_empty() {
        write_aggregate(&options.out, &campaign)?;
    } else {
        let note = Interruption {
            format: FORMAT.to_owned(),
            git_revision: crate::log::GIT_REVISION.to_owned(),
            runs_flown: runs.len() as u64,
            not_flown: unflown.all(),
            interrupted_in_flight: unflown.interrupted.clone(),
            help: "a stop signal (SIGINT, SIGTERM or SIGHUP) ended the campaign: the runs of not_flown have no record; run the same command again to fly them (and only them) and write the aggregate".to_owned(),
        };
        let text = serde_json::to_string_pretty(&note)? + "\n";
        write_file(&interruption_path(dir), &text)?;
    }
    Ok((
        CampaignReport {
            runs,
            out: options.out.clone(),
        },
        unflown,
    ))
}

fn progress_bar(enabled: bool, len: u64, name: &str) -> Option<indicatif::ProgressBar> {
    if !enabled {
        return None;
    }
    let bar = indicatif::ProgressBar::with_draw_target(Some(len), indicatif::ProgressDrawTarget::stderr());
    if bar.is_hidden() {
        return None;
    }
    let style =
        indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} runs {msg} ({elapsed}, ETA {eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(name.to_owned());
    Some(bar)
}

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

/// Read the run records of `campaign` (its shard: all runs of a whole or merged campaign)
/// from `dir/runs`, in index order.
pub fn read_records(dir: &Path, campaign: &Campaign) -> Result<Vec<RunRecord>, MonteCarloError> {
    let mut out = Vec::with_capacity(campaign.runs as usize);
    for i in campaign.shard_indices() {
        let path = record_path(dir, i);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(source) => return Err(MonteCarloError::ReadRecord { path, source }),
        };
        out.push(parse_record(dir, campaign, i, &text)?);
    }
    Ok(out)
}

/// The record of run `i` of `campaign` from the text of `dir`'s `runs/run_KKKKK.json`:
/// it must read and be run `i` with its derived seed; the error says how to re-fly it.
fn parse_record(dir: &Path, campaign: &Campaign, i: u64, text: &str) -> Result<RunRecord, MonteCarloError> {
    let path = record_path(dir, i);
    let r: RunRecord = match serde_json::from_str(text) {
        Ok(r) => r,
        Err(source) => {
            return Err(MonteCarloError::ParseRecord {
                path,
                source,
                refly: refly_help(dir, campaign, i),
            })
        }
    };
    let seed = run_seed(campaign.base_seed, i);
    if r.index != i || r.seed != seed {
        return Err(MonteCarloError::WrongRecord {
            path,
            found_index: r.index,
            found_seed: r.seed,
            index: i,
            seed,
            refly: refly_help(dir, campaign, i),
        });
    }
    Ok(r)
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

/// Per time step and channel: sum, count, min, max of the finite values.
#[derive(Clone, Copy)]
struct Cell {
    sum: f64,
    n: u64,
    min: f64,
    max: f64,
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
    Ok((aggregate, curves))
}

/// Check that merging into `out` writes or removes none of the shards' files: `out` and
/// `out/runs` are none of the shard directories (or their `runs/`), and no file that
/// [`prepare_dir`] removes or the merge writes is a shard's file, by path (`..` and
/// symbolic links resolved) or by device and inode (hard links).
fn check_merge_outputs(dirs: &[PathBuf], out: &Path, indices: std::ops::Range<u64>) -> Result<(), MonteCarloError> {
    let mut inputs = crate::outputs::Inputs::new();
    for d in dirs {
        inputs.add_dir("the shard's", d);
        inputs.add_dir("the shard's", &d.join("runs"));
    }
    let runs = out.join("runs");
    let mut written = vec![out.to_path_buf(), runs.clone()];
    for f in ["campaign.json", "scenario.toml", "aggregate.json", "curves.csv"] {
        written.push(out.join(f));
    }
    // The run files prepare_dir removes.
    if let Ok(entries) = std::fs::read_dir(&runs) {
        for e in entries.flatten() {
            if run_file_index(&e.file_name().to_string_lossy()).is_some() {
                written.push(e.path());
            }
        }
    }
    for i in indices {
        written.push(record_path(out, i));
        written.push(series_path(out, i));
    }
    for path in &written {
        inputs
            .check("--out", path)
            .map_err(|source| MonteCarloError::MergeOverwrites {
                out: out.to_path_buf(),
                path: path.clone(),
                reason: source.reason(),
                source,
            })?;
    }
    Ok(())
}

/// Merge shard directories into `out`: check that they are the shards of one campaign,
/// each present once, each with exactly its runs; copy the run files into `out/runs`;
/// write `campaign.json` (shard 0/1) and the aggregate as one machine would.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<CampaignReport, MonteCarloError> {
    let Some(first_dir) = dirs.first() else {
        return Err(MonteCarloError::NoShards);
    };
    let campaigns: Vec<Campaign> = dirs.iter().map(|d| read_campaign(d)).collect::<Result<_, _>>()?;
    let first = &campaigns[0];
    for (d, c) in dirs.iter().zip(&campaigns).skip(1) {
        let diff = first.differences(c);
        if !diff.is_empty() {
            return Err(MonteCarloError::NotSameCampaign {
                first: first_dir.clone(),
                other: d.clone(),
                differences: diff,
            });
        }
    }
    check_merge_outputs(dirs, out, first.indices())?;
    let mut by_shard: BTreeMap<u64, &PathBuf> = BTreeMap::new();
    for (d, c) in dirs.iter().zip(&campaigns) {
        if let Some(other) = by_shard.insert(c.shard.index, d) {
            return Err(MonteCarloError::ShardTwice {
                shard: c.shard,
                first: other.clone(),
                second: d.clone(),
            });
        }
    }
    let missing: Vec<u64> = (0..first.shard.count).filter(|i| !by_shard.contains_key(i)).collect();
    if !missing.is_empty() {
        return Err(MonteCarloError::MissingShards {
            missing,
            count: first.shard.count,
        });
    }
    // Every shard holds exactly its runs (records and series of the runs that flew).
    for (d, c) in dirs.iter().zip(&campaigns) {
        let runs_dir = d.join("runs");
        let entries = match std::fs::read_dir(&runs_dir) {
            Ok(entries) => entries,
            Err(source) => return Err(MonteCarloError::ReadShardRuns { dir: runs_dir, source }),
        };
        let mut names: Vec<String> = entries
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        for name in &names {
            if let Some((i, _)) = run_file_index(name) {
                if !c.indices().contains(&i) || !c.shard.holds(i) {
                    return Err(MonteCarloError::RunNotOfShard {
                        path: runs_dir.join(name),
                        index: i,
                        shard: c.shard,
                        campaign_runs: c.indices(),
                    });
                }
            }
        }
        let absent: Vec<u64> = c
            .shard_indices()
            .into_iter()
            .filter(|&i| !record_path(d, i).exists())
            .collect();
        if !absent.is_empty() {
            return Err(MonteCarloError::ShardIncomplete {
                dir: d.clone(),
                shard: c.shard,
                absent,
            });
        }
    }
    let merged = Campaign {
        shard: Shard::ALL,
        ..first.clone()
    };
    // Read and check every source file before the output directory is touched, so a
    // damaged shard is named as it is and leaves no half-merged directory behind.
    let mut runs = Vec::new();
    for i in merged.indices() {
        let d = by_shard[&(i % first.shard.count)];
        let src = record_path(d, i);
        let text = std::fs::read_to_string(&src).map_err(|e| io_err("read", &src, e))?;
        let r = parse_record(d, first, i, &text)?;
        let series = series_path(d, i);
        if series.exists() {
            read_series(&series)?;
        }
        runs.push((i, r.seed, r.error));
    }
    prepare_dir(out, &merged, force)?;
    for i in merged.indices() {
        let d = by_shard[&(i % first.shard.count)];
        let dst = record_path(out, i);
        std::fs::copy(record_path(d, i), &dst).map_err(|e| io_err("copy the run record to", &dst, e))?;
        let series = series_path(d, i);
        if series.exists() {
            let dst = series_path(out, i);
            std::fs::copy(&series, &dst).map_err(|e| io_err("copy the series to", &dst, e))?;
        }
    }
    write_aggregate(out, &merged)?;
    Ok(CampaignReport {
        runs,
        out: out.to_path_buf(),
    })
}

/// Why a campaign, a merge or the reading of a campaign directory failed. Each message
/// names what is wrong and where (the file, the option), and says how to fix it.
#[derive(Debug)]
#[non_exhaustive]
pub enum MonteCarloError {
    /// `--shard` is not `I/N` with 0 ≤ I < N.
    BadShard {
        /// The text given.
        given: String,
    },
    /// `--runs 0`.
    NoRuns,
    /// `--first-run` + `--runs` passes 2^64 − 1.
    IndexOverflow {
        /// `--first-run`.
        first_run: u64,
        /// `--runs`.
        runs: u64,
    },
    /// A `[[dispersion]]` entry of the scenario does not resolve.
    Dispersion {
        /// The scenario's origin.
        origin: ScenarioOrigin,
        /// The bad entry.
        error: DispersionError,
    },
    /// The shard holds none of the campaign's runs.
    EmptyShard {
        /// `--shard`.
        shard: Shard,
        /// `--first-run`.
        first_run: u64,
        /// `--runs`.
        runs: u64,
    },
    /// The worker threads did not start.
    WorkerPool {
        /// Threads asked for.
        jobs: usize,
        /// Why.
        source: rayon::ThreadPoolBuildError,
    },
    /// A file or directory of the output could not be written, created, read or removed.
    Io {
        /// What was attempted (`write`, `create the directory`, …).
        what: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A result did not turn into JSON.
    Json(serde_json::Error),
    /// `campaign.json` cannot be read.
    ReadCampaign {
        /// Its path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// `campaign.json` is not a campaign file.
    ParseCampaign {
        /// Its path.
        path: PathBuf,
        /// The JSON error (with its line and column).
        source: serde_json::Error,
    },
    /// `--out` is a file.
    OutIsAFile {
        /// `--out`.
        dir: PathBuf,
    },
    /// `--out` holds a `campaign.json` that does not read.
    UnreadableCampaign {
        /// `--out`.
        dir: PathBuf,
        /// Why it does not read ([`MonteCarloError::ReadCampaign`] or
        /// [`MonteCarloError::ParseCampaign`]).
        source: Box<MonteCarloError>,
    },
    /// `--out` holds another campaign.
    OtherCampaign {
        /// `--out`.
        dir: PathBuf,
        /// How the campaigns differ ([`Campaign::differences`], then the shard).
        differences: Vec<String>,
    },
    /// `--out` holds no `campaign.json` but files a campaign does not write.
    ForeignDir {
        /// `--out`.
        dir: PathBuf,
        /// The foreign entries, sorted.
        entries: Vec<String>,
    },
    /// A run's series file cannot be read.
    ReadSeries {
        /// Its path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A series file's header is not this version's.
    SeriesHeader {
        /// Its path.
        path: PathBuf,
    },
    /// A series file's line is not a row of numbers.
    SeriesRow {
        /// Its path.
        path: PathBuf,
        /// 1-based line.
        line: usize,
    },
    /// A series row's time is off the 1 Hz grid.
    SeriesTime {
        /// Its path.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// \[s\] The time read.
        time_s: f64,
        /// The sample the row should be.
        sample: usize,
    },
    /// A run's record cannot be read.
    ReadRecord {
        /// Its path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A run's record is not a run record.
    ParseRecord {
        /// Its path.
        path: PathBuf,
        /// The JSON error (with its line and column).
        source: serde_json::Error,
        /// How to re-fly the run.
        refly: String,
    },
    /// A run's record is another run's.
    WrongRecord {
        /// Its path.
        path: PathBuf,
        /// The run it holds.
        found_index: u64,
        /// The seed it holds.
        found_seed: u64,
        /// The run expected.
        index: u64,
        /// Its seed.
        seed: u64,
        /// How to re-fly the run.
        refly: String,
    },
    /// `mc-merge` without a shard directory.
    NoShards,
    /// The merge would write or remove one of the shards' files.
    MergeOverwrites {
        /// `--out`.
        out: PathBuf,
        /// The file the merge would write.
        path: PathBuf,
        /// Why it may not ([`OutputError::reason`], as it was when checked).
        reason: String,
        /// The check's error.
        source: OutputError,
    },
    /// Two directories are shards of different campaigns.
    NotSameCampaign {
        /// The first directory.
        first: PathBuf,
        /// The other.
        other: PathBuf,
        /// How the campaigns differ.
        differences: Vec<String>,
    },
    /// A shard is given twice.
    ShardTwice {
        /// The shard.
        shard: Shard,
        /// Its first directory.
        first: PathBuf,
        /// Its second.
        second: PathBuf,
    },
    /// Shards of the campaign are missing.
    MissingShards {
        /// Their indices, ascending.
        missing: Vec<u64>,
        /// The shard count.
        count: u64,
    },
    /// A shard's `runs/` cannot be read.
    ReadShardRuns {
        /// The directory.
        dir: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A shard's `runs/` holds a file of a run that is not the shard's.
    RunNotOfShard {
        /// The file.
        path: PathBuf,
        /// Its run.
        index: u64,
        /// The shard.
        shard: Shard,
        /// The campaign's run indices.
        campaign_runs: std::ops::Range<u64>,
    },
    /// A shard lacks records of its runs.
    ShardIncomplete {
        /// The shard's directory.
        dir: PathBuf,
        /// The shard.
        shard: Shard,
        /// The runs without a record, ascending.
        absent: Vec<u64>,
    },
}

/// What to do about a directory that is not this campaign's.
const FORCE_HELP: &str = "choose another --out (a new or empty directory), or pass --force to write the campaign into this one (its run files, campaign.json, scenario.toml, aggregate.json and curves.csv are replaced; other files stay)";

/// The first `n` of `items`, then `, …` if there are more.
fn first_of<T: fmt::Display>(items: &[T], n: usize) -> String {
    let shown: Vec<String> = items.iter().take(n).map(ToString::to_string).collect();
    format!("{}{}", shown.join(", "), if items.len() > n { ", …" } else { "" })
}

impl fmt::Display for MonteCarloError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadShard { given } => write!(
                f,
                "`{given}` is not a shard: write I/N with 0 ≤ I < N, e.g. 0/4 (Slurm: $SLURM_ARRAY_TASK_ID/N)"
            ),
            Self::NoRuns => f.write_str("--runs must be at least 1"),
            Self::IndexOverflow { first_run, runs } => write!(
                f,
                "--first-run {first_run} --runs {runs}: the run indices would pass 2^64 − 1\n  = help: give a smaller --first-run or fewer --runs"
            ),
            Self::Dispersion { origin, error } => write!(f, "{origin}: {}", error.message),
            Self::EmptyShard { shard, first_run, runs } => write!(
                f,
                "shard {shard} of runs {first_run}..{} holds no run\n  = help: use fewer shards than runs",
                first_run + runs
            ),
            Self::WorkerPool { jobs, source } => write!(f, "cannot start {jobs} worker threads: {source}"),
            Self::Io { what, path, source } => write!(
                f,
                "cannot {what} {}: {source}\n  = help: check that the directory is writable (or choose another --out)",
                path.display()
            ),
            Self::Json(e) => write!(f, "{e}"),
            Self::ReadCampaign { path, source } => write!(
                f,
                "cannot read {}: {source}\n  = help: give the --out directory of a `sil monte-carlo` run (it holds campaign.json and runs/)",
                path.display()
            ),
            Self::ParseCampaign { path, source } => write!(
                f,
                "{}:{}:{}: not a campaign file: {source}\n  = help: the file was not written by this version of sil, or is damaged",
                path.display(),
                source.line(),
                source.column()
            ),
            Self::OutIsAFile { dir } => write!(
                f,
                "--out {}: that is a file, not a directory\n  = help: choose another --out (a new or empty directory)",
                dir.display()
            ),
            Self::UnreadableCampaign { dir, source } => write!(
                f,
                "{} holds a campaign.json that does not read ({})\n  = help: {FORCE_HELP}",
                dir.display(),
                source.to_string().lines().next().unwrap_or_default()
            ),
            Self::OtherCampaign { dir, differences } => write!(
                f,
                "{} holds another campaign ({})\n  = help: choose another --out, or pass --force to replace it",
                dir.display(),
                differences.join(", ")
            ),
            Self::ForeignDir { dir, entries } => write!(
                f,
                "{} is not a campaign directory: it holds no campaign.json but other files ({})\n  = help: {FORCE_HELP}",
                dir.display(),
                first_of(entries, 5)
            ),
            Self::ReadSeries { path, source } => write!(
                f,
                "cannot read {}: {source}\n  = help: every run that flew has its series file beside its record",
                path.display()
            ),
            Self::SeriesHeader { path } => write!(
                f,
                "{}:1: unexpected header (expected `{}`)\n  = help: the file was not written by this version of sil; re-run the campaign",
                path.display(),
                series_header()
            ),
            Self::SeriesRow { path, line } => write!(
                f,
                "{}:{line}: not a row of {} numbers\n  = help: the file is damaged; re-run this run",
                path.display(),
                CHANNELS.len() + 1
            ),
            Self::SeriesTime {
                path,
                line,
                time_s,
                sample,
            } => write!(
                f,
                "{}:{line}: time {time_s} s is not sample {sample} of the {SERIES_RATE_HZ} Hz grid\n  = help: the file is damaged; re-run this run",
                path.display()
            ),
            Self::ReadRecord { path, source } => write!(
                f,
                "cannot read {}: {source}\n  = help: the run is missing; re-run the campaign (or its shard)",
                path.display()
            ),
            Self::ParseRecord { path, source, refly } => write!(
                f,
                "{}:{}:{}: not a run record: {source}\n  = help: the file is damaged; {refly}",
                path.display(),
                source.line(),
                source.column()
            ),
            Self::WrongRecord {
                path,
                found_index,
                found_seed,
                index,
                seed,
                refly,
            } => write!(
                f,
                "{}: holds run {found_index} with seed {found_seed}, expected run {index} with seed {seed}\n  = help: the file belongs to another campaign or run; {refly}",
                path.display()
            ),
            Self::NoShards => f.write_str("give at least one shard directory"),
            Self::MergeOverwrites { out, path, reason, .. } => write!(
                f,
                "--out {}: the merge writes {}, which {reason}",
                out.display(),
                path.display()
            ),
            Self::NotSameCampaign {
                first,
                other,
                differences,
            } => write!(
                f,
                "{} and {} are not shards of the same campaign: {}\n  = help: merge only the directories of one `sil monte-carlo` campaign (same scenario file, --seed, --first-run, --runs and shard count)",
                first.display(),
                other.display(),
                differences.join(", ")
            ),
            Self::ShardTwice { shard, first, second } => write!(
                f,
                "shard {shard} is given twice: {} and {}\n  = help: give each shard's directory once",
                first.display(),
                second.display()
            ),
            Self::MissingShards { missing, count } => {
                let missing: Vec<String> = missing.iter().map(|i| format!("{i}/{count}")).collect();
                write!(
                    f,
                    "shard(s) {} of the campaign are missing\n  = help: give the directories of all {count} shards",
                    missing.join(", ")
                )
            }
            Self::ReadShardRuns { dir, source } => write!(
                f,
                "cannot read the directory {}: {source}\n  = help: a shard directory holds campaign.json and runs/",
                dir.display()
            ),
            Self::RunNotOfShard {
                path,
                index,
                shard,
                campaign_runs,
            } => {
                let owner = if campaign_runs.contains(index) {
                    format!("it belongs to shard {}/{}", index % shard.count, shard.count)
                } else {
                    format!("the campaign has runs {}..{}", campaign_runs.start, campaign_runs.end)
                };
                write!(
                    f,
                    "{}: run {index} is not a run of shard {shard} ({owner})\n  = help: remove the file, or re-run the shard into a clean directory",
                    path.display()
                )
            }
            Self::ShardIncomplete { dir, shard, absent } => write!(
                f,
                "{}: shard {shard} lacks the records of {} run(s): {}\n  = help: the shard did not finish; re-run it (same arguments)",
                dir.display(),
                absent.len(),
                first_of(absent, 10)
            ),
        }
    }
}

impl std::error::Error for MonteCarloError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::WorkerPool { source, .. } => Some(source),
            Self::Io { source, .. }
            | Self::ReadCampaign { source, .. }
            | Self::ReadSeries { source, .. }
            | Self::ReadRecord { source, .. }
            | Self::ReadShardRuns { source, .. } => Some(source),
            Self::Json(source) | Self::ParseCampaign { source, .. } | Self::ParseRecord { source, .. } => Some(source),
            Self::UnreadableCampaign { source, .. } => Some(source.as_ref()),
            Self::MergeOverwrites { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<serde_json::Error> for MonteCarloError {
    fn from(e: serde_json::Error) -> Self {
        Self::Json(e)
    }
}

#[cfg(test)]
mod unit {
    use super::*;

    #[cfg(target_os = "linux")]
    #[test]
    fn campaign_workers_run_at_the_requested_nice_and_the_caller_keeps_its_own() {
        use crate::sched::proc_view::own_nice;
        let base = own_nice();
        for nice in [0, 4, DEFAULT_WORKER_NICE] {
            let pool = worker_pool(2, nice).unwrap();
            let workers: Vec<i32> = pool.broadcast(|_| own_nice());
            assert_eq!(workers, vec![(base + i32::from(nice)).min(19); 2], "nice {nice}");
        }
        assert_eq!(own_nice(), base);
    }

    #[test]
    fn run_seed_is_splitmix64() {
        // SplitMix64 seeded with 0: first outputs 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4.
        assert_eq!(run_seed(0, 0), 0xE220_A839_7B1D_CDAF);
        // Index 1 of base 0 is the state φ, i.e. SplitMix64's second output from 0.
        assert_eq!(run_seed(0, 1), 0x6E78_9E6A_A1B9_65F4);
        assert_ne!(run_seed(1, 0), run_seed(0, 1));
    }

    #[test]
    fn shards_parse_and_partition() {
        let s: Shard = "1/3".parse().unwrap();
        assert_eq!(s, Shard { index: 1, count: 3 });
        assert!("3/3".parse::<Shard>().is_err());
        assert!("0/0".parse::<Shard>().is_err());
        assert!("a/2".parse::<Shard>().is_err());
        assert!("1".parse::<Shard>().is_err());
        let held: Vec<u64> = (0..7).filter(|&i| s.holds(i)).collect();
        assert_eq!(held, vec![1, 4]);
    }

    #[test]
    fn stats_skip_missing_and_name_the_extreme_runs() {
        let s = stats(&[
            (3, Some(2.0)),
            (4, None),
            (5, Some(f64::NAN)),
            (6, Some(4.0)),
            (7, Some(0.0)),
        ]);
        assert_eq!(s.count, 3);
        assert_eq!(s.skipped, 2);
        assert_eq!(s.mean, Some(2.0));
        assert_eq!(s.std, Some(2.0));
        assert_eq!(
            (s.min, s.min_run, s.max, s.max_run),
            (Some(0.0), Some(7), Some(4.0), Some(6))
        );
    }

    #[test]
    fn floats_format_shortest_and_read_back() {
        for x in [0.1, 1.0, -3.5e-9, 6843.123456789, 1e300, f64::MIN_POSITIVE] {
            assert_eq!(fmt_f64(x).parse::<f64>().unwrap(), x);
        }
        assert_eq!(fmt_f64(f64::NAN), "NaN");
        assert!(fmt_f64(f64::NAN).parse::<f64>().unwrap().is_nan());
        assert_eq!(run_file_index("run_00012.json"), Some((12, true)));
        assert_eq!(run_file_index("run_00012.series.csv"), Some((12, false)));
        assert_eq!(run_file_index("run_x.json"), None);
    }
}
