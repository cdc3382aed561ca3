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
//! Each side blocks on the other, so the sequence of frames — and so the log — depends
//! only on the scenario and the seed, never on thread timing. The fsw's compute time is
//! taken as zero: the command for t_k acts from t_k.

use std::path::PathBuf;
use std::thread;
use std::time::Instant;

use crossbeam_channel::{bounded, Receiver, Sender};
use fsw::{Fsw, InputAssembler};
use interfaces::rates::{FSW_DT_US, FSW_RATE_HZ, PLANT_SUBSTEPS_PER_TICK, TRUTH_LOG_RATE_HZ};
use interfaces::wire::{self, FrameSplitter, MAX_FRAME_LEN};
use interfaces::{BusMessage, Header, TickSync, Topic};
use plant::{Plant, Sensors, Truth};

use crate::log::{LogError, LogMetadata, LogWriter};
use crate::scenario::LoadedScenario;
use crate::series::{Channel, Series, SeriesRow, SERIES_RATE_HZ};
use crate::summary::{Accumulator, EstimationStats, Summary};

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
    /// channels: the same frames in the same order, so the same log and summary. For
    /// campaigns that run one flight per core.
    pub single_thread: bool,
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
    /// A frame could not be encoded (a bug: every message fits `MAX_FRAME_LEN`).
    Encode(wire::EncodeError),
    /// A frame from the fsw could not be decoded.
    BadFrame {
        /// [s] time of the tick.
        time_s: f64,
        /// Why.
        error: wire::DecodeError,
    },
    /// The fsw sent no actuator command in a tick.
    MissingCommand {
        /// [s] time of the tick.
        time_s: f64,
    },
    /// A thread stopped unexpectedly.
    Thread(&'static str),
}

impl core::fmt::Display for RunError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RunError::Plant(e) => write!(f, "plant: {e}"),
            RunError::FswConfig(e) => write!(f, "fsw configuration ([fsw] table): {e}"),
            RunError::Log(e) => write!(f, "{e}"),
            RunError::Encode(e) => write!(f, "encoding a frame: {e}"),
            RunError::BadFrame { time_s, error } => write!(f, "bad frame from the fsw at t = {time_s:.3} s: {error}"),
            RunError::MissingCommand { time_s } => write!(f, "the fsw sent no actuator command at t = {time_s:.3} s"),
            RunError::Thread(which) => write!(f, "the {which} thread stopped unexpectedly"),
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
}

/// The plant thread's result.
struct PlantEnd {
    summary_parts: PlantSummary,
    final_truth: Truth,
    series: Series,
}

/// Ticks per batch handed from the plant thread to the recorder thread.
const RECORD_BATCH_TICKS: u64 = 50;

/// Frames and truth of `RECORD_BATCH_TICKS` ticks, in bus order.
#[derive(Default)]
struct Batch {
    bytes: Vec<u8>,
    frames: Vec<(Topic, u64, u32, usize, usize)>,
    truths: Vec<(u64, Truth)>,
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
    fn enabled(&self) -> bool {
        self.tx.is_some()
    }

    fn frame(&mut self, topic: Topic, header: &Header, frame: &[u8]) {
        if self.tx.is_some() {
            let start = self.batch.bytes.len();
            self.batch.bytes.extend_from_slice(frame);
            self.batch
                .frames
                .push((topic, header.time_us, header.seq, start, frame.len()));
        }
    }

    fn truth(&mut self, time_us: u64, truth: &Truth) {
        if self.tx.is_some() {
            self.batch.truths.push((time_us, *truth));
        }
    }

    /// Hand over the current batch. `Err` when the recorder thread has stopped (its
    /// error is reported when it is joined).
    fn flush(&mut self) -> Result<(), ()> {
        if let Some(tx) = &self.tx {
            let batch = core::mem::take(&mut self.batch);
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

/// The recorder thread: writes every batch, in order, and hands the writer back.
fn recorder_thread(mut writer: LogWriter, rx: &Receiver<Batch>) -> Result<LogWriter, LogError> {
    let mut truth_seq = 0u32;
    for batch in rx.iter() {
        for &(topic, time_us, seq, start, len) in &batch.frames {
            writer.write_frame(topic, time_us, seq, &batch.bytes[start..start + len])?;
        }
        for (time_us, truth) in &batch.truths {
            writer.write_truth(*time_us, truth_seq, truth)?;
            truth_seq = truth_seq.wrapping_add(1);
        }
    }
    Ok(writer)
}

struct PlantSummary {
    touchdown: Option<plant::Touchdown>,
    acc: Accumulator,
    est: EstimationStats,
    frames_to_fsw: u64,
    frames_from_fsw: u64,
    fsw_rejected: u32,
    sim_time_s: f64,
}

/// Receive after a bounded poll that yields the core between tries, then block. In
/// lockstep the other side answers within microseconds, and parking/unparking a thread
/// every tick costs more than the tick's work, while busy-spinning would take the core
/// the recorder needs. Polling only changes *when* a message is taken, never *which*, so
/// the run stays deterministic.
fn recv_spin<T>(rx: &Receiver<T>) -> Result<T, crossbeam_channel::RecvError> {
    for _ in 0..POLL_TRIES {
        match rx.try_recv() {
            Ok(v) => return Ok(v),
            Err(crossbeam_channel::TryRecvError::Disconnected) => return Err(crossbeam_channel::RecvError),
            Err(crossbeam_channel::TryRecvError::Empty) => thread::yield_now(),
        }
    }
    rx.recv()
}

/// Polls before [`recv_spin`] blocks (measured: 2 000 polls gave the fastest lockstep on
/// two cores, with or without the recorder thread).
const POLL_TRIES: u32 = 2_000;

/// The plant's messages of fsw tick `tick`, in bus order: the sensor samples due at t_k,
/// then the tick boundary.
pub(crate) fn plant_tick_messages(sensors: &mut Sensors, plant: &Plant, tick: u64, msgs: &mut Vec<BusMessage>) {
    let time_us = tick * FSW_DT_US;
    msgs.clear();
    sensors.sample(tick, time_us, plant, msgs);
    msgs.push(BusMessage::Tick(TickSync {
        header: Header {
            seq: tick as u32,
            time_us,
        },
        tick,
    }));
}

/// Integrate the plant over one fsw tick (`PLANT_SUBSTEPS_PER_TICK` fixed steps); `true`
/// once it has touched down.
pub(crate) fn advance_one_tick(plant: &mut Plant) -> Result<bool, RunError> {
    if plant.touchdown().is_some() {
        return Ok(true);
    }
    for _ in 0..PLANT_SUBSTEPS_PER_TICK {
        if plant.step()? {
            return Ok(true);
        }
    }
    Ok(false)
}

fn encode_into(msg: &BusMessage, out: &mut Vec<u8>) -> Result<usize, wire::EncodeError> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let frame = wire::encode(msg, &mut buf)?;
    out.extend_from_slice(frame);
    Ok(frame.len())
}

/// Fly `scenario` with `options`; blocks until the run ends.
pub fn run(scenario: &LoadedScenario, options: &RunOptions) -> Result<RunOutput, RunError> {
    let wall = Instant::now();
    let sc = &scenario.scenario;
    let plant_dt = 1.0 / f64::from(FSW_RATE_HZ * PLANT_SUBSTEPS_PER_TICK);
    let plant = Plant::new(&sc.plant, &sc.initial, options.seed, plant_dt)?;
    let sensors = Sensors::new(&sc.plant.sensors, options.seed);
    let fsw_config = sc.fsw.clone();
    let fsw = Fsw::new(&fsw_config).map_err(RunError::FswConfig)?;
    let max_ticks = (sc.stop.max_time_s * f64::from(FSW_RATE_HZ)).ceil() as u64;
    tracing::info!(
        scenario = %sc.meta.name,
        origin = %scenario.origin,
        seed = options.seed,
        fsw_rate_hz = FSW_RATE_HZ,
        plant_step_s = plant_dt,
        max_time_s = sc.stop.max_time_s,
        log = ?options.out,
        "starting run"
    );
    let stop_at_touchdown = sc.stop.stop_at_touchdown;

    let mut writer = match &options.out {
        Some(path) => {
            let meta = LogMetadata::new(&sc.meta.name, &scenario.source, options.seed);
            Some(LogWriter::create(path, &meta)?)
        }
        None => None,
    };
    let bar = progress_bar(options.progress, sc.stop.max_time_s, &sc.meta.name);
    let (record_tx, record_rx) = bounded::<Batch>(64);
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

    let plant_side = PlantSide::new(plant, sensors, max_ticks, stop_at_touchdown, recorder);
    let fsw_side = FswSide::new(fsw);
    let (plant_result, fsw_result) = if options.single_thread {
        (run_inline(plant_side, fsw_side), Ok(()))
    } else {
        let (to_fsw_tx, to_fsw_rx) = bounded::<Vec<u8>>(1);
        let (from_fsw_tx, from_fsw_rx) = bounded::<Vec<u8>>(1);
        let fsw_handle = thread::Builder::new()
            .name("fsw".into())
            .spawn(move || fsw_thread(fsw_side, &to_fsw_rx, &from_fsw_tx))
            .map_err(|_| RunError::Thread("fsw"))?;
        let plant_handle = thread::Builder::new()
            .name("plant".into())
            .spawn(move || plant_thread(plant_side, &to_fsw_tx, &from_fsw_rx))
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
    let end = plant_result?;
    fsw_result?;

    let p = end.summary_parts;
    match &p.touchdown {
        Some(td) => tracing::info!(
            time_s = td.time_s,
            north_m = td.state.position_ned_m.x,
            east_m = td.state.position_ned_m.y,
            "touchdown"
        ),
        None => tracing::warn!(sim_time_s = p.sim_time_s, "no touchdown before the time limit"),
    }
    if p.fsw_rejected > 0 {
        tracing::warn!(rejected = p.fsw_rejected, "the fsw rejected messages");
    }
    let td = p.touchdown.as_ref();
    let (max_e, max_roll, max_yaw) = p.acc.extremes();
    let summary = Summary {
        scenario: sc.meta.name.clone(),
        seed: options.seed,
        touched_down: td.is_some(),
        descent_time_s: td.map(|t| t.time_s),
        range_m: td.map(|t| t.state.position_ned_m.xy().norm()),
        touchdown_north_m: td.map(|t| t.state.position_ned_m.x),
        touchdown_east_m: td.map(|t| t.state.position_ned_m.y),
        touchdown_vz_mps: td.map(|_| end.final_truth.velocity_ned_mps[2]),
        touchdown_vh_mps: td.map(|_| end.final_truth.velocity_ned_mps[0].hypot(end.final_truth.velocity_ned_mps[1])),
        touchdown_alpha_deg: td.map(|t| t.diagnostics.alpha_rad.to_degrees()),
        touchdown_latitude_deg: td.map(|t| t.state.latitude_rad.to_degrees()),
        touchdown_longitude_deg: td.map(|t| t.state.longitude_rad.to_degrees()),
        alpha_mean_deg: p.acc.alpha_mean_deg(),
        payload_pitch_mean_deg: p.acc.payload_pitch_mean_deg(),
        max_abs_east_m: max_e,
        max_abs_roll_deg: max_roll,
        max_abs_yaw_deg: max_yaw,
        max_abs_sideslip_deg: p.acc.max_abs_beta_deg(),
        max_abs_delta_a_m: p.acc.max_abs_delta_a_m(),
        saturated_time_s: p.acc.saturated_time_s(interfaces::rates::FSW_DT_S),
        max_lateral_excursion_m: p.acc.max_lateral_excursion_m(),
        touchdown_lateral_m: td.map(|t| p.acc.lateral_of(t.state.position_ned_m.x, t.state.position_ned_m.y)),
        yaw_tracking_error_max_deg: p.acc.yaw_tracking_error_max_deg(),
        spiral_diameter_m: p.acc.spiral_diameter_m(),
        max_turn_rate_high_dps: p.acc.turn_rates_dps().0,
        max_turn_rate_low_dps: p.acc.turn_rates_dps().1,
        max_line_tension_n: p.acc.motor_extremes().0,
        max_motor_power_w: p.acc.motor_extremes().1,
        max_supply_voltage_v: p.acc.motor_extremes().2,
        voltage_sign_changes: p.acc.voltage_activity(interfaces::rates::FSW_DT_S).0,
        voltage_saturated_time_s: p.acc.voltage_activity(interfaces::rates::FSW_DT_S).1,
        settled_time_s: p.acc.voltage_activity(interfaces::rates::FSW_DT_S).2,
        camera_alpha_x_max_mrad: p.acc.attitude_extremes().0[0],
        camera_alpha_y_max_mrad: p.acc.attitude_extremes().0[1],
        payload_rate_max_mradps: p.acc.attitude_extremes().1,
        control_torque_max_nm: p.acc.attitude_extremes().2,
        nav_position_error_max_m: p.est.nav_error_max().0,
        nav_velocity_error_max_mps: p.est.nav_error_max().1,
        nav_heading_error_max_deg: p.est.nav_error_max().2,
        nav_nees_mean: p.est.nees().0,
        nav_nees_inside_95_fraction: p.est.nees().1,
        wind_error_mean_mps: p.est.wind().0,
        wind_error_max_mps: p.est.wind().1,
        wind_error_predicted_mean_mps: p.est.wind().2,
        wind_prediction_error_max_pct: p.est.wind_prediction_error_max_pct(),
        density_error_early_pct: p.est.density_errors_pct(p.sim_time_s).0,
        density_error_final_pct: p.est.density_errors_pct(p.sim_time_s).1,
        frames_to_fsw: p.frames_to_fsw,
        frames_from_fsw: p.frames_from_fsw,
        fsw_messages_rejected: p.fsw_rejected,
        sim_time_s: p.sim_time_s,
        wall_time_s: 0.0,
    };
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
        series: end.series,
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
    acc: Accumulator,
    est: EstimationStats,
    series: Series,
    msgs: Vec<BusMessage>,
    framed: Vec<u8>,
    frames_to_fsw: u64,
    frames_from_fsw: u64,
    fsw_rejected: u32,
    max_voltage_v: f64,
    tick: u64,
    truth: Truth,
}

impl PlantSide {
    fn new(plant: Plant, sensors: Sensors, max_ticks: u64, stop_at_touchdown: bool, recorder: Recorder) -> Self {
        let max_voltage_v = plant.model().params().actuators.max_supply_voltage_v;
        let truth = plant.truth();
        Self {
            plant,
            sensors,
            max_ticks,
            stop_at_touchdown,
            recorder,
            acc: Accumulator::default(),
            est: EstimationStats::default(),
            series: Series::default(),
            msgs: Vec::with_capacity(8),
            framed: Vec::with_capacity(MAX_FRAME_LEN),
            frames_to_fsw: 0,
            frames_from_fsw: 0,
            fsw_rejected: 0,
            max_voltage_v,
            tick: 0,
            truth,
        }
    }

    /// Step 1 of a tick: the sensors due at t_k and the tick boundary, as frames.
    fn outgoing(&mut self) -> Result<Vec<u8>, RunError> {
        self.truth = self.plant.truth();
        self.acc.add(&self.truth);
        plant_tick_messages(&mut self.sensors, &self.plant, self.tick, &mut self.msgs);
        let mut bytes = Vec::with_capacity(self.msgs.len() * MAX_FRAME_LEN);
        for m in &self.msgs {
            let start = bytes.len();
            encode_into(m, &mut bytes).map_err(RunError::Encode)?;
            self.recorder.frame(m.topic(), m.header(), &bytes[start..]);
        }
        self.frames_to_fsw += self.msgs.len() as u64;
        Ok(bytes)
    }

    /// Steps 2–3 of a tick: take the fsw's reply, hold its command, integrate to
    /// t_{k+1}. Returns true when the flight is over.
    fn incoming(&mut self, reply: &[u8]) -> Result<bool, RunError> {
        let time_us = self.tick * FSW_DT_US;
        let time_s = time_us as f64 * 1e-6;
        let truth = self.truth;
        let sample_series = self.tick.is_multiple_of(u64::from(FSW_RATE_HZ / SERIES_RATE_HZ));
        let mut command = None;
        let mut torque = None;
        let (mut telemetry, mut nav, mut atmosphere) = (None, None, None);
        for frame in reply.split(|b| *b == 0).filter(|f| !f.is_empty()) {
            let msg = wire::decode(frame).map_err(|error| RunError::BadFrame { time_s, error })?;
            self.frames_from_fsw += 1;
            match &msg {
                BusMessage::Actuator(c) => command = Some(*c),
                BusMessage::Nav(n) => nav = Some(*n),
                BusMessage::PayloadTorque(c) => torque = Some(*c),
                BusMessage::Atmosphere(a) => atmosphere = Some(*a),
                BusMessage::Telemetry(t) => {
                    telemetry = Some(*t);
                    self.fsw_rejected = t.messages_rejected;
                    self.acc.add_telemetry(t, &truth, self.max_voltage_v);
                }
                _ => {}
            }
            if self.recorder.enabled() {
                self.framed.clear();
                self.framed.extend_from_slice(frame);
                self.framed.push(0);
                self.recorder.frame(msg.topic(), msg.header(), &self.framed);
            }
        }
        if let Some(t) = &telemetry {
            self.est.add(t, nav.as_ref(), atmosphere.as_ref(), &truth);
            if sample_series {
                let e = &self.est.last;
                let mut row = SeriesRow::empty(time_s);
                row.set(Channel::AltitudeM, truth.altitude_m);
                row.set(
                    Channel::LateralOffsetM,
                    self.acc.lateral_of(truth.position_ned_m[0], truth.position_ned_m[1]),
                );
                row.set(Channel::DeltaACmdM, f64::from(t.delta_a_cmd_m));
                row.set(Channel::NavPositionErrorM, e.nav_position_error_m);
                row.set(Channel::NavVelocityErrorMps, e.nav_velocity_error_mps);
                row.set(Channel::NavHeadingErrorDeg, e.nav_heading_error_deg);
                row.set(Channel::WindErrorMps, e.wind_error_mps);
                row.set(Channel::WindErrorPredictedMps, e.wind_error_predicted_mps);
                row.set(Channel::WindPredictionErrorPct, e.wind_prediction_error_pct);
                row.set(Channel::DensityErrorPct, e.density_error_pct);
                self.series.rows.push(row);
            }
        }
        let command = command.ok_or(RunError::MissingCommand { time_s })?;
        self.plant.apply_command(&command);
        if let Some(c) = torque {
            self.plant
                .apply_payload_torque_command(c.torque_payload_body_nm.map(f64::from), c.valid);
        }

        if self.tick.is_multiple_of(u64::from(FSW_RATE_HZ / TRUTH_LOG_RATE_HZ)) {
            self.recorder.truth(time_us, &truth);
            self.recorder.progress(&truth);
        }

        let landed = advance_one_tick(&mut self.plant)?;
        self.tick += 1;
        if self.tick.is_multiple_of(RECORD_BATCH_TICKS) && self.recorder.flush().is_err() {
            // The recorder stopped on an error: stop flying; the error comes from its join.
            return Ok(true);
        }
        Ok((landed && self.stop_at_touchdown) || self.tick >= self.max_ticks)
    }

    fn finish(mut self) -> PlantEnd {
        let final_truth = self.plant.truth();
        // The final (touchdown) state, so the log ends where the flight ended.
        self.recorder
            .truth((final_truth.time_s * 1e6).round() as u64, &final_truth);
        // A failed hand-over means the recorder stopped on an error, reported at its join.
        let _ = self.recorder.flush();
        drop(self.recorder);
        PlantEnd {
            summary_parts: PlantSummary {
                touchdown: self.plant.touchdown().copied(),
                acc: self.acc,
                est: self.est,
                frames_to_fsw: self.frames_to_fsw,
                frames_from_fsw: self.frames_from_fsw,
                fsw_rejected: self.fsw_rejected,
                sim_time_s: self.plant.time_s(),
            },
            final_truth,
            series: self.series,
        }
    }
}

fn plant_thread(
    mut side: PlantSide,
    to_fsw: &Sender<Vec<u8>>,
    from_fsw: &Receiver<Vec<u8>>,
) -> Result<PlantEnd, RunError> {
    loop {
        let bytes = side.outgoing()?;
        if to_fsw.send(bytes).is_err() {
            return Err(RunError::Thread("fsw"));
        }
        let reply = recv_spin(from_fsw).map_err(|_| RunError::Thread("fsw"))?;
        if side.incoming(&reply)? {
            break;
        }
    }
    Ok(side.finish())
}

/// The flight software's side of the lockstep: frames in, one step per tick boundary,
/// frames out.
struct FswSide {
    fsw: Fsw,
    splitter: FrameSplitter,
    assembler: InputAssembler,
}

impl FswSide {
    fn new(fsw: Fsw) -> Self {
        Self {
            fsw,
            splitter: FrameSplitter::new(),
            assembler: InputAssembler::new(),
        }
    }

    fn handle(&mut self, bytes: &[u8]) -> Result<Vec<u8>, RunError> {
        let mut reply = Vec::with_capacity(2 * MAX_FRAME_LEN);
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
            if let Some(inputs) = self.assembler.push(&msg) {
                let out = self.fsw.step(&inputs);
                encode_into(&BusMessage::Actuator(out.actuator), &mut reply).map_err(RunError::Encode)?;
                encode_into(&BusMessage::Telemetry(out.telemetry), &mut reply).map_err(RunError::Encode)?;
                encode_into(&BusMessage::PayloadTorque(out.payload_torque), &mut reply).map_err(RunError::Encode)?;
                encode_into(&BusMessage::Nav(out.nav), &mut reply).map_err(RunError::Encode)?;
                encode_into(&BusMessage::Atmosphere(out.atmosphere), &mut reply).map_err(RunError::Encode)?;
            }
        }
        Ok(reply)
    }
}

fn fsw_thread(mut side: FswSide, from_plant: &Receiver<Vec<u8>>, to_plant: &Sender<Vec<u8>>) -> Result<(), RunError> {
    while let Ok(bytes) = recv_spin(from_plant) {
        let reply = side.handle(&bytes)?;
        if to_plant.send(reply).is_err() {
            break;
        }
    }
    Ok(())
}

/// Both sides in the calling thread, alternating: the same frames in the same order as
/// the threaded run, so the same bytes and the same summary.
fn run_inline(mut plant: PlantSide, mut fsw: FswSide) -> Result<PlantEnd, RunError> {
    loop {
        let bytes = plant.outgoing()?;
        let reply = fsw.handle(&bytes)?;
        if plant.incoming(&reply)? {
            break;
        }
    }
    Ok(plant.finish())
}
