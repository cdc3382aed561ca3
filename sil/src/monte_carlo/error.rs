//! [`MonteCarloError`]: why a campaign, a merge or the reading of a campaign directory failed.

use std::fmt;
use std::path::PathBuf;

use super::curves::series_header;
use super::Shard;
use crate::dispersion::DispersionError;
use crate::outputs::OutputError;
use crate::scenario::ScenarioOrigin;
use crate::series::{CHANNELS, SERIES_RATE_HZ};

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
        /// How the campaigns differ ([`super::Campaign::differences`], then the shard).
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
        source: Box<OutputError>,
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
            Self::MergeOverwrites { source, .. } => Some(source.as_ref()),
            _ => None,
        }
    }
}

impl From<serde_json::Error> for MonteCarloError {
    fn from(e: serde_json::Error) -> Self {
        Self::Json(e)
    }
}
