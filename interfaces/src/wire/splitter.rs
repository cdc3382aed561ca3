//! Cutting a byte stream into frames at the `0x00` delimiters, with a fixed buffer.

use super::*;

// ---------------------------------------------------------------------------------------

/// Largest frame content (delimiter excluded) the splitter accepts.
const MAX_CONTENT_LEN: usize = MAX_FRAME_LEN - 1;

/// Cuts a byte stream (concatenated `0x00`-terminated frames, arriving in arbitrary
/// chunks) into frames, without allocating.
///
/// Bytes of a frame split across pushes are kept in an internal buffer of
/// [`MAX_FRAME_LEN`] bytes. A run of more than `MAX_FRAME_LEN - 1` bytes without a
/// delimiter is reported once as [`DecodeError::TooLong`] and dropped up to and
/// including the next `0x00`, where the splitter resynchronises. Empty frames (a `0x00`
/// right after another, or at the start) are skipped silently, so a sender may emit
/// extra `0x00`s to flush a receiver.
///
/// ```
/// use interfaces::wire::{encode, EncodeError, FrameSplitter, MAX_FRAME_LEN};
/// use interfaces::{BusMessage, TickSync};
///
/// let msg = BusMessage::Tick(TickSync::default());
/// let mut buf = [0u8; MAX_FRAME_LEN];
/// let frame = encode(&msg, &mut buf)?;
/// let (first, second) = frame.split_at(3);
///
/// let mut splitter = FrameSplitter::new();
/// assert_eq!(splitter.push(first).next(), None); // incomplete, buffered
/// let mut msgs = splitter.push(second);
/// assert_eq!(msgs.next(), Some(Ok(msg)));
/// assert_eq!(msgs.next(), None);
/// # Ok::<(), EncodeError>(())
/// ```
#[derive(Debug, Clone)]
pub struct FrameSplitter {
    buf: [u8; MAX_FRAME_LEN],
    len: usize,
    /// Inside an overlong run: drop bytes up to the next delimiter.
    discarding: bool,
}

impl Default for FrameSplitter {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameSplitter {
    /// An empty splitter.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            buf: [0; MAX_FRAME_LEN],
            len: 0,
            discarding: false,
        }
    }

    /// Forget any partial frame (and any overlong run being dropped).
    pub fn reset(&mut self) {
        self.len = 0;
        self.discarding = false;
    }

    /// Number of bytes of an incomplete frame held from earlier pushes.
    #[must_use]
    pub const fn buffered_len(&self) -> usize {
        self.len
    }

    /// Feed the next `data` of the stream. The returned [`Frames`] yields the frames
    /// completed by `data`, in order, as decoded messages (it is an [`Iterator`]) or as
    /// raw frames ([`Frames::next_frame`]).
    ///
    /// Iterate it to the end: bytes of `data` it has not reached when it is dropped are
    /// lost. A trailing incomplete frame is buffered when the iteration reaches it.
    pub fn push<'d>(&mut self, data: &'d [u8]) -> Frames<'_, 'd> {
        Frames {
            splitter: self,
            rest: data,
        }
    }
}

/// Frames completed by one [`FrameSplitter::push`]; see there.
///
/// As an [`Iterator`] it yields each frame decoded with [`decode`]
/// (`Result<BusMessage, DecodeError>`); [`Frames::next_frame`] yields the raw frames.
#[derive(Debug)]
#[must_use = "frames are only split (and a trailing partial frame only buffered) while iterating"]
pub struct Frames<'s, 'd> {
    splitter: &'s mut FrameSplitter,
    rest: &'d [u8],
}

impl Frames<'_, '_> {
    /// Next complete frame, without its `0x00` delimiter (feed it to [`decode`]), or
    /// `Err(DecodeError::TooLong)` for an overlong run of bytes, which is dropped. `None`
    /// once the pushed data is used up (an incomplete trailing frame is then buffered).
    pub fn next_frame(&mut self) -> Option<Result<&[u8], DecodeError>> {
        loop {
            if self.rest.is_empty() {
                return None;
            }
            let s = &mut *self.splitter;
            let Some(zero) = self.rest.iter().position(|&b| b == 0) else {
                // No delimiter: everything left belongs to an incomplete frame.
                let chunk = core::mem::take(&mut self.rest);
                if s.discarding {
                    return None;
                }
                let total = s.len + chunk.len();
                let Some(dst) = s.buf.get_mut(s.len..total).filter(|_| total <= MAX_CONTENT_LEN) else {
                    s.len = 0;
                    s.discarding = true;
                    return Some(Err(DecodeError::TooLong));
                };
                copy(dst, chunk);
                s.len = total;
                return None;
            };
            let (chunk, after) = self.rest.split_at(zero);
            self.rest = after.get(1..).unwrap_or_default();

            if s.discarding {
                // The delimiter ends the overlong run; resynchronised.
                s.discarding = false;
                s.len = 0;
                continue;
            }
            if s.len == 0 {
                // Fast path: the whole frame is inside `data`.
                if chunk.is_empty() {
                    continue;
                }
                if chunk.len() > MAX_CONTENT_LEN {
                    return Some(Err(DecodeError::TooLong));
                }
                return Some(Ok(chunk));
            }
            let start = s.len;
            let total = start + chunk.len();
            s.len = 0;
            let Some(dst) = s.buf.get_mut(start..total).filter(|_| total <= MAX_CONTENT_LEN) else {
                return Some(Err(DecodeError::TooLong));
            };
            copy(dst, chunk);
            return Some(self.splitter.buf.get(..total).ok_or(DecodeError::TooLong));
        }
    }
}

/// `dst.copy_from_slice(src)` for slices known to have the same length, without the
/// length-mismatch panic path.
fn copy(dst: &mut [u8], src: &[u8]) {
    for (d, &s) in dst.iter_mut().zip(src) {
        *d = s;
    }
}

impl Iterator for Frames<'_, '_> {
    type Item = Result<BusMessage, DecodeError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_frame().map(|frame| frame.and_then(decode))
    }
}
