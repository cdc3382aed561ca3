//! The plant's side of the lockstep: sensors out, the fsw's reply in, integration to the
//! next exchange; and the plant thread.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use interfaces::rates::{ATTITUDE_FAST_DT_US, FSW_DT_US, TRUTH_LOG_RATE_HZ};
use interfaces::wire::{self, MAX_FRAME_LEN};
use interfaces::BusMessage;
use plant::faults::{ActuatorFaults, FaultEvent, FaultSpec, FaultTimeline};
use plant::{Plant, Sensors, Truth};

use super::recorder::{Recorder, RECORD_BATCH_TICKS};
use super::{encode_into, RunError, TickSchedule};
use crate::fold::{EndRecord, FlightFold, TouchdownRecord};
use crate::handoff::{LockstepReceiver, LockstepSender};

/// The plant thread's result.
pub(super) struct PlantEnd {
    pub(super) fold: FlightFold,
    pub(super) end: EndRecord,
    pub(super) interrupted: bool,
}

/// The plant's side of the lockstep: truth, sensors, the recorder and the summary
/// statistics. [`PlantSide::outgoing`] gives the frames of tick k; [`PlantSide::incoming`]
/// takes the fsw's reply, holds the command and integrates to t_{k+1}.
pub(super) struct PlantSide {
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
    pub(super) stop: Option<Arc<AtomicBool>>,
    interrupted: bool,
    /// Fault injection of the crash tests ([`SIGKILL_AT_TICK_ENV`]): the tick at which the
    /// process kills itself.
    pub(super) sigkill_at_tick: Option<u64>,
    /// The scenario's `[[fault]]` tables (issue 22): the sensors apply theirs; the motor
    /// and line faults are set on the plant at each tick where a fault starts or ends.
    faults: Vec<FaultSpec>,
    timeline: FaultTimeline,
    /// This tick's fault starts and ends (a buffer kept between ticks).
    fault_events: Vec<FaultEvent>,
}

/// Fault injection for the crash tests: when this environment variable holds a tick
/// number k, `sil run` sends itself SIGKILL once the plant has flown k ticks (t = k /
/// `FSW_RATE_HZ`), so that a test knows the instant of the kill exactly. Unset in
/// normal use; a value that is not a tick number is an error.
pub const SIGKILL_AT_TICK_ENV: &str = "SIL_TEST_SIGKILL_AT_TICK";

pub(super) fn sigkill_at_tick() -> Result<Option<u64>, RunError> {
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
    pub(super) fn new(
        plant: Plant,
        sensors: Sensors,
        schedule: TickSchedule,
        max_ticks: u64,
        stop_at_touchdown: bool,
        recorder: Recorder,
        faults: &[FaultSpec],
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
            faults: faults.to_vec(),
            timeline: FaultTimeline::new(faults),
            fault_events: Vec::new(),
        }
    }

    /// The faults starting and ending at this tick: recorded, and the motor and line
    /// faults set on the plant (before the tick's sensors sample it).
    fn advance_faults(&mut self) {
        if self.timeline.is_empty() {
            return;
        }
        let time_s = self.exchange_time_us() as f64 * 1e-6;
        self.fault_events.clear();
        self.timeline.advance(time_s, &mut self.fault_events);
        if self.fault_events.is_empty() {
            return;
        }
        self.plant.set_actuator_faults(ActuatorFaults::at(&self.faults, time_s));
        for e in &self.fault_events {
            tracing::info!(time_s = e.time_s, index = e.index, component = e.component.name(), kind = e.kind.name(), event = ?e.event, "fault");
            self.recorder.fault(e);
            self.fold.fault(e);
        }
    }

    /// Step 1 of an exchange: the sensors due at its time and its boundary, recorded.
    pub(super) fn outgoing_messages(&mut self) -> &[BusMessage] {
        if self.sub == 0 {
            self.advance_faults();
            self.truth = self.plant.truth();
        }
        self.schedule
            .plant_messages(&mut self.sensors, &self.plant, self.tick, self.sub, &mut self.msgs);
        if self.sub == 0 {
            // The plant's truth lacks what only the sensors know: the fix's bias of this tick
            // and the camera's false detections delivered up to it.
            self.truth.nav_fix_bias_ne_m = self.sensors.fix_bias_ne_m();
            self.truth.target_camera_false_detections = self.sensors.target_camera_false_detections();
            self.truth.target_in_view = self.sensors.target_in_view(&self.plant);
            self.truth.target_camera_last_false_seq = self.sensors.target_camera_last_false_seq();
        }
        for m in &self.msgs {
            self.recorder.bus(m);
            self.fold.bus(m);
        }
        &self.msgs
    }

    /// [`PlantSide::outgoing_messages`] as frames, into `bytes` (cleared first; the
    /// lockstep hands the same buffers back and forth, so a tick allocates nothing).
    pub(super) fn outgoing(&mut self, bytes: &mut Vec<u8>) -> Result<(), RunError> {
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
    pub(super) fn incoming(&mut self, reply: &[u8]) -> Result<bool, RunError> {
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
    pub(super) fn incoming_messages(&mut self, reply: &[BusMessage]) -> Result<bool, RunError> {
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
    pub(super) fn abort(mut self) {
        let _ = self.recorder.flush();
    }

    pub(super) fn finish(mut self) -> PlantEnd {
        let end = EndRecord {
            final_truth: Truth {
                nav_fix_bias_ne_m: self.sensors.fix_bias_ne_m(),
                target_camera_false_detections: self.sensors.target_camera_false_detections(),
                target_in_view: self.sensors.target_in_view(&self.plant),
                target_camera_last_false_seq: self.sensors.target_camera_last_false_seq(),
                ..self.plant.truth()
            },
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

pub(super) fn plant_thread(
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
