//! Wire format: postcard body, CRC-32 (IEEE, little-endian) over the body, COBS-encoded,
//! terminated by one `0x00` delimiter.
//!
//! TODO(helper): implement.

use crate::BusMessage;

/// Largest encoded frame, delimiter included.
pub const MAX_FRAME_LEN: usize = 256;

/// Why a frame could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EncodeError {
    /// The output buffer is too small for the frame.
    BufferTooSmall,
}

/// Why a byte string is not a valid frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecodeError {
    /// No bytes (or only the delimiter).
    Empty,
    /// Longer than [`MAX_FRAME_LEN`].
    TooLong,
    /// COBS decoding failed (a zero byte inside, or a bad code byte).
    Cobs,
    /// Decoded body shorter than the 4-byte CRC.
    TooShort,
    /// CRC-32 mismatch.
    Crc {
        /// CRC carried by the frame.
        received: u32,
        /// CRC computed over the body.
        computed: u32,
    },
    /// The body is not a valid postcard `BusMessage`.
    Postcard,
    /// Bytes left over after the message.
    TrailingBytes,
}

/// Encode `msg` into `buf`; returns the frame (delimiter included).
pub fn encode<'a>(msg: &BusMessage, buf: &'a mut [u8]) -> Result<&'a mut [u8], EncodeError> {
    let _ = (msg, buf);
    Err(EncodeError::BufferTooSmall)
}

/// Decode one frame (with or without its trailing delimiter).
pub fn decode(frame: &[u8]) -> Result<BusMessage, DecodeError> {
    let _ = frame;
    Err(DecodeError::Empty)
}
