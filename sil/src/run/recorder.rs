//! The recorder: the plant thread batches every frame of both directions, in bus order,
//! for the recorder thread, which owns the MCAP writer.

use crossbeam_channel::{Receiver, Sender};
use interfaces::BusMessage;
use plant::faults::FaultEvent;
use plant::Truth;

use super::RunError;
use crate::fold::EndRecord;
use crate::foxglove::JsonChannels;
use crate::log::LogWriter;

/// Ticks per batch handed from the plant thread to the recorder thread.
pub(super) const RECORD_BATCH_TICKS: u64 = 50;
/// Batches queued for the recorder thread at most: the plant waits rather than run far
/// ahead of the log, so that a crash loses at most `log::CRASH_LOSS_BOUND_S` of flight
/// (queue, the batch being written and the one being filled: 6 × 0.5 s at 100 Hz, plus
/// the open chunk of `log::CHUNK_SPAN_NS`).
pub(super) const RECORD_QUEUE_BATCHES: usize = 4;

/// One recorded item.
enum Item {
    Bus(BusMessage),
    Truth(u64, Box<Truth>),
    End(u64, Box<EndRecord>),
    Fault(Box<FaultEvent>),
}

/// The items of `RECORD_BATCH_TICKS` ticks, in bus order.
#[derive(Default)]
pub(super) struct Batch {
    items: Vec<Item>,
}

/// The plant thread's side of the recorder: it sees every frame of both directions in
/// bus order and hands them, batched, to the recorder thread, which owns the MCAP
/// writer. In lockstep only one of plant and fsw computes at a time, so the recorder
/// has the other core.
pub(super) struct Recorder {
    pub(super) tx: Option<Sender<Batch>>,
    pub(super) batch: Batch,
    pub(super) bar: Option<indicatif::ProgressBar>,
}

impl Recorder {
    pub(super) fn bus(&mut self, msg: &BusMessage) {
        if self.tx.is_some() {
            self.batch.items.push(Item::Bus(*msg));
        }
    }

    pub(super) fn truth(&mut self, time_us: u64, truth: &Truth) {
        if self.tx.is_some() {
            self.batch.items.push(Item::Truth(time_us, Box::new(*truth)));
        }
    }

    pub(super) fn fault(&mut self, event: &FaultEvent) {
        if self.tx.is_some() {
            self.batch.items.push(Item::Fault(Box::new(event.clone())));
        }
    }

    pub(super) fn end(&mut self, time_us: u64, end: &EndRecord) {
        if self.tx.is_some() {
            self.batch.items.push(Item::End(time_us, Box::new(*end)));
        }
    }

    /// Hand over the current batch. `Err` when the recorder thread has stopped (its
    /// error is reported when it is joined).
    pub(super) fn flush(&mut self) -> Result<(), ()> {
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

    pub(super) fn progress(&self, truth: &Truth) {
        if let Some(b) = &self.bar {
            b.set_position(truth.time_s as u64);
            b.set_message(format!("h = {:>6.0} m", truth.altitude_m));
        }
    }
}

/// The recorder thread: writes every batch, in order, and hands the writer back; on a
/// failure, the error and the flight time of the item it failed on.
pub(super) fn recorder_thread(mut writer: LogWriter, rx: &Receiver<Batch>) -> Result<LogWriter, RunError> {
    let mut truth_seq = 0u32;
    // The /faults/injected channel, added with the first fault event (a log without
    // faults has none: its bytes are those of a build without fault injection).
    let (mut faults_channel, mut fault_seq) = (None, 0u32);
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
                Item::Fault(event) => {
                    time_us = (event.time_s * 1e6).round() as u64;
                    let w = match faults_channel {
                        Some(c) => Ok(c),
                        None => writer.add_json_channel(
                            crate::log::FAULTS_TOPIC,
                            "sil.FaultEvent",
                            &crate::foxglove::fault_event_schema(),
                        ),
                    };
                    w.and_then(|c| {
                        faults_channel = Some(c);
                        let bytes = serde_json::to_vec(event.as_ref()).map_err(|source| writer.json_error(source))?;
                        let seq = fault_seq;
                        fault_seq = fault_seq.wrapping_add(1);
                        writer.write_json_bytes(c, time_us, seq, &bytes)
                    })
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
