//! Flying a campaign: the worker pool, one run's files, and the campaign runner with its
//! stop signal.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use super::aggregate::write_aggregate;
use super::curves::series_csv;
use super::directory::{io_err, prepare_dir, write_file};
use super::resume::{already_flown, interruption_path, resumable, Interruption, Unflown};
use super::{log_path, record_path, run_seed, series_path, Campaign, MonteCarloError, RunRecord, Shard, FORMAT};
use crate::dispersion;
use crate::run::{run, RunOptions};
use crate::scenario::LoadedScenario;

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
pub(super) fn worker_pool(jobs: usize, nice: u8) -> Result<rayon::ThreadPool, MonteCarloError> {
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
