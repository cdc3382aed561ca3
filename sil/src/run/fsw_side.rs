//! The flight software's side of the lockstep: the in-process fsw or the firmware under
//! QEMU, and the fsw thread.

use fsw::frame_loop::{FrameLoop, ReplySink};
use fsw::Fsw;
use interfaces::wire::{self, MAX_FRAME_LEN};
use interfaces::BusMessage;

use super::{encode_into, RunError};
use crate::handoff::{LockstepReceiver, LockstepSender};
use crate::pil::{PilEnd, PilLink};

/// The flight software's side of the lockstep: frames in, one step per tick boundary,
/// frames out, through the same [`FrameLoop`] as the firmware's (so PIL ≡ SIL by
/// construction: only where the reply goes differs).
pub(crate) struct FswSide {
    fsw: Fsw,
    frames: FrameLoop,
}

/// The reply as frames, appended to a buffer.
struct FrameReply<'a>(&'a mut Vec<u8>);

impl ReplySink for FrameReply<'_> {
    type Error = wire::EncodeError;

    fn message(&mut self, msg: &BusMessage) -> Result<(), Self::Error> {
        encode_into(msg, self.0).map(|_| ())
    }
}

/// The reply as messages (the wire skipped), appended to a list.
struct MessageReply<'a>(&'a mut Vec<BusMessage>);

impl ReplySink for MessageReply<'_> {
    type Error = core::convert::Infallible;

    fn message(&mut self, msg: &BusMessage) -> Result<(), Self::Error> {
        self.0.push(*msg);
        Ok(())
    }
}

impl FswSide {
    pub(crate) fn new(fsw: Fsw) -> Self {
        Self {
            fsw,
            frames: FrameLoop::new(),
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
    pub(super) fn handle_into(&mut self, bytes: &[u8], reply: &mut Vec<u8>) -> Result<(), RunError> {
        self.frames
            .push_bytes(&mut self.fsw, bytes, &mut FrameReply(reply))
            .map_err(RunError::Encode)
    }

    /// [`FswSide::handle`] without the wire: the plant's messages of one exchange in,
    /// the fsw's messages appended to `reply`. The wire format round-trips every message
    /// exactly, so this flies the same bits as the frames (tests/determinism.rs).
    pub(super) fn handle_messages(&mut self, msgs: &[BusMessage], reply: &mut Vec<BusMessage>) {
        let mut sink = MessageReply(reply);
        for msg in msgs {
            match self.frames.push_message(&mut self.fsw, msg, &mut sink) {
                Ok(()) => {}
                Err(never) => match never {},
            }
        }
    }
}

/// What answers the plant's frames: the fsw in this process, or the firmware under QEMU.
// One per run, moved once: the size of the in-process variant costs nothing.
#[allow(clippy::large_enum_variant)]
pub(super) enum FswEndpoint {
    InProcess(FswSide),
    Pil(Box<PilLink>),
}

impl FswEndpoint {
    /// The reply to `bytes` into `reply` (cleared first).
    pub(super) fn handle_into(&mut self, bytes: &[u8], reply: &mut Vec<u8>) -> Result<(), RunError> {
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
    pub(super) fn finish(self) -> Result<Option<PilEnd>, RunError> {
        match self {
            FswEndpoint::InProcess(_) => Ok(None),
            FswEndpoint::Pil(link) => link.finish().map(Some).map_err(RunError::Pil),
        }
    }
}

pub(super) fn fsw_thread(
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
