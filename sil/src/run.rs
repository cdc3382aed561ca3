//! The lockstep runner: plant and flight software on their own threads, joined by
//! crossbeam channels that carry wire frames (postcard + CRC-32, COBS-framed).
//!
//! One fsw tick (period `interfaces::rates::FSW_DT_S`):
//! 1. the plant thread samples the sensors due at t_k, encodes them and a `TickSync`,
//!    and sends the bytes to the fsw thread;
//! 2. the fsw thread splits and decodes the frames, steps the flight software once, and
//!    sends back the actuator-command and telemetry frames;
//! 3. the plant thread decodes the command, holds it, and integrates
//!    `PLANT_SUBSTEPS_PER_TICK` fixed steps to t_{k+1}.
//!
//! With the fast payload attitude loop (`TickSchedule`) the plant steps at the attitude
//! rate (`PLANT_FAST_LOOP_RATE_HZ`) and stops after each step within the tick: at each
//! attitude sub-tick it sends a payload gyro sample and a `TickSync`, and holds the
//! payload torque that comes back.
//!
//! Each side blocks on the other, so the sequence of frames — and so the log — depends
//! only on the scenario and the seed, never on thread timing. The fsw's compute time is
//! taken as zero: the command for t_k acts from t_k.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::thread;
use std::time::Instant;

use crossbeam_channel::{bounded, Receiver, Sender};
use fsw::{Fsw, FswOutputs, InputAssembler};
use interfaces::rates::{
    ATTITUDE_FAST_DT_US, ATTITUDE_FAST_RATE_HZ, ATTITUDE_SUBTICKS_PER_TICK, FSW_DT_US, FSW_RATE_HZ,
    PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK, PLANT_SUBSTEPS_PER_TICK, TRUTH_LOG_RATE_HZ,
};
use interfaces::wire::{self, FrameSplitter, MAX_FRAME_LEN};
use interfaces::{BusMessage, Header, TickSync};
use plant::{Plant, Sensors, Truth};

use std::collections::BTreeMap;

use crate::fold::{EndRecord, FlightFold, TouchdownRecord};
use crate::foxglove::JsonChannels;
use crate::log::{LogError, LogMetadata, LogWriter};
use crate::pil::{PilEnd, PilError, PilLink, PilOptions};
use crate::scenario::LoadedScenario;
use crate::series::Series;
use crate::summary::Summary;

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Seed of every random stream.
    pub seed: u64,
    /// Record an MCAP log here.
    pub out: Option<PathBuf>,
    /// Show a progress bar on the terminal (hidden when stderr is not a terminal).
    pub progress: bool,
    /// Alternate plant and fsw in the calling thread instead of two threads joined by
    /// channels, handing the in-process fsw the messages without their frames: the same
    /// messages in the same order, so the same log and summary. For campaigns that run one
    /// flight per core.
    pub single_thread: bool,
    /// Processor in the loop: fly the fsw firmware under QEMU instead of the in-process
    /// fsw ([`crate::pil`]).
    pub pil: Option<PilOptions>,
    /// Set from elsewhere (a Ctrl-C handler) to end the flight after the current tick; the
    /// log is then finished as usual and [`RunOutput::interrupted`] says so.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for RunOptions {
    /// Seed 0, no log, no progress bar, two threads, in-process fsw.
    fn default() -> Self {
        Self {
            seed: 0,
            out: None,
            progress: false,
            single_thread: false,
            pil: None,
            stop: None,
        }
    }
}

/// Why a run failed.
#[derive(Debug)]
#[non_exhaustive]
pub enum RunError {
    /// The plant could not be built or diverged.
    Plant(plant::PlantError),
    /// The flight-software configuration is invalid.
    FswConfig(fsw::ConfigError),
    /// Writing the log failed.
    Log(LogError),
    /// Recording the flight failed at a flight time (the log holds the flight up to
    /// about then, see `log::CRASH_LOSS_BOUND_S`).
    LogAt {
        /// \[s\] flight time of the message that could not be written.
        time_s: f64,
        /// Why.
        source: LogError,
    },
    /// An environment variable of the harness has a value it cannot use.
    BadEnv {
        /// The variable.
        name: &'static str,
        /// Its value.
        value: String,
        /// What it takes.
        expected: &'static str,
    },
    /// A frame could not be encoded (a bug: every message fits `MAX_FRAME_LEN`).
    Encode(wire::EncodeError),
    /// A frame from the fsw could not be decoded.
    BadFrame {
        /// \[s\] time of the tick.
        time_s: f64,
        /// Why.
        error: wire::DecodeError,
    },
    /// The fsw sent no actuator command in a tick.
    MissingCommand {
        /// \[s\] time of the tick.
        time_s: f64,
    },
    /// The fsw sent an actuator command on an attitude sub-tick (only the payload torque
    /// belongs there).
    UnexpectedCommand {
        /// \[s\] time of the sub-tick.
        time_s: f64,
    },
    /// A thread stopped unexpectedly.
    Thread(&'static str),
    /// The processor-in-the-loop link failed (QEMU or the firmware).
    Pil(PilError),
}

impl core::fmt::Display for RunError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RunError::Plant(e) => write!(f, "plant: {e}"),
            RunError::FswConfig(e) => write!(f, "fsw configuration ([fsw] table): {e}"),
            RunError::Log(e) => write!(f, "{e}"),
            RunError::LogAt { time_s, source } => write!(f, "recording the flight failed at t = {time_s:.2} s: {source}"),
            RunError::BadEnv { name, value, expected } => write!(
                f,
                "{name}={value}: not a value it takes ({expected})\n  = help: unset {name} or give it such a value"
            ),
            RunError::Encode(e) => write!(f, "encoding a frame: {e}"),
            RunError::BadFrame { time_s, error } => write!(f, "bad frame from the fsw at t = {time_s:.3} s: {error}"),
            RunError::MissingCommand { time_s } => write!(f, "the fsw sent no actuator command at t = {time_s:.3} s"),
            RunError::UnexpectedCommand { time_s } => write!(
                f,
                "the fsw sent an actuator command on the attitude sub-tick at t = {time_s:.4} s (only a payload torque belongs there)"
            ),
            RunError::Thread(which) => write!(f, "the {which} thread stopped unexpectedly"),
            RunError::Pil(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<LogError> for RunError {
    fn from(e: LogError) -> Self {
        RunError::Log(e)
    }
}

impl From<plant::PlantError> for RunError {
    fn from(e: plant::PlantError) -> Self {
        RunError::Plant(e)
    }
}

/// What a finished run hands back.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The summary.
    pub summary: Summary,
    /// Final truth sample.
    pub final_truth: Truth,
    /// The run's time series at [`crate::series::SERIES_RATE_HZ`].
    pub series: Series,
    /// The flight was stopped by [`RunOptions::stop`] before its end.
    pub interrupted: bool,
    /// Processor in the loop: the firmware's report at its exit (ticks, rejected frames,
    /// peak stack).
    pub pil_report: Option<String>,
}

/// The plant thread's result.
struct PlantEnd {
    fold: FlightFold,
    end: EndRecord,
    interrupted: bool,
}

/// Ticks per batch handed from the plant thread to the recorder thread.
const RECORD_BATCH_TICKS: u64 = 50;
/// Batches queued for the recorder thread at most: the plant waits rather than run far
/// ahead of the log, so that a crash loses at most `log::CRASH_LOSS_BOUND_S` of flight
/// (queue, the batch being written and the one being filled: 6 × 0.5 s at 100 Hz, plus
/// the open chunk of `log::CHUNK_SPAN_NS`).
const RECORD_QUEUE_BATCHES: usize = 4;

/// One recorded item.
enum Item {
    Bus(BusMessage),
    Truth(u64, Box<Truth>),
    End(u64, Box<EndRecord>),
}

/// The items of `RECORD_BATCH_TICKS` ticks, in bus order.
#[derive(Default)]
struct Batch {
    items: Vec<Item>,
}

/// The plant thread's side of the recorder: it sees every frame of both directions in
/// bus order and hands them, batched, to the recorder thread, which owns the MCAP
/// writer. In lockstep only one of plant and fsw computes at a time, so the recorder
/// has the other core.
struct Recorder {
    tx: Option<Sender<Batch>>,
    batch: Batch,
    bar: Option<indicatif::ProgressBar>,
}

impl Recorder {
    fn bus(&mut self, msg: &BusMessage) {
        if self.tx.is_some() {
            self.batch.items.push(Item::Bus(*msg));
        }
    }

    fn truth(&mut self, time_us: u64, truth: &Truth) {
        if self.tx.is_some() {
            self.batch.items.push(Item::Truth(time_us, Box::new(*truth)));
        }
    }

    fn end(&mut self, time_us: u64, end: &EndRecord) {
        if self.tx.is_some() {
            self.batch.items.push(Item::End(time_us, Box::new(*end)));
        }
    }

    /// Hand over the current batch. `Err` when the recorder thread has stopped (its
    /// error is reported when it is joined).
    fn flush(&mut self) -> Result<(), ()> {
        if let Some(tx) = &self.tx {
            // The next batch holds about as many items: no regrowth while it fills.
            let capacity = self.batch.items.len();
            let batch = core::mem::replace(
                &mut self.batch,
                Batch {
                    items: Vec::with_capacity(capacity),
                },
            );
            tx.send(batch).map_err(|_| ())?;
        }
        Ok(())
    }

    fn progress(&self, truth: &Truth) {
        if let Some(b) = &self.bar {
            b.set_position(truth.time_s as u64);
            b.set_message(format!("h = {:>6.0} m", truth.altitude_m));
        }
    }
}

/// The recorder thread: writes every batch, in order, and hands the writer back; on a
/// failure, the error and the flight time of the item it failed on.
fn recorder_thread(mut writer: LogWriter, rx: &Receiver<Batch>) -> Result<LogWriter, RunError> {
    let mut truth_seq = 0u32;
    let at = |time_us: u64| {
        move |source| RunError::LogAt {
            time_s: time_us as f64 * 1e-6,
            source,
        }
    };
    let mut json = JsonChannels::register(&mut writer).map_err(at(0))?;
    for batch in rx.iter() {
        for item in &batch.items {
            let time_us;
            let written = match item {
                Item::Bus(msg) => {
                    time_us = msg.header().time_us;
                    writer.write_bus(msg).and_then(|()| json.bus(&mut writer, msg))
                }
                Item::Truth(t_us, truth) => {
                    time_us = *t_us;
                    let w = writer
                        .write_truth(*t_us, truth_seq, truth.as_ref())
                        .and_then(|()| json.truth(&mut writer, *t_us, truth.as_ref()));
                    truth_seq = truth_seq.wrapping_add(1);
                    w
                }
                Item::End(t_us, end) => {
                    time_us = *t_us;
                    writer.write_end(*t_us, end.as_ref())
                }
            };
            written.map_err(at(time_us))?;
        }
    }
    Ok(writer)
}

/// One direction of the lockstep: a crossbeam channel of frames, and the receiving
/// thread's handle so that the sender can wake it.
///
/// In lockstep the other side usually answers within microseconds, and parking a thread
/// every tick costs more than the tick's work. So the receiver first spins on the channel
/// (the budget halves when it misses, and is probed again at its maximum every
/// [`SPIN_PROBE_RECEIVES`] receives), then polls yielding the core, so that our recorder
/// thread can run, and finally parks until the sender's unpark. A yield can also hand the
/// core to another program's thread for a whole scheduler slice: polling that way made
/// 100 s of `blast_of_wind` take 15–83 s beside a campaign, and minutes beside a `nice`
/// one. So when a wait sees two long yields (the recorder takes one at most), the
/// receiver stops yielding for [`UNYIELDING_RECEIVES`] receives (measured beside a
/// 2-job campaign: 300 s in 0.4–0.9 s). Spinning, yielding and parking only change *when*
/// a frame is taken, never *which*: the run stays deterministic (the clock read here
/// decides nothing else).
fn lockstep_channel() -> (LockstepSender, LockstepReceiver) {
    let (tx, rx) = bounded::<Vec<u8>>(1);
    let wake = Arc::new(OnceLock::new());
    (
        LockstepSender {
            tx: Some(tx),
            wake: Arc::clone(&wake),
        },
        LockstepReceiver {
            rx,
            wake,
            spin_budget: SPIN_MAX,
            receives: 0,
            unyielding_receives: 0,
        },
    )
}

/// The sending end of [`lockstep_channel`].
struct LockstepSender {
    /// `None` only while dropping.
    tx: Option<Sender<Vec<u8>>>,
    wake: Arc<OnceLock<thread::Thread>>,
}

impl LockstepSender {
    /// Send a frame and wake the receiver (cheap when it is not parked).
    fn send(&self, bytes: Vec<u8>) -> Result<(), ()> {
        let tx = self.tx.as_ref().ok_or(())?;
        tx.send(bytes).map_err(|_| ())?;
        if let Some(t) = self.wake.get() {
            t.unpark();
        }
        Ok(())
    }
}

impl Drop for LockstepSender {
    /// Disconnect first, then wake the receiver, so that it sees the disconnection.
    fn drop(&mut self) {
        drop(self.tx.take());
        if let Some(t) = self.wake.get() {
            t.unpark();
        }
    }
}

/// The receiving end of [`lockstep_channel`].
struct LockstepReceiver {
    rx: Receiver<Vec<u8>>,
    wake: Arc<OnceLock<thread::Thread>>,
    spin_budget: u32,
    receives: u32,
    /// Receives left that do not yield, since a yield ran another program's thread.
    unyielding_receives: u32,
}

impl LockstepReceiver {
    /// The next frame; `Err` once the sender is gone and the channel empty.
    fn recv(&mut self) -> Result<Vec<u8>, crossbeam_channel::RecvError> {
        // Registered before the first look at the channel: a frame sent before this is
        // seen by the look, one sent after it comes with an unpark.
        self.wake.get_or_init(thread::current);
        self.receives = self.receives.wrapping_add(1);
        if self.receives.is_multiple_of(SPIN_PROBE_RECEIVES) {
            self.spin_budget = SPIN_MAX;
        }
        self.unyielding_receives = self.unyielding_receives.saturating_sub(1);
        let mut spins = 0;
        let mut yields = 0;
        let mut long_yields = 0;
        loop {
            match self.rx.try_recv() {
                Ok(v) => return Ok(v),
                Err(crossbeam_channel::TryRecvError::Disconnected) => return Err(crossbeam_channel::RecvError),
                Err(crossbeam_channel::TryRecvError::Empty) => {}
            }
            if spins < self.spin_budget {
                spins += 1;
                std::hint::spin_loop();
                continue;
            }
            if spins == self.spin_budget {
                // Missed: spin less next time.
                self.spin_budget = (self.spin_budget / 2).max(SPIN_MIN);
                spins += 1;
            }
            if self.unyielding_receives == 0 && yields < YIELD_MAX {
                // Let our own recorder thread run while we wait, unless that hands the
                // core to another program's thread for a whole slice.
                yields += 1;
                let before = Instant::now();
                thread::yield_now();
                if before.elapsed() > YIELD_CONTENDED {
                    // Our recorder writes a batch in one go and then sleeps, so a second
                    // long yield while waiting for the same frame was another program's.
                    long_yields += 1;
                    if long_yields >= 2 {
                        self.unyielding_receives = UNYIELDING_RECEIVES;
                    }
                }
                continue;
            }
            thread::park();
        }
    }
}

/// Largest spin budget of [`LockstepReceiver`] (polls, ≈ 10–20 ns each): it must cover a
/// plant tick with its recording, for the fsw side.
const SPIN_MAX: u32 = 1_000;
/// Yields while waiting for one frame before parking (measured: 2 000 gave the fastest
/// lockstep with the recorder on two cores).
const YIELD_MAX: u32 = 2_000;
/// A yield that took longer than this ran another program's thread.
const YIELD_CONTENDED: std::time::Duration = std::time::Duration::from_micros(500);
/// Receives without yields after a contended yield (100 s of flight at the 100 Hz tick).
const UNYIELDING_RECEIVES: u32 = 10_000;
/// Smallest spin budget of [`LockstepReceiver`].
const SPIN_MIN: u32 = 16;
/// Receives between two probes of the full spin budget.
const SPIN_PROBE_RECEIVES: u32 = 256;

/// How one fsw tick is flown: one exchange per tick, or, with the fast payload attitude
/// loop (`[fsw.attitude] fast_loop`), `ATTITUDE_SUBTICKS_PER_TICK` exchanges — the tick
/// itself, then attitude sub-ticks that carry a payload gyro sample and a `TickSync` to
/// the fsw and a payload torque back — with the plant integrating between them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TickSchedule {
    /// Exchanges per fsw tick (1: no sub-ticks).
    pub(crate) exchanges_per_tick: u32,
    /// Plant integration steps after each exchange.
    pub(crate) plant_steps_per_exchange: u32,
}

impl TickSchedule {
    /// The schedule the fsw configuration asks for.
    pub(crate) fn for_fsw(config: &fsw::FswConfig) -> Self {
        if config.attitude.fast_loop {
            Self {
                exchanges_per_tick: ATTITUDE_SUBTICKS_PER_TICK,
                plant_steps_per_exchange: PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK,
            }
        } else {
            Self {
                exchanges_per_tick: 1,
                plant_steps_per_exchange: PLANT_SUBSTEPS_PER_TICK,
            }
        }
    }

    /// \[s\] The plant's integration step under this schedule.
    pub(crate) fn plant_dt_s(&self) -> f64 {
        1.0 / f64::from(FSW_RATE_HZ * self.exchanges_per_tick * self.plant_steps_per_exchange)
    }

    /// Sensor set-up for this schedule (the gyro's sample period).
    pub(crate) fn configure(&self, sensors: &mut Sensors) {
        if self.exchanges_per_tick > 1 {
            sensors.set_gyro_rate_hz(ATTITUDE_FAST_RATE_HZ);
        }
    }

    /// The plant's messages of exchange `sub` of fsw tick `tick`, in bus order. `sub` 0:
    /// the sensor samples due at t_k, then the tick boundary; an attitude sub-tick: the
    /// payload gyro sample, then its boundary.
    pub(crate) fn plant_messages(
        &self,
        sensors: &mut Sensors,
        plant: &Plant,
        tick: u64,
        sub: u32,
        msgs: &mut Vec<BusMessage>,
    ) {
        let time_us = tick * FSW_DT_US + u64::from(sub) * ATTITUDE_FAST_DT_US;
        msgs.clear();
        if sub == 0 {
            sensors.sample(tick, time_us, plant, msgs);
        } else {
            sensors.sample_gyro(time_us, plant, msgs);
        }
        msgs.push(BusMessage::Tick(TickSync {
            header: Header {
                seq: (tick * u64::from(self.exchanges_per_tick) + u64::from(sub)) as u32,
                time_us,
            },
            tick,
        }));
    }

    /// Integrate the plant to the next exchange; `true` once it has touched down.
    pub(crate) fn advance(&self, plant: &mut Plant) -> Result<bool, RunError> {
        if plant.touchdown().is_some() {
            return Ok(true);
        }
        for _ in 0..self.plant_steps_per_exchange {
            if plant.step()? {
                return Ok(true);
            }
        }
        Ok(false)
    }
}

/// Append the frame of `msg` to `out`, encoded in place at its end.
fn encode_into(msg: &BusMessage, out: &mut Vec<u8>) -> Result<usize, wire::EncodeError> {
    let start = out.len();
    out.resize(start + MAX_FRAME_LEN, 0);
    let encoded = wire::encode(msg, &mut out[start..]).map(|frame| frame.len());
    out.truncate(start + encoded.as_ref().map_or(0, |len| *len));
    encoded
}

/// Fly `scenario` with `options`; blocks until the run ends.
pub fn run(scenario: &LoadedScenario, options: &RunOptions) -> Result<RunOutput, RunError> {
    let wall = Instant::now();
    let sc = &scenario.scenario;
    let sigkill_at = sigkill_at_tick()?;
    let schedule = TickSchedule::for_fsw(&sc.fsw);
    let plant = Plant::new(&sc.plant, &sc.initial, options.seed, schedule.plant_dt_s())?;
    let mut sensors = Sensors::new(&sc.plant.sensors, options.seed);
    schedule.configure(&mut sensors);
    let fsw_config = sc.fsw.clone();
    let fsw = Fsw::new(&fsw_config).map_err(RunError::FswConfig)?;
    // The firmware first: a missing QEMU or firmware fails before any file is written.
    let endpoint = match &options.pil {
        Some(pil) => FswEndpoint::Pil(Box::new(PilLink::start(pil, &fsw_config).map_err(RunError::Pil)?)),
        None => FswEndpoint::InProcess(FswSide::new(fsw)),
    };
    let max_ticks = (sc.stop.max_time_s * f64::from(FSW_RATE_HZ)).ceil() as u64;
    tracing::info!(
        scenario = %sc.meta.name,
        origin = %scenario.origin,
        seed = options.seed,
        fsw_rate_hz = FSW_RATE_HZ,
        plant_step_s = schedule.plant_dt_s(),
        max_time_s = sc.stop.max_time_s,
        log = ?options.out,
        "starting run"
    );
    let stop_at_touchdown = sc.stop.stop_at_touchdown;

    let mut writer = match &options.out {
        Some(path) => {
            let mut meta = LogMetadata::new(&sc.meta.name, &scenario.source, options.seed);
            if let FswEndpoint::Pil(link) = &endpoint {
                meta.mode = "PIL".to_owned();
                let mut w = LogWriter::create(path, &meta)?;
                w.write_metadata(crate::log::PIL_METADATA_NAME, link.identity().to_map())?;
                Some(w)
            } else {
                Some(LogWriter::create(path, &meta)?)
            }
        }
        None => None,
    };
    let bar = progress_bar(options.progress, sc.stop.max_time_s, &sc.meta.name);
    let (record_tx, record_rx) = bounded::<Batch>(RECORD_QUEUE_BATCHES);
    let recorder_handle = match writer.take() {
        Some(w) => Some(
            thread::Builder::new()
                .name("recorder".into())
                .spawn(move || recorder_thread(w, &record_rx))
                .map_err(|_| RunError::Thread("recorder"))?,
        ),
        None => None,
    };
    let recorder = Recorder {
        tx: recorder_handle.as_ref().map(|_| record_tx),
        batch: Batch::default(),
        bar: bar.clone(),
    };

    let mut plant_side = PlantSide::new(plant, sensors, schedule, max_ticks, stop_at_touchdown, recorder);
    plant_side.stop = options.stop.clone();
    plant_side.sigkill_at_tick = sigkill_at;
    let fsw_side = endpoint;
    let (plant_result, fsw_result) = if options.single_thread {
        run_inline(plant_side, fsw_side)
    } else {
        let (to_fsw_tx, to_fsw_rx) = lockstep_channel();
        let (from_fsw_tx, from_fsw_rx) = lockstep_channel();
        let fsw_handle = thread::Builder::new()
            .name("fsw".into())
            .spawn(move || {
                lockstep_thread_start("fsw");
                fsw_thread(fsw_side, to_fsw_rx, from_fsw_tx)
            })
            .map_err(|_| RunError::Thread("fsw"))?;
        let plant_handle = thread::Builder::new()
            .name("plant".into())
            .spawn(move || {
                lockstep_thread_start("plant");
                plant_thread(plant_side, to_fsw_tx, from_fsw_rx)
            })
            .map_err(|_| RunError::Thread("plant"))?;
        let plant_result = plant_handle.join().map_err(|_| RunError::Thread("plant"))?;
        let fsw_result = fsw_handle.join().map_err(|_| RunError::Thread("fsw"))?;
        (plant_result, fsw_result)
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let writer = match recorder_handle {
        Some(h) => Some(h.join().map_err(|_| RunError::Thread("recorder"))??),
        None => None,
    };
    // On a failure the log keeps the flight up to it, finished (readable to the end), with
    // the reason in a metadata record. The fsw side's error says more than the plant's
    // "the fsw thread stopped".
    let failure = match (plant_result, fsw_result) {
        (_, Err(e)) | (Err(e), Ok(_)) => Err(e),
        (Ok(end), Ok(pil_end)) => Ok((end, pil_end)),
    };
    let (end, pil_end) = match failure {
        Ok(v) => v,
        Err(e) => {
            if let Some(mut w) = writer {
                let reason = BTreeMap::from([("reason".to_owned(), e.to_string())]);
                let _ = w.write_metadata(crate::log::RUN_ERROR_METADATA_NAME, reason);
                let _ = w.finish();
            }
            return Err(e);
        }
    };

    let PlantEnd { fold, end, interrupted } = end;
    match &end.touchdown {
        Some(td) => tracing::info!(
            time_s = td.time_s,
            north_m = td.position_ned_m[0],
            east_m = td.position_ned_m[1],
            "touchdown"
        ),
        // An interrupted run says so itself (the caller reports the interruption).
        None if interrupted => {}
        None => tracing::warn!(
            sim_time_s = end.final_truth.time_s,
            "no touchdown before the time limit"
        ),
    }
    let (summary, series) = fold.finish(&sc.meta.name, options.seed, &end);
    if summary.fsw_messages_rejected > 0 {
        tracing::warn!(rejected = summary.fsw_messages_rejected, "the fsw rejected messages");
    }
    if let Some(mut w) = writer {
        w.write_summary(summary.log_entries())?;
        w.finish()?;
    }
    let summary = Summary {
        wall_time_s: wall.elapsed().as_secs_f64(),
        ..summary
    };
    Ok(RunOutput {
        summary,
        final_truth: end.final_truth,
        series,
        interrupted,
        pil_report: pil_end.map(|e| e.report),
    })
}

fn progress_bar(enabled: bool, max_time_s: f64, name: &str) -> Option<indicatif::ProgressBar> {
    if !enabled {
        return None;
    }
    let bar =
        indicatif::ProgressBar::with_draw_target(Some(max_time_s as u64), indicatif::ProgressDrawTarget::stderr());
    if bar.is_hidden() {
        return None;
    }
    let style = indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] t = {pos} s  {msg}  ({elapsed})")
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(name.to_owned());
    Some(bar)
}

/// The plant's side of the lockstep: truth, sensors, the recorder and the summary
/// statistics. [`PlantSide::outgoing`] gives the frames of tick k; [`PlantSide::incoming`]
/// takes the fsw's reply, holds the command and integrates to t_{k+1}.
struct PlantSide {
    plant: Plant,
    sensors: Sensors,
    max_ticks: u64,
    stop_at_touchdown: bool,
    recorder: Recorder,
    fold: FlightFold,
    msgs: Vec<BusMessage>,
    /// The fsw's messages of the current exchange (a buffer kept between exchanges).
    reply: Vec<BusMessage>,
    schedule: TickSchedule,
    tick: u64,
    /// Exchange within the tick (0: the fsw tick, then attitude sub-ticks).
    sub: u32,
    truth: Truth,
    /// Stop request (Ctrl-C), checked once per tick.
    stop: Option<Arc<AtomicBool>>,
    interrupted: bool,
    /// Fault injection of the crash tests ([`SIGKILL_AT_TICK_ENV`]): the tick at which the
    /// process kills itself.
    sigkill_at_tick: Option<u64>,
}

/// Fault injection for the crash tests: when this environment variable holds a tick
/// number k, `sil run` sends itself SIGKILL once the plant has flown k ticks (t = k /
/// `FSW_RATE_HZ`), so that a test knows the instant of the kill exactly. Unset in
/// normal use; a value that is not a tick number is an error.
pub const SIGKILL_AT_TICK_ENV: &str = "SIL_TEST_SIGKILL_AT_TICK";

fn sigkill_at_tick() -> Result<Option<u64>, RunError> {
    match std::env::var(SIGKILL_AT_TICK_ENV) {
        Err(std::env::VarError::NotPresent) => Ok(None),
        Ok(v) => v.trim().parse().map(Some).map_err(|_| RunError::BadEnv {
            name: SIGKILL_AT_TICK_ENV,
            value: v,
            expected: "a tick number",
        }),
        Err(std::env::VarError::NotUnicode(v)) => Err(RunError::BadEnv {
            name: SIGKILL_AT_TICK_ENV,
            value: v.to_string_lossy().into_owned(),
            expected: "a tick number",
        }),
    }
}

impl PlantSide {
    fn new(
        plant: Plant,
        sensors: Sensors,
        schedule: TickSchedule,
        max_ticks: u64,
        stop_at_touchdown: bool,
        recorder: Recorder,
    ) -> Self {
        let fold = FlightFold::new(plant.model().params());
        let truth = plant.truth();
        Self {
            plant,
            sensors,
            max_ticks,
            stop_at_touchdown,
            recorder,
            fold,
            msgs: Vec::with_capacity(8),
            reply: Vec::with_capacity(8),
            schedule,
            tick: 0,
            sub: 0,
            truth,
            stop: None,
            interrupted: false,
            sigkill_at_tick: None,
        }
    }

    /// Step 1 of an exchange: the sensors due at its time and its boundary, recorded.
    fn outgoing_messages(&mut self) -> &[BusMessage] {
        if self.sub == 0 {
            self.truth = self.plant.truth();
        }
        self.schedule
            .plant_messages(&mut self.sensors, &self.plant, self.tick, self.sub, &mut self.msgs);
        for m in &self.msgs {
            self.recorder.bus(m);
            self.fold.bus(m);
        }
        &self.msgs
    }

    /// [`PlantSide::outgoing_messages`] as frames, into `bytes` (cleared first; the
    /// lockstep hands the same buffers back and forth, so a tick allocates nothing).
    fn outgoing(&mut self, bytes: &mut Vec<u8>) -> Result<(), RunError> {
        bytes.clear();
        for m in self.outgoing_messages() {
            encode_into(m, bytes).map_err(RunError::Encode)?;
        }
        Ok(())
    }

    /// \[µs\] Time of the current exchange.
    fn exchange_time_us(&self) -> u64 {
        self.tick * FSW_DT_US + u64::from(self.sub) * ATTITUDE_FAST_DT_US
    }

    /// [`PlantSide::incoming_messages`] from the fsw's frames. A frame that does not
    /// decode ends the flight with its error; the messages before it are recorded.
    fn incoming(&mut self, reply: &[u8]) -> Result<bool, RunError> {
        let mut msgs = std::mem::take(&mut self.reply);
        msgs.clear();
        let mut bad = None;
        for frame in reply.split(|b| *b == 0).filter(|f| !f.is_empty()) {
            match wire::decode(frame) {
                Ok(msg) => msgs.push(msg),
                Err(error) => {
                    bad = Some(error);
                    break;
                }
            }
        }
        let result = match bad {
            None => self.incoming_messages(&msgs),
            Some(error) => {
                for m in &msgs {
                    self.recorder.bus(m);
                    self.fold.bus(m);
                }
                Err(RunError::BadFrame {
                    time_s: self.exchange_time_us() as f64 * 1e-6,
                    error,
                })
            }
        };
        self.reply = msgs;
        result
    }

    /// Steps 2–3 of an exchange: take the fsw's reply, hold its commands, integrate to the
    /// next exchange (t_{k+1} without sub-ticks). Returns true when the flight is over.
    fn incoming_messages(&mut self, reply: &[BusMessage]) -> Result<bool, RunError> {
        let time_us = self.exchange_time_us();
        let time_s = time_us as f64 * 1e-6;
        let mut command = None;
        let mut torque = None;
        for msg in reply {
            match msg {
                BusMessage::Actuator(c) => command = Some(*c),
                BusMessage::PayloadTorque(c) => torque = Some(*c),
                _ => {}
            }
            self.recorder.bus(msg);
            self.fold.bus(msg);
        }
        if self.sub == 0 {
            let command = command.ok_or(RunError::MissingCommand { time_s })?;
            self.plant.apply_command(&command);
        } else if command.is_some() {
            return Err(RunError::UnexpectedCommand { time_s });
        }
        if let Some(c) = torque {
            self.plant
                .apply_payload_torque_command(c.torque_payload_body_nm.map(f64::from), c.valid);
        }
        if self.sub == 0 && interfaces::rates::is_due(time_us, TRUTH_LOG_RATE_HZ) {
            self.recorder.truth(time_us, &self.truth);
            self.fold.truth(&self.truth);
            self.recorder.progress(&self.truth);
            self.plant.reset_truth_peaks();
        }

        let landed = self.schedule.advance(&mut self.plant)?;
        self.sub += 1;
        if self.sub < self.schedule.exchanges_per_tick {
            return Ok(landed && self.stop_at_touchdown);
        }
        self.sub = 0;
        self.tick += 1;
        if self.sigkill_at_tick == Some(self.tick) {
            // SAFETY: kill(2) with our own pid and a valid signal number has no memory
            // effects; SIGKILL ends the process here.
            unsafe {
                libc::kill(libc::getpid(), libc::SIGKILL);
            }
        }
        if self.tick.is_multiple_of(RECORD_BATCH_TICKS) && self.recorder.flush().is_err() {
            // The recorder stopped on an error: stop flying; the error comes from its join.
            return Ok(true);
        }
        if self.stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed)) {
            self.interrupted = true;
            return Ok(true);
        }
        Ok((landed && self.stop_at_touchdown) || self.tick >= self.max_ticks)
    }

    /// The flight failed: hand what is recorded to the recorder (the log keeps it).
    fn abort(mut self) {
        let _ = self.recorder.flush();
    }

    fn finish(mut self) -> PlantEnd {
        let end = EndRecord {
            final_truth: self.plant.truth(),
            touchdown: self.plant.touchdown().map(TouchdownRecord::new),
        };
        // The end record (final state, touchdown), so the log ends where the flight ended.
        self.recorder.end((end.final_truth.time_s * 1e6).round() as u64, &end);
        // A failed hand-over means the recorder stopped on an error, reported at its join.
        let _ = self.recorder.flush();
        drop(self.recorder);
        PlantEnd {
            fold: self.fold,
            end,
            interrupted: self.interrupted,
        }
    }
}

/// A lockstep thread asks for a short time slice ([`crate::sched::request_short_slice`]).
fn lockstep_thread_start(name: &str) {
    if let Err(e) = crate::sched::request_short_slice(crate::sched::LOCKSTEP_SLICE_NS) {
        tracing::debug!("{name} thread keeps the default time slice: {e}");
    }
}

fn plant_thread(
    mut side: PlantSide,
    to_fsw: LockstepSender,
    mut from_fsw: LockstepReceiver,
) -> Result<PlantEnd, RunError> {
    let mut fly = || -> Result<(), RunError> {
        // The fsw's reply buffer carries the next tick's frames back to it.
        let mut bytes = Vec::with_capacity(8 * MAX_FRAME_LEN);
        loop {
            side.outgoing(&mut bytes)?;
            if to_fsw.send(bytes).is_err() {
                return Err(RunError::Thread("fsw"));
            }
            bytes = from_fsw.recv().map_err(|_| RunError::Thread("fsw"))?;
            if side.incoming(&bytes)? {
                return Ok(());
            }
        }
    };
    match fly() {
        Ok(()) => Ok(side.finish()),
        Err(e) => {
            side.abort();
            Err(e)
        }
    }
}

/// The flight software's side of the lockstep: frames in, one step per tick boundary,
/// frames out.
pub(crate) struct FswSide {
    fsw: Fsw,
    splitter: FrameSplitter,
    assembler: InputAssembler,
}

impl FswSide {
    pub(crate) fn new(fsw: Fsw) -> Self {
        Self {
            fsw,
            splitter: FrameSplitter::new(),
            assembler: InputAssembler::new(),
        }
    }

    /// Take the frames of one tick (or any part of the stream), step the fsw at every
    /// tick boundary, and return its frames.
    pub(crate) fn handle(&mut self, bytes: &[u8]) -> Result<Vec<u8>, RunError> {
        let mut reply = Vec::with_capacity(2 * MAX_FRAME_LEN);
        self.handle_into(bytes, &mut reply)?;
        Ok(reply)
    }

    /// [`FswSide::handle`], the frames appended to `reply`.
    fn handle_into(&mut self, bytes: &[u8], reply: &mut Vec<u8>) -> Result<(), RunError> {
        let mut frames = self.splitter.push(bytes);
        while let Some(item) = frames.next_frame() {
            let Ok(frame) = item else {
                self.assembler.reject_frame();
                continue;
            };
            let Ok(msg) = wire::decode(frame) else {
                self.assembler.reject_frame();
                continue;
            };
            if let Some(out) = step_at_boundary(&mut self.assembler, &mut self.fsw, &msg) {
                for m in out.bus_messages().iter().flatten() {
                    encode_into(m, reply).map_err(RunError::Encode)?;
                }
            }
        }
        Ok(())
    }

    /// [`FswSide::handle`] without the wire: the plant's messages of one exchange in,
    /// the fsw's messages appended to `reply`. The wire format round-trips every message
    /// exactly, so this flies the same bits as the frames (tests/determinism.rs).
    fn handle_messages(&mut self, msgs: &[BusMessage], reply: &mut Vec<BusMessage>) {
        for msg in msgs {
            if let Some(out) = step_at_boundary(&mut self.assembler, &mut self.fsw, msg) {
                reply.extend(out.bus_messages().iter().flatten());
            }
        }
    }
}

/// Push one plant message into the assembler; at a tick boundary, step the fsw.
fn step_at_boundary(assembler: &mut InputAssembler, fsw: &mut Fsw, msg: &BusMessage) -> Option<FswOutputs> {
    let inputs = assembler.push(msg)?;
    Some(fsw.step(&inputs))
}

/// What answers the plant's frames: the fsw in this process, or the firmware under QEMU.
// One per run, moved once: the size of the in-process variant costs nothing.
#[allow(clippy::large_enum_variant)]
enum FswEndpoint {
    InProcess(FswSide),
    Pil(Box<PilLink>),
}

impl FswEndpoint {
    /// The reply to `bytes` into `reply` (cleared first).
    fn handle_into(&mut self, bytes: &[u8], reply: &mut Vec<u8>) -> Result<(), RunError> {
        reply.clear();
        match self {
            FswEndpoint::InProcess(side) => side.handle_into(bytes, reply),
            FswEndpoint::Pil(link) => {
                reply.extend_from_slice(&link.exchange(bytes).map_err(RunError::Pil)?);
                Ok(())
            }
        }
    }

    /// The flight is over: for the firmware, close its input and check its exit.
    fn finish(self) -> Result<Option<PilEnd>, RunError> {
        match self {
            FswEndpoint::InProcess(_) => Ok(None),
            FswEndpoint::Pil(link) => link.finish().map(Some).map_err(RunError::Pil),
        }
    }
}

fn fsw_thread(
    mut side: FswEndpoint,
    mut from_plant: LockstepReceiver,
    to_plant: LockstepSender,
) -> Result<Option<PilEnd>, RunError> {
    // The plant's frame buffer of one tick carries the reply of the next back to it.
    let mut reply = Vec::with_capacity(8 * MAX_FRAME_LEN);
    while let Ok(bytes) = from_plant.recv() {
        side.handle_into(&bytes, &mut reply)?;
        if to_plant.send(reply).is_err() {
            break;
        }
        reply = bytes;
    }
    side.finish()
}

/// Both sides in the calling thread, alternating: the same messages in the same order as
/// the threaded run, so the same bytes and the same summary. The in-process fsw takes the
/// messages themselves (the wire format round-trips each exactly, and a campaign spends a
/// quarter of its time in it otherwise); the firmware takes frames.
fn run_inline(
    mut plant: PlantSide,
    mut fsw: FswEndpoint,
) -> (Result<PlantEnd, RunError>, Result<Option<PilEnd>, RunError>) {
    let mut reply = Vec::with_capacity(8);
    let (mut bytes, mut frames) = (Vec::new(), Vec::new());
    let mut fly = || -> Result<(), RunError> {
        loop {
            let landed = match &mut fsw {
                FswEndpoint::InProcess(side) => {
                    reply.clear();
                    side.handle_messages(plant.outgoing_messages(), &mut reply);
                    plant.incoming_messages(&reply)?
                }
                FswEndpoint::Pil(_) => {
                    plant.outgoing(&mut bytes)?;
                    fsw.handle_into(&bytes, &mut frames)?;
                    plant.incoming(&frames)?
                }
            };
            if landed {
                return Ok(());
            }
        }
    };
    match fly() {
        Ok(()) => (Ok(plant.finish()), fsw.finish()),
        Err(e) => {
            plant.abort();
            (Err(e), Ok(None))
        }
    }
}
