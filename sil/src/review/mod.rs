//! Reviewing a recorded flight: the summary from the log alone ([`summary_from_log`]),
//! bit-exact replay of the flight software against the recorded inputs and what-if
//! replays with changed parameters ([`replay`]), and CSV export ([`export_csv`]).
//!
//! A replay feeds the recorded plant → fsw messages, rebuilt into their wire frames
//! (`interfaces::wire::frame_message` of the recorded postcard bytes), in log order,
//! into a fresh fsw built from the configuration recorded in the log, and compares every
//! frame the fsw sends with the recorded one, byte for byte. The fsw is open loop
//! against the recording: a what-if replay sees the inputs of the recorded flight, not
//! of the flight its changed parameters would have flown.

use std::collections::BTreeMap;
use std::fmt;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use crate::log::{self, LogError, LogItem, LogMetadata, MessageRef};
use crate::scenario::{self, LoadedScenario, ScenarioOrigin};

mod diff;
mod export;
mod log_data;
mod replayer;
mod what_if;

pub use diff::{bus_json, flatten_json};
pub use export::{export_csv, ExportReport};
pub use log_data::{load_flight, summary_from_log, FlightData, LogSummary};
pub use replayer::{replay, replay_with_stop, Divergence, ReplayOptions, ReplayReport, SignalDiff};

/// Why a log could not be reviewed.
#[derive(Debug)]
#[non_exhaustive]
pub enum ReviewError {
    /// The file could not be read, or is not MCAP.
    Log(LogError),
    /// The file is MCAP but not a SIL log, or its run metadata is unusable.
    NotSilLog {
        /// The log.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// The log was written by a build this one cannot replay or read.
    Version {
        /// The log.
        path: PathBuf,
        /// Which version (`log format`, `schema`, `fsw`).
        what: &'static str,
        /// The log's.
        log: String,
        /// This build's.
        this: String,
    },
    /// The scenario recorded in the log does not load with this build.
    Scenario {
        /// The log.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A `--set` or `--config` override is invalid.
    Override {
        /// Which override.
        which: String,
        /// Why.
        message: String,
        /// How to fix it.
        help: String,
    },
    /// A recorded message does not decode.
    BadMessage {
        /// The log.
        path: PathBuf,
        /// Topic.
        topic: String,
        /// \[s\] log time.
        time_s: f64,
        /// Why.
        reason: String,
    },
    /// The fsw failed during the replay.
    Fsw(String),
    /// Writing an output file failed.
    Output {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

impl fmt::Display for ReviewError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReviewError::Log(e) => write!(f, "{e}"),
            ReviewError::NotSilLog { path, reason } => write!(
                f,
                "{}: not a SIL log: {reason}\n  = help: pass a log written by `sil run --out`",
                path.display()
            ),
            ReviewError::Version { path, what, log, this } => write!(
                f,
                "{}: cannot replay a log of {what} version {log} with this build ({what} version {this})\n  = help: check out the revision that wrote the log (its `git_revision` is in `sil inspect`), build it and replay with that `sil`",
                path.display()
            ),
            ReviewError::Scenario { path, message } => write!(
                f,
                "{}: the scenario recorded in the log does not load with this build: {message}",
                path.display()
            ),
            ReviewError::Override { which, message, help } => write!(f, "{which}: {message}\n  = help: {help}"),
            ReviewError::BadMessage {
                path,
                topic,
                time_s,
                reason,
            } => write!(
                f,
                "{}: the {topic} message at t = {time_s:.3} s does not decode: {reason}\n  = help: the log is damaged or was written by another build",
                path.display()
            ),
            ReviewError::Fsw(e) => write!(f, "the replayed fsw failed: {e}"),
            ReviewError::Output { path, message } => write!(f, "{}: {message}", path.display()),
        }
    }
}

impl std::error::Error for ReviewError {}

impl From<LogError> for ReviewError {
    fn from(e: LogError) -> Self {
        ReviewError::Log(e)
    }
}

/// The run metadata of a log and its scenario, checked for this build.
#[derive(Debug, Clone)]
pub struct RecordedRun {
    /// The `sil` metadata record.
    pub meta: LogMetadata,
    /// The scenario recorded in it, loaded.
    pub scenario: LoadedScenario,
}

fn recorded_run(path: &Path, map: &BTreeMap<String, String>) -> Result<RecordedRun, ReviewError> {
    let meta = LogMetadata::from_map(map).ok_or_else(|| ReviewError::NotSilLog {
        path: path.to_owned(),
        reason: "the `sil` metadata record lacks a required key".to_owned(),
    })?;
    if !log::READABLE_LOG_FORMATS.contains(&meta.log_format) {
        return Err(ReviewError::Version {
            path: path.to_owned(),
            what: "log format",
            log: meta.log_format.to_string(),
            this: format!("{:?}", log::READABLE_LOG_FORMATS),
        });
    }
    if meta.schema_version != interfaces::SCHEMA_VERSION {
        return Err(ReviewError::Version {
            path: path.to_owned(),
            what: "message schema",
            log: meta.schema_version.to_string(),
            this: interfaces::SCHEMA_VERSION.to_string(),
        });
    }
    let origin = ScenarioOrigin::File(PathBuf::from(format!("{}[scenario.source]", path.display())));
    let scenario = scenario::parse(&meta.scenario_source, origin).map_err(|e| ReviewError::Scenario {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    Ok(RecordedRun { meta, scenario })
}

fn need_meta<'a>(path: &Path, run: &'a Option<RecordedRun>) -> Result<&'a RecordedRun, ReviewError> {
    run.as_ref().ok_or_else(|| ReviewError::NotSilLog {
        path: path.to_owned(),
        reason: "a message comes before the `sil` metadata record".to_owned(),
    })
}

fn bad_message(path: &Path, m: &MessageRef<'_>, reason: String) -> ReviewError {
    ReviewError::BadMessage {
        path: path.to_owned(),
        topic: m.topic.to_owned(),
        time_s: m.log_time_ns as f64 * 1e-9,
        reason,
    }
}

/// [`log::stream_log`] with a callback that may fail: the first error stops the reading
/// and is returned.
fn stream_fallible(
    path: &Path,
    mut on_item: impl FnMut(LogItem<'_>) -> Result<ControlFlow<()>, ReviewError>,
) -> Result<log::StreamEnd, ReviewError> {
    let mut failure = None;
    let end = log::stream_log(path, |item| match on_item(item) {
        Ok(flow) => flow,
        Err(e) => {
            failure = Some(e);
            ControlFlow::Break(())
        }
    })?;
    match failure {
        Some(e) => Err(e),
        None => Ok(end),
    }
}

const CONTINUE: Result<ControlFlow<()>, ReviewError> = Ok(ControlFlow::Continue(()));
