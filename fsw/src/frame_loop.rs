//! The flight software's side of the bus, written once for every runner: frames in,
//! one [`Fsw::step`] per tick boundary, the tick's messages out.
//!
//! The SIL's fsw thread (`sil::run`) and the Cortex-M4F firmware (`fsw/firmware`) both
//! drive a [`FrameLoop`]: the same splitting, decoding, counting of rejected frames,
//! assembling and stepping, in the same order, so that PIL ≡ SIL holds by construction.
//! What differs between them is only where the reply goes, given by a [`ReplySink`]:
//! the SIL appends the encoded frames to a buffer, the firmware encodes them into its
//! transmit buffer and writes the tick's reply to the host (with the step markers its
//! instruction counter looks for).
//!
//! A frame that is damaged (bad COBS, CRC or length) or that does not decode is counted
//! in the inputs' `messages_rejected` ([`InputAssembler::reject_frame`]) and in
//! [`FrameLoop::frames_rejected`], and skipped; the stream goes on with the next frame.

use interfaces::wire::{self, FrameSplitter};
use interfaces::BusMessage;

use crate::{Fsw, FswInputs, InputAssembler};

/// Where a tick's reply goes.
pub trait ReplySink {
    /// Why the reply could not be taken (the runner ends on it).
    type Error;

    /// Called with a tick's inputs right before [`Fsw::step`]; `ticks_before` is the
    /// number of ticks stepped before this one. Default: nothing.
    fn before_step(&mut self, _inputs: &FswInputs, _ticks_before: u64) {}

    /// Called right after [`Fsw::step`]. Default: nothing.
    fn after_step(&mut self) {}

    /// One message of the tick's reply, in bus order ([`crate::FswOutputs::bus_messages`]).
    fn message(&mut self, msg: &BusMessage) -> Result<(), Self::Error>;

    /// The tick's reply is complete. Default: nothing.
    fn end_of_reply(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// Frames to fsw steps: the frame splitter and the input assembler, with counts.
#[derive(Debug, Clone, Default)]
pub struct FrameLoop {
    splitter: FrameSplitter,
    assembler: InputAssembler,
    ticks: u64,
    frames_rejected: u64,
}

impl FrameLoop {
    /// Nothing received yet.
    #[must_use]
    pub fn new() -> Self {
        Self {
            splitter: FrameSplitter::new(),
            assembler: InputAssembler::new(),
            ticks: 0,
            frames_rejected: 0,
        }
    }

    /// Ticks stepped so far.
    #[must_use]
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Frames rejected so far (damaged, or not a message).
    #[must_use]
    pub fn frames_rejected(&self) -> u64 {
        self.frames_rejected
    }

    /// Take bytes of the plant's frame stream (any part of it: a frame may span calls),
    /// step `fsw` at every tick boundary and hand each tick's reply to `sink`. Stops at
    /// the first error of the sink.
    pub fn push_bytes<S: ReplySink>(&mut self, fsw: &mut Fsw, bytes: &[u8], sink: &mut S) -> Result<(), S::Error> {
        let mut frames = self.splitter.push(bytes);
        while let Some(item) = frames.next_frame() {
            match item.and_then(wire::decode) {
                Ok(msg) => {
                    // The splitter is borrowed by `frames`: step through the fields.
                    Self::take(&mut self.assembler, &mut self.ticks, fsw, &msg, sink)?;
                }
                Err(_) => {
                    self.assembler.reject_frame();
                    self.frames_rejected += 1;
                }
            }
        }
        Ok(())
    }

    /// Take one decoded message of the plant (the wire skipped: it round-trips every
    /// message exactly); at a tick boundary step `fsw` and hand the reply to `sink`.
    pub fn push_message<S: ReplySink>(
        &mut self,
        fsw: &mut Fsw,
        msg: &BusMessage,
        sink: &mut S,
    ) -> Result<(), S::Error> {
        Self::take(&mut self.assembler, &mut self.ticks, fsw, msg, sink)
    }

    #[inline(always)]
    fn take<S: ReplySink>(
        assembler: &mut InputAssembler,
        ticks: &mut u64,
        fsw: &mut Fsw,
        msg: &BusMessage,
        sink: &mut S,
    ) -> Result<(), S::Error> {
        let Some(inputs) = assembler.push(msg) else {
            return Ok(());
        };
        sink.before_step(&inputs, *ticks);
        let out = fsw.step(&inputs);
        sink.after_step();
        *ticks += 1;
        for m in out.bus_messages().iter().flatten() {
            sink.message(m)?;
        }
        sink.end_of_reply()
    }
}
