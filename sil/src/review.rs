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

use std::collections::{BTreeMap, VecDeque};
use std::fmt;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use interfaces::wire::{self, MAX_FRAME_LEN};
use interfaces::{BusMessage, Topic};
use serde::Serialize;
use serde_json::Value as Json;

use crate::fold::{EndRecord, FlightFold};
use crate::log::{self, Damage, LogError, LogItem, LogMetadata, LogWriter, MessageRef, END_TOPIC, TRUTH_TOPIC};
use crate::run::FswSide;
use crate::scenario::{self, LoadedScenario, ScenarioOrigin};
use crate::series::Series;
use crate::summary::Summary;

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

/// A summary computed from a log.
#[derive(Debug, Clone)]
pub struct LogSummary {
    /// The summary (`wall_time_s` = 0: wall time is not recorded).
    pub summary: Summary,
    /// The run's 1 Hz series.
    pub series: Series,
    /// The run's metadata.
    pub meta: LogMetadata,
    /// Where and why the log stopped early; then the summary covers the flight up to
    /// there, ending at the last recorded truth sample, without touchdown.
    pub damage: Option<Damage>,
}

/// The run summary from the log alone: the fold of [`crate::fold`] over the recorded
/// messages, exactly as the run folded them.
pub fn summary_from_log(path: &Path) -> Result<LogSummary, ReviewError> {
    let mut run: Option<RecordedRun> = None;
    let mut fold: Option<FlightFold> = None;
    let mut last_truth: Option<plant::Truth> = None;
    let mut end: Option<EndRecord> = None;
    let stream = stream_fallible(path, |item| {
        match item {
            LogItem::Metadata(name, map) if name == log::METADATA_NAME => {
                let r = recorded_run(path, map)?;
                fold = Some(FlightFold::new(&r.scenario.scenario.plant));
                run = Some(r);
            }
            LogItem::Metadata(..) => {}
            LogItem::Message(m) => {
                need_meta(path, &run)?;
                let Some(fold) = fold.as_mut() else { return CONTINUE };
                if m.bus_topic().is_some() {
                    let msg = log::decode_bus(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?;
                    fold.bus(&msg);
                } else if m.topic == TRUTH_TOPIC {
                    let t: plant::Truth =
                        serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?;
                    fold.truth(&t);
                    last_truth = Some(t);
                } else if m.topic == END_TOPIC {
                    end = Some(serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?);
                }
            }
        }
        CONTINUE
    })?;
    let (Some(run), Some(fold)) = (run, fold) else {
        return Err(ReviewError::NotSilLog {
            path: path.to_owned(),
            reason: match &stream.damage {
                Some(d) => format!("no `sil` metadata record before the damage ({d})"),
                None => "no `sil` metadata record".to_owned(),
            },
        });
    };
    let mut damage = stream.damage;
    let end = match end {
        Some(e) => e,
        None => {
            let Some(final_truth) = last_truth else {
                return Err(ReviewError::NotSilLog {
                    path: path.to_owned(),
                    reason: "no truth sample was recorded".to_owned(),
                });
            };
            if damage.is_none() {
                damage = Some(Damage {
                    offset: 0,
                    file_len: 0,
                    reason: "the log has no end-of-flight record".to_owned(),
                    last_time_ns: Some((final_truth.time_s * 1e9) as u64),
                });
            }
            EndRecord {
                final_truth,
                touchdown: None,
            }
        }
    };
    let (summary, series) = fold.finish(&run.meta.scenario_name, run.meta.seed, &end);
    Ok(LogSummary {
        summary,
        series,
        meta: run.meta,
        damage,
    })
}

/// How to replay.
#[derive(Debug, Clone, Default)]
pub struct ReplayOptions {
    /// `KEY=VALUE` overrides of the scenario's `fsw.*` parameters (what-if).
    pub sets: Vec<String>,
    /// A TOML file whose tables override the scenario's `fsw` parameters (what-if).
    pub config: Option<PathBuf>,
    /// Write the recorded and the replayed fsw outputs side by side to this MCAP.
    pub out: Option<PathBuf>,
}

impl ReplayOptions {
    /// Whether any parameter is changed.
    #[must_use]
    pub fn is_what_if(&self) -> bool {
        !self.sets.is_empty() || self.config.is_some()
    }
}

/// What went wrong first.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// \[s\] time of the frame.
    pub time_s: f64,
    /// Topic of the recorded frame (or of the replayed one, when the log has none there).
    pub topic: String,
    /// Header sequence number of the recorded frame (replayed, when none was recorded).
    pub sequence: u32,
    /// Index of the fsw → plant frame (0-based, in log order).
    pub frame_index: u64,
    /// The first differing decoded field, e.g. `telemetry.yaw_rate_cmd_radps`, or what
    /// differs when no field does (`frame count`, `topic`, `bytes`).
    pub field: String,
    /// The recorded value.
    pub recorded: String,
    /// The replayed value.
    pub replayed: String,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "t = {:.3} s, {} #{} (fsw frame {}): {} recorded {} replayed {}",
            self.time_s, self.topic, self.sequence, self.frame_index, self.field, self.recorded, self.replayed
        )
    }
}

/// The largest difference of one signal over a what-if replay.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SignalDiff {
    /// `topic.field`, e.g. `/fsw/telemetry.delta_a_cmd_m`.
    pub signal: String,
    /// Largest |recorded − replayed| (numbers), or 1 for a differing flag or mode.
    pub max_abs_diff: f64,
    /// \[s\] when it occurred.
    pub at_time_s: f64,
    /// Samples that differ.
    pub samples_differing: u64,
}

/// The result of a replay.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayReport {
    /// Scenario of the log.
    pub scenario: String,
    /// Plant → fsw frames fed.
    pub frames_fed: u64,
    /// fsw → plant frames compared.
    pub frames_compared: u64,
    /// Of those, byte-identical.
    pub frames_identical: u64,
    /// The first difference (`None`: every frame identical).
    pub first_divergence: Option<Divergence>,
    /// What-if: the parameters changed (`KEY = VALUE`).
    pub changes: Vec<String>,
    /// What-if: every signal that differs, largest difference first.
    pub signal_diffs: Vec<SignalDiff>,
    /// The git revision that wrote the log, when it is not this build's.
    pub recorded_git_revision: Option<String>,
    /// The recorded run's mode (`SIL`, `PIL`: the firmware's frames, replayed here on the
    /// host fsw, `WHAT-IF`).
    pub recorded_mode: String,
    /// Where and why the log stopped early (the replay covers what precedes).
    pub damage: Option<String>,
    /// The what-if log written.
    pub out: Option<PathBuf>,
    /// \[s\] a stop signal ended the replay after the step at this time (the report and
    /// the what-if log cover the steps up to it); absent when the replay ran to its end.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interrupted_at_s: Option<f64>,
}

impl ReplayReport {
    /// Whether every frame compared was identical and the log was read to its end (not
    /// cut short by damage or a stop signal).
    #[must_use]
    pub fn identical(&self) -> bool {
        self.first_divergence.is_none()
            && self.damage.is_none()
            && self.interrupted_at_s.is_none()
            && self.frames_compared > 0
    }
}

/// The scenario with the what-if overrides applied.
fn apply_overrides(
    loaded: &LoadedScenario,
    options: &ReplayOptions,
) -> Result<(LoadedScenario, Vec<String>), ReviewError> {
    use crate::dispersion::{lookup_mut, nominal_tree, parse_path};
    use toml::Value;
    let mut changes = Vec::new();
    let fail = |which: &str, message: String, help: String| ReviewError::Override {
        which: which.to_owned(),
        message,
        help,
    };
    let mut tree = nominal_tree(&loaded.scenario).map_err(|m| fail("scenario", m, String::new()))?;
    let mut set_one = |which: &str, key: &str, value: Value| -> Result<(), ReviewError> {
        if !key.starts_with("fsw.") {
            return Err(fail(
                which,
                format!("`{key}` is not a flight-software parameter"),
                "a replay re-runs the flight software against the recorded plant; change `fsw.*` keys only (a plant change needs a new `sil run`)".to_owned(),
            ));
        }
        let path = parse_path(key).map_err(|m| {
            fail(
                which,
                m,
                "keys look like `fsw.guidance.yaw_rate_bandwidth_radps`".to_owned(),
            )
        })?;
        let slot = lookup_mut(&mut tree, &path).map_err(|(m, h)| fail(which, m, h))?;
        let value = match (&*slot, value) {
            (Value::Float(_), Value::Integer(i)) => Value::Float(i as f64),
            (old, new) if std::mem::discriminant(old) == std::mem::discriminant(&new) => new,
            (old, new) => {
                return Err(fail(
                    which,
                    format!("`{key}` is {}, not {}", old.type_str(), new.type_str()),
                    format!("give a value of the same type as the current one ({old})"),
                ))
            }
        };
        changes.push(format!("{key} = {value} (was {slot})"));
        *slot = value;
        Ok(())
    };
    for set in &options.sets {
        let which = format!("--set {set}");
        let Some((key, text)) = set.split_once('=') else {
            return Err(fail(
                &which,
                "no `=`".to_owned(),
                "write `--set KEY=VALUE`, e.g. `--set fsw.guidance.yaw_rate_bandwidth_radps=50`".to_owned(),
            ));
        };
        let key = key.trim();
        let text = text.trim();
        let value: Value = format!("v = {text}")
            .parse::<toml::Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| Value::String(text.to_owned()));
        set_one(&which, key, value)?;
    }
    if let Some(file) = &options.config {
        let which = format!("--config {}", file.display());
        let text = std::fs::read_to_string(file).map_err(|e| {
            fail(
                &which,
                format!("cannot read the file: {e}"),
                "check the path".to_owned(),
            )
        })?;
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            fail(
                &which,
                e.message().to_owned(),
                "the file must be TOML, e.g. `[fsw.guidance]` then `yaw_rate_bandwidth_radps = 50`".to_owned(),
            )
        })?;
        let mut leaves = Vec::new();
        flatten_toml(&Value::Table(table), String::new(), &mut leaves);
        for (key, value) in leaves {
            set_one(&which, &key, value)?;
        }
    }
    let mut scenario: scenario::Scenario = tree.try_into().map_err(|e: toml::de::Error| {
        fail(
            "what-if",
            format!("the changed scenario does not fit the schema: {}", e.message()),
            "check the key's spelling and type against the scenario reference (sil/scenarios/ballistic.toml documents every key)"
                .to_owned(),
        )
    })?;
    scenario.validate().map_err(|v| {
        fail(
            "what-if",
            format!("the changed scenario is invalid: {v}"),
            "choose a value inside the range".to_owned(),
        )
    })?;
    scenario.dispersion.clone_from(&loaded.scenario.dispersion);
    Ok((
        LoadedScenario {
            scenario,
            origin: loaded.origin.clone(),
            source: loaded.source.clone(),
        },
        changes,
    ))
}

/// Leaves of a TOML tree as (`a.b[2].c`, value); arrays of numbers are leaves.
fn flatten_toml(v: &toml::Value, prefix: String, out: &mut Vec<(String, toml::Value)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten_toml(v, key, out);
            }
        }
        other => out.push((prefix, other.clone())),
    }
}

/// The fields of a bus message as JSON (the variant's struct, not the enum wrapper).
#[must_use]
pub fn bus_json(msg: &BusMessage) -> Json {
    match serde_json::to_value(msg) {
        Ok(Json::Object(map)) if map.len() == 1 => map.into_iter().next().map_or(Json::Null, |(_, v)| v),
        Ok(other) => other,
        Err(e) => Json::String(format!("<{e}>")),
    }
}

/// Leaves of a JSON value as (`a.b[2]`, value), in field order.
#[must_use]
pub fn flatten_json(v: &Json) -> Vec<(String, Json)> {
    fn go(v: &Json, prefix: &str, out: &mut Vec<(String, Json)>) {
        match v {
            Json::Object(m) => {
                for (k, v) in m {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    go(v, &key, out);
                }
            }
            Json::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    go(v, &format!("{prefix}[{i}]"), out);
                }
            }
            other => out.push((prefix.to_owned(), other.clone())),
        }
    }
    let mut out = Vec::new();
    go(v, "", &mut out);
    out
}

/// The first field that differs between two messages of the same topic, as
/// (field, recorded, replayed).
fn first_field_difference(recorded: &BusMessage, replayed: &BusMessage) -> Option<(String, String, String)> {
    let a = flatten_json(&bus_json(recorded));
    let b = flatten_json(&bus_json(replayed));
    for ((ka, va), (kb, vb)) in a.iter().zip(&b) {
        if ka != kb {
            return Some(("field layout".to_owned(), ka.clone(), kb.clone()));
        }
        if va != vb {
            return Some((ka.clone(), va.to_string(), vb.to_string()));
        }
    }
    None
}

fn topic_prefix(topic: Topic) -> &'static str {
    match topic {
        Topic::Actuator => "actuator",
        Topic::Telemetry => "telemetry",
        Topic::PayloadTorque => "payload_torque",
        Topic::Nav => "nav",
        Topic::Atmosphere => "atmosphere",
        _ => "message",
    }
}

/// Running per-signal differences of a what-if.
#[derive(Default)]
struct DiffTable {
    signals: BTreeMap<String, SignalDiff>,
}

impl DiffTable {
    fn add(&mut self, topic: Topic, time_s: f64, recorded: &BusMessage, replayed: &BusMessage) {
        let a = flatten_json(&bus_json(recorded));
        let b = flatten_json(&bus_json(replayed));
        for ((key, va), (_, vb)) in a.iter().zip(&b) {
            if key.starts_with("header") || va == vb {
                continue;
            }
            let d = match (va.as_f64(), vb.as_f64()) {
                (Some(x), Some(y)) => (x - y).abs(),
                _ => 1.0,
            };
            let e = self
                .signals
                .entry(format!("{}.{key}", topic.name()))
                .or_insert_with(|| SignalDiff {
                    signal: format!("{}.{key}", topic.name()),
                    max_abs_diff: 0.0,
                    at_time_s: time_s,
                    samples_differing: 0,
                });
            e.samples_differing += 1;
            if d > e.max_abs_diff || e.max_abs_diff.is_nan() {
                e.max_abs_diff = d;
                e.at_time_s = time_s;
            }
        }
    }

    fn sorted(self) -> Vec<SignalDiff> {
        let mut v: Vec<SignalDiff> = self.signals.into_values().collect();
        v.sort_by(|a, b| {
            b.max_abs_diff
                .total_cmp(&a.max_abs_diff)
                .then_with(|| a.signal.cmp(&b.signal))
        });
        v
    }
}

/// State of a replay between log items.
struct Replayer<'p> {
    path: &'p Path,
    options: &'p ReplayOptions,
    /// Set by a stop signal: end after the current step.
    stop: Option<&'p AtomicBool>,
    fsw: Option<FswSide>,
    run: Option<RecordedRun>,
    /// Frames the replayed fsw sent that no recorded frame has been compared with yet.
    pending: VecDeque<(Vec<u8>, BusMessage)>,
    report: ReplayReport,
    diffs: DiffTable,
    writer: Option<LogWriter>,
    /// \[ns\] time of the tick the pending frames belong to.
    tick_time_ns: u64,
}

impl Replayer<'_> {
    fn start(&mut self, map: &BTreeMap<String, String>) -> Result<(), ReviewError> {
        let run = recorded_run(self.path, map)?;
        let this_fsw = env!("CARGO_PKG_VERSION");
        let log_fsw = run
            .meta
            .crate_versions
            .iter()
            .find(|(c, _)| c == "fsw")
            .map_or("unknown", |(_, v)| v.as_str());
        if log_fsw != this_fsw {
            return Err(ReviewError::Version {
                path: self.path.to_owned(),
                what: "fsw",
                log: log_fsw.to_owned(),
                this: this_fsw.to_owned(),
            });
        }
        if run.meta.git_revision != log::GIT_REVISION {
            self.report.recorded_git_revision = Some(run.meta.git_revision.clone());
        }
        self.report.recorded_mode.clone_from(&run.meta.mode);
        let (scenario, changes) = if self.options.is_what_if() {
            apply_overrides(&run.scenario, self.options)?
        } else {
            (run.scenario.clone(), Vec::new())
        };
        self.report.changes = changes;
        self.report.scenario.clone_from(&run.meta.scenario_name);
        let fsw = fsw::Fsw::new(&scenario.scenario.fsw).map_err(|e| ReviewError::Fsw(format!("configuration: {e}")))?;
        self.fsw = Some(FswSide::new(fsw));
        if let Some(out) = &self.options.out {
            let mut meta = run.meta.clone();
            meta.mode = "WHAT-IF".to_owned();
            let mut w = LogWriter::create(out, &meta)?;
            w.record_replayed_outputs();
            let mut what = BTreeMap::new();
            what.insert("source_log".to_owned(), self.path.display().to_string());
            what.insert("changes".to_owned(), self.report.changes.join("\n"));
            what.insert(
                "replayed_topics".to_owned(),
                "the fsw outputs replayed with the changes are on /replay/fsw/*, the recorded ones on /fsw/*"
                    .to_owned(),
            );
            w.write_metadata("what_if", what)?;
            self.writer = Some(w);
        }
        self.run = Some(run);
        Ok(())
    }

    fn message(&mut self, m: &MessageRef<'_>) -> Result<ControlFlow<()>, ReviewError> {
        need_meta(self.path, &self.run)?;
        // A stop signal ends the replay between two steps: at the first plant → fsw frame
        // of the next one, before anything of it is fed, compared or copied.
        let next_step = m.bus_topic().is_some_and(|t| !t.from_fsw()) && m.log_time_ns != self.tick_time_ns;
        if next_step && self.stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
            let last = if self.tick_time_ns == u64::MAX {
                0
            } else {
                self.tick_time_ns
            };
            // The last step is complete: what the log lacks of it is a divergence.
            self.unmatched_replayed()?;
            self.report.interrupted_at_s = Some(last as f64 * 1e-9);
            return Ok(ControlFlow::Break(()));
        }
        if let Some(w) = self.writer.as_mut() {
            w.copy_message(m)?;
        }
        let Some(topic) = m.bus_topic() else {
            return Ok(ControlFlow::Continue(()));
        };
        let mut frame_buf = [0u8; MAX_FRAME_LEN];
        let frame =
            wire::frame_message(m.data, &mut frame_buf).map_err(|e| bad_message(self.path, m, e.to_string()))?;
        if !topic.from_fsw() {
            if m.log_time_ns != self.tick_time_ns {
                self.unmatched_replayed()?;
                self.tick_time_ns = m.log_time_ns;
            }
            self.report.frames_fed += 1;
            let fsw = self
                .fsw
                .as_mut()
                .ok_or_else(|| ReviewError::Fsw("not started".to_owned()))?;
            let reply = fsw.handle(frame).map_err(|e| ReviewError::Fsw(e.to_string()))?;
            for f in reply.split_inclusive(|b| *b == 0) {
                let msg = wire::decode(f)
                    .map_err(|e| ReviewError::Fsw(format!("it sent a frame that does not decode: {e}")))?;
                if let Some(w) = self.writer.as_mut() {
                    w.write_replay_bus(&msg)?;
                }
                self.pending.push_back((f.to_vec(), msg));
            }
            return Ok(ControlFlow::Continue(()));
        }
        let recorded = log::decode_bus(m.data).map_err(|e| bad_message(self.path, m, e.to_string()))?;
        let index = self.report.frames_compared;
        self.report.frames_compared += 1;
        let time_s = m.log_time_ns as f64 * 1e-9;
        let Some((replayed_frame, replayed)) = self.pending.pop_front() else {
            self.diverge(Divergence {
                time_s,
                topic: m.topic.to_owned(),
                sequence: m.sequence,
                frame_index: index,
                field: "frame count".to_owned(),
                recorded: format!("a {} frame", m.topic),
                replayed: "no frame".to_owned(),
            });
            return Ok(self.flow());
        };
        if replayed_frame == frame {
            self.report.frames_identical += 1;
            return Ok(ControlFlow::Continue(()));
        }
        if replayed.topic() != topic {
            self.diverge(Divergence {
                time_s,
                topic: m.topic.to_owned(),
                sequence: m.sequence,
                frame_index: index,
                field: "topic".to_owned(),
                recorded: m.topic.to_owned(),
                replayed: replayed.topic().name().to_owned(),
            });
            return Ok(self.flow());
        }
        self.diffs.add(topic, time_s, &recorded, &replayed);
        let (field, rec, rep) = first_field_difference(&recorded, &replayed).map_or_else(
            || {
                let at = frame
                    .iter()
                    .zip(&replayed_frame)
                    .position(|(a, b)| a != b)
                    .unwrap_or(frame.len().min(replayed_frame.len()));
                (
                    "bytes (every decoded field is equal: a NaN payload or the sign of a zero?)".to_owned(),
                    format!("byte {at} of {}", frame.len()),
                    format!("byte {at} of {}", replayed_frame.len()),
                )
            },
            |(f, a, b)| (format!("{}.{f}", topic_prefix(topic)), a, b),
        );
        self.diverge(Divergence {
            time_s,
            topic: m.topic.to_owned(),
            sequence: m.sequence,
            frame_index: index,
            field,
            recorded: rec,
            replayed: rep,
        });
        Ok(self.flow())
    }

    /// Replayed frames of the last tick that the log does not have.
    fn unmatched_replayed(&mut self) -> Result<(), ReviewError> {
        if let Some((_, msg)) = self.pending.pop_front() {
            let index = self.report.frames_compared;
            self.diverge(Divergence {
                time_s: self.tick_time_ns as f64 * 1e-9,
                topic: msg.topic().name().to_owned(),
                sequence: msg.header().seq,
                frame_index: index,
                field: "frame count".to_owned(),
                recorded: "no frame".to_owned(),
                replayed: format!("a {} frame", msg.topic().name()),
            });
            self.pending.clear();
        }
        Ok(())
    }

    fn diverge(&mut self, d: Divergence) {
        if self.report.first_divergence.is_none() {
            self.report.first_divergence = Some(d);
        }
    }

    /// A plain replay stops at the first divergence; a what-if goes on to the end.
    fn flow(&self) -> ControlFlow<()> {
        if self.options.is_what_if() || self.report.first_divergence.is_none() {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    }
}

/// Replay the flight software of a log (see the module documentation). With
/// `options.sets`/`options.config` it is a what-if: the fsw runs with the changed
/// parameters to the end of the log and the report lists every signal that differs.
pub fn replay(path: &Path, options: &ReplayOptions) -> Result<ReplayReport, ReviewError> {
    replay_with_stop(path, options, None)
}

/// [`replay`] that ends after the current step once `stop` is set (by
/// [`crate::signals`]): the what-if log is finished (readable, indexed) with the steps
/// replayed so far, and [`ReplayReport::interrupted_at_s`] says where it stopped.
pub fn replay_with_stop(
    path: &Path,
    options: &ReplayOptions,
    stop: Option<&AtomicBool>,
) -> Result<ReplayReport, ReviewError> {
    let mut r = Replayer {
        path,
        options,
        stop,
        fsw: None,
        run: None,
        pending: VecDeque::new(),
        report: ReplayReport {
            scenario: String::new(),
            frames_fed: 0,
            frames_compared: 0,
            frames_identical: 0,
            first_divergence: None,
            changes: Vec::new(),
            signal_diffs: Vec::new(),
            recorded_git_revision: None,
            recorded_mode: String::new(),
            damage: None,
            out: options.out.clone(),
            interrupted_at_s: None,
        },
        diffs: DiffTable::default(),
        writer: None,
        tick_time_ns: u64::MAX,
    };
    let end = stream_fallible(path, |item| match item {
        LogItem::Metadata(name, map) if name == log::METADATA_NAME => r.start(map).map(|()| ControlFlow::Continue(())),
        LogItem::Metadata(name, map) => {
            if let Some(w) = r.writer.as_mut() {
                w.write_metadata(name, map.clone())?;
            }
            CONTINUE
        }
        LogItem::Message(m) => r.message(&m),
    })?;
    if r.run.is_none() {
        return Err(ReviewError::NotSilLog {
            path: path.to_owned(),
            reason: "no `sil` metadata record".to_owned(),
        });
    }
    // At a cut the fsw's answer to the last recorded inputs may be missing from the log:
    // that is the damage, not a divergence.
    if !end.stopped_by_caller && end.damage.is_none() {
        r.unmatched_replayed()?;
    }
    r.report.damage = end.damage.map(|d| d.to_string());
    r.report.signal_diffs = core::mem::take(&mut r.diffs).sorted();
    if let Some(w) = r.writer.take() {
        w.finish()?;
    }
    Ok(r.report)
}

/// What [`export_csv`] wrote.
#[derive(Debug, Clone)]
pub struct ExportReport {
    /// (file, rows) per channel.
    pub files: Vec<(PathBuf, u64)>,
    /// Where and why the log stopped early.
    pub damage: Option<Damage>,
}

/// One CSV file per channel in `dir` (`fsw_telemetry.csv`, `plant_truth.csv`, …): a
/// `time_s` column, then one column per field (`position_ned_m[0]`, …); NaN as an empty
/// cell. No file written is the log itself (by path, `..` and symbolic links resolved,
/// or by device and inode: a hard link) or another channel's file
/// ([`crate::outputs::Inputs`]): such a file is refused before it is opened.
pub fn export_csv(path: &Path, dir: &Path) -> Result<ExportReport, ReviewError> {
    let out_err = |p: &Path, e: &dyn fmt::Display| ReviewError::Output {
        path: p.to_owned(),
        message: e.to_string(),
    };
    let mut guard = crate::outputs::Inputs::new();
    guard.add("the log", path);
    guard.check("--csv", dir).map_err(|e| out_err(dir, &e.reason()))?;
    std::fs::create_dir_all(dir).map_err(|e| out_err(dir, &format!("cannot create the directory: {e}")))?;
    let mut writers: BTreeMap<String, (PathBuf, csv::Writer<std::fs::File>, Vec<String>, u64)> = BTreeMap::new();
    let end = stream_fallible(path, |item| {
        let LogItem::Message(m) = item else {
            return CONTINUE;
        };
        {
            let value = if m.bus_topic().is_some() {
                bus_json(&log::decode_bus(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?)
            } else {
                serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?
            };
            let leaves = flatten_json(&value);
            if !writers.contains_key(m.topic) {
                let name = format!("{}.csv", m.topic.trim_start_matches('/').replace('/', "_"));
                let file = dir.join(name);
                guard.claim("--csv", &file).map_err(|e| out_err(&file, &e.reason()))?;
                let mut w = csv::Writer::from_path(&file).map_err(|e| out_err(&file, &e))?;
                let columns: Vec<String> = leaves.iter().map(|(k, _)| k.clone()).collect();
                let mut header = vec!["time_s".to_owned()];
                header.extend(columns.iter().cloned());
                w.write_record(&header).map_err(|e| out_err(&file, &e))?;
                writers.insert(m.topic.to_owned(), (file, w, columns, 0));
            }
            let Some((file, w, columns, rows)) = writers.get_mut(m.topic) else {
                return CONTINUE;
            };
            let by_key: BTreeMap<&str, &Json> = leaves.iter().map(|(k, v)| (k.as_str(), v)).collect();
            let mut record = vec![format!("{}", m.log_time_ns as f64 * 1e-9)];
            for c in columns.iter() {
                record.push(match by_key.get(c.as_str()) {
                    Some(Json::Null) | None => String::new(),
                    Some(Json::String(s)) => s.clone(),
                    Some(v) => v.to_string(),
                });
            }
            w.write_record(&record).map_err(|e| out_err(file, &e))?;
            *rows += 1;
        }
        CONTINUE
    })?;
    let mut files = Vec::new();
    for (_, (file, mut w, _, rows)) in writers {
        w.flush().map_err(|e| out_err(&file, &e))?;
        files.push((file, rows));
    }
    Ok(ExportReport {
        files,
        damage: end.damage,
    })
}

/// Everything a figure needs from a log, decoded: truth at the truth log rate, every fsw
/// message, the end record and the summary.
#[derive(Debug, Clone)]
pub struct FlightData {
    /// The run's metadata.
    pub meta: LogMetadata,
    /// Plant truth samples, in time order.
    pub truth: Vec<plant::Truth>,
    /// fsw telemetry, every tick.
    pub telemetry: Vec<interfaces::FswTelemetry>,
    /// Actuator commands, every tick.
    pub actuator: Vec<interfaces::ActuatorCommand>,
    /// Navigation telemetry (`NAV_TELEMETRY_RATE_HZ`).
    pub nav: Vec<interfaces::NavTelemetry>,
    /// Atmosphere telemetry (`ATMOSPHERE_TELEMETRY_RATE_HZ`).
    pub atmosphere: Vec<interfaces::AtmosphereTelemetry>,
    /// Motor telemetry (pulley angles, currents).
    pub motor: Vec<interfaces::MotorTelemetry>,
    /// The end-of-flight record (`None` for a log cut short).
    pub end: Option<EndRecord>,
    /// The summary computed from the log.
    pub summary: Summary,
    /// Where and why the log stopped early.
    pub damage: Option<Damage>,
}

/// Decode a whole log for figures (see [`FlightData`]).
pub fn load_flight(path: &Path) -> Result<FlightData, ReviewError> {
    let s = summary_from_log(path)?;
    let mut data = FlightData {
        meta: s.meta,
        truth: Vec::new(),
        telemetry: Vec::new(),
        actuator: Vec::new(),
        nav: Vec::new(),
        atmosphere: Vec::new(),
        motor: Vec::new(),
        end: None,
        summary: s.summary,
        damage: s.damage,
    };
    stream_fallible(path, |item| {
        let LogItem::Message(m) = item else {
            return CONTINUE;
        };
        {
            if m.bus_topic().is_some() {
                match log::decode_bus(m.data).map_err(|e| bad_message(path, &m, e.to_string()))? {
                    BusMessage::Telemetry(t) => data.telemetry.push(t),
                    BusMessage::Actuator(a) => data.actuator.push(a),
                    BusMessage::Nav(n) => data.nav.push(n),
                    BusMessage::Atmosphere(a) => data.atmosphere.push(a),
                    BusMessage::Motor(mt) => data.motor.push(mt),
                    _ => {}
                }
            } else if m.topic == TRUTH_TOPIC {
                data.truth
                    .push(serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?);
            } else if m.topic == END_TOPIC {
                data.end = Some(serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?);
            }
        }
        CONTINUE
    })?;
    Ok(data)
}
