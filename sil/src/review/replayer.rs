//! Bit-exact and what-if replays of the flight software against a log's recorded inputs.

use std::collections::{BTreeMap, VecDeque};
use std::fmt;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use interfaces::wire::{self, MAX_FRAME_LEN};
use interfaces::BusMessage;
use serde::Serialize;

use crate::log::{self, LogItem, LogWriter, MessageRef};
use crate::run::FswSide;

use super::diff::{first_field_difference, topic_prefix, DiffTable};
use super::what_if::apply_overrides;
use super::{bad_message, need_meta, recorded_run, stream_fallible, RecordedRun, ReviewError, CONTINUE};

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

    /// Whether a plant → fsw message at `log_time_ns` opens the next step: it is later than
    /// the current step's time. A target observation is stamped with its capture time, the
    /// camera's latency before the step it arrives in, and belongs to that step.
    fn starts_step(&self, log_time_ns: u64) -> bool {
        self.tick_time_ns == u64::MAX || log_time_ns > self.tick_time_ns
    }

    fn message(&mut self, m: &MessageRef<'_>) -> Result<ControlFlow<()>, ReviewError> {
        need_meta(self.path, &self.run)?;
        // A stop signal ends the replay between two steps: at the first plant → fsw frame
        // of the next one, before anything of it is fed, compared or copied.
        let next_step = m.bus_topic().is_some_and(|t| !t.from_fsw()) && self.starts_step(m.log_time_ns);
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
            if self.starts_step(m.log_time_ns) {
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
