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

mod error;
mod fsw_side;
mod plant_side;
mod recorder;
mod schedule;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::thread;
use std::time::Instant;

use crossbeam_channel::bounded;
use fsw::Fsw;
use interfaces::rates::FSW_RATE_HZ;
use interfaces::wire::{self, MAX_FRAME_LEN};
use interfaces::BusMessage;
use plant::{Plant, Sensors, Truth};

use std::collections::BTreeMap;

use crate::handoff::lockstep_channel;
use crate::log::{LogMetadata, LogWriter};
use crate::pil::{PilEnd, PilLink, PilOptions};
use crate::scenario::LoadedScenario;
use crate::series::Series;
use crate::summary::Summary;

pub use error::RunError;
pub(crate) use fsw_side::FswSide;
use fsw_side::{fsw_thread, FswEndpoint};
pub use plant_side::SIGKILL_AT_TICK_ENV;
use plant_side::{plant_thread, sigkill_at_tick, PlantEnd, PlantSide};
use recorder::{recorder_thread, Batch, Recorder, RECORD_QUEUE_BATCHES};
pub(crate) use schedule::TickSchedule;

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

/// Append the frame of `msg` to `out`, encoded in place at its end.
fn encode_into(msg: &BusMessage, out: &mut Vec<u8>) -> Result<usize, wire::EncodeError> {
    let start = out.len();
    out.resize(start + MAX_FRAME_LEN, 0);
    let encoded = wire::encode(msg, &mut out[start..]).map(|frame| frame.len());
    out.truncate(start + encoded.as_ref().map_or(0, |len| *len));
    encoded
}

/// The plant's sensors for a flight of `sc` with `seed` under `schedule`: the gyro's
/// period, and the payload camera (`[plant.target_camera]`, when enabled) looking for the
/// fsw's landing target (`[fsw.guidance.landing] target_north_m` / `target_east_m`, a
/// latitude/longitude already resolved to them by the loader): one key places the target
/// for both, so the camera sees the target the fsw flies to.
pub(crate) fn sensors_for(sc: &crate::scenario::Scenario, seed: u64, schedule: &TickSchedule) -> Sensors {
    let mut sensors = Sensors::new(&sc.plant.sensors, seed);
    schedule.configure(&mut sensors);
    let target = &sc.fsw.guidance.landing;
    sensors.set_target_camera(
        &sc.plant.target_camera,
        sc.plant.camera.position_from_joint_m,
        [f64::from(target.target_north_m), f64::from(target.target_east_m)],
    );
    sensors.set_faults(&sc.fault, sc.plant.environment.planet_radius_m, &sc.plant.target_camera);
    sensors
}

/// Fly `scenario` with `options`; blocks until the run ends.
pub fn run(scenario: &LoadedScenario, options: &RunOptions) -> Result<RunOutput, RunError> {
    let wall = Instant::now();
    let sc = &scenario.scenario;
    let sigkill_at = sigkill_at_tick()?;
    let schedule = TickSchedule::for_fsw(&sc.fsw);
    let plant = Plant::new(&sc.plant, &sc.initial, options.seed, schedule.plant_dt_s())?;
    let sensors = sensors_for(sc, options.seed, &schedule);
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

    let mut plant_side = PlantSide::new(
        plant,
        sensors,
        schedule,
        max_ticks,
        stop_at_touchdown,
        recorder,
        &sc.fault,
    );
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

/// A lockstep thread asks for a short time slice ([`crate::sched::request_short_slice`]).
fn lockstep_thread_start(name: &str) {
    if let Err(e) = crate::sched::request_short_slice(crate::sched::LOCKSTEP_SLICE_NS) {
        tracing::debug!("{name} thread keeps the default time slice: {e}");
    }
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
