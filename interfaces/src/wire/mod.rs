//! Wire format: postcard body, CRC-32 over the body, COBS-encoded, terminated by one
//! `0x00` delimiter.
//!
//! ```text
//! frame = COBS( postcard(BusMessage) ++ crc32_le(postcard(BusMessage)) ) ++ [0x00]
//! ```
//!
//! - Body: the [`BusMessage`] serialized with postcard (at most [`MAX_MESSAGE_LEN`] bytes).
//! - CRC: CRC-32/ISO-HDLC (the "IEEE" CRC-32 of zlib/Ethernet: poly `0x04C11DB7`,
//!   reflected, init and xor-out `0xFFFFFFFF`) of the postcard bytes, appended
//!   little-endian ([`CRC_LEN`] bytes).
//! - COBS (consistent overhead byte stuffing) removes every `0x00` from body ++ CRC, so
//!   the single `0x00` delimiter marks the end of the frame unambiguously and a receiver
//!   can resynchronise at the next `0x00` after any corruption.
//!
//! Overhead per message: 4 (CRC) + 1 (COBS, bodies up to 254 bytes) + 1 (delimiter)
//! = [`FRAME_OVERHEAD`] bytes. No frame is longer than [`MAX_FRAME_LEN`].
//!
//! Everything here is `no_std` and allocation-free: [`encode`] writes into a caller
//! buffer, [`decode`] uses a stack buffer of [`MAX_FRAME_LEN`] bytes, and
//! [`FrameSplitter`] cuts a byte stream into frames with a fixed internal buffer.
//! Decoding never panics, whatever the input.

use core::fmt;

use crc::{Crc, CRC_32_ISO_HDLC};

use crate::BusMessage;

mod size;
mod splitter;

use size::MAX_BODY_LEN;
pub use size::{CRC_LEN, FRAME_OVERHEAD, MAX_FRAME_LEN, MAX_MESSAGE_LEN};
pub use splitter::{FrameSplitter, Frames};

// ---------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------

/// Why a frame could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EncodeError {
    /// The output buffer is too small for the frame (a buffer of [`MAX_FRAME_LEN`] bytes
    /// always suffices).
    BufferTooSmall,
    /// postcard could not serialize the message within [`MAX_MESSAGE_LEN`] bytes. Cannot
    /// happen unless the size bound in this module is out of date (a bug).
    Postcard,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncodeError::BufferTooSmall => write!(
                f,
                "output buffer too small for the frame ({MAX_FRAME_LEN} bytes always suffice)"
            ),
            EncodeError::Postcard => write!(
                f,
                "message does not serialize within {MAX_MESSAGE_LEN} bytes \
                 (wire size bound out of date)"
            ),
        }
    }
}

impl core::error::Error for EncodeError {}

/// Why a byte string is not a valid frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecodeError {
    /// No bytes (or only the delimiter).
    Empty,
    /// Longer than [`MAX_FRAME_LEN`] (delimiter included). Also reported by
    /// [`FrameSplitter`] for a run of bytes that overflows its buffer.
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

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DecodeError::Empty => f.write_str("empty frame"),
            DecodeError::TooLong => write!(f, "frame longer than {MAX_FRAME_LEN} bytes (delimiter included)"),
            DecodeError::Cobs => f.write_str(
                "invalid COBS encoding (zero byte inside the frame, or a code byte \
                 pointing past its end)",
            ),
            DecodeError::TooShort => f.write_str("frame body shorter than its 4-byte CRC-32"),
            DecodeError::Crc { received, computed } => write!(
                f,
                "CRC-32 mismatch: frame carries {received:#010x}, body hashes to {computed:#010x}"
            ),
            DecodeError::Postcard => f.write_str("frame body is not a valid postcard BusMessage"),
            DecodeError::TrailingBytes => f.write_str("frame body has bytes left over after the BusMessage"),
        }
    }
}

impl core::error::Error for DecodeError {}

// ---------------------------------------------------------------------------------------
// CRC and COBS
// ---------------------------------------------------------------------------------------

/// CRC-32/ISO-HDLC: byte-wise table (1 KiB) on targets, slicing-by-16 (16 KiB) with the
/// `fast-crc` feature; the checksum is the same.
#[cfg(not(feature = "fast-crc"))]
const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);
#[cfg(feature = "fast-crc")]
const CRC32: Crc<u32, crc::Table<16>> = Crc::<u32, crc::Table<16>>::new(&CRC_32_ISO_HDLC);

/// COBS-encodes `src` into `dst`; returns the encoded length (no delimiter written).
/// `None` if `dst` is too small.
fn cobs_encode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut code_idx = 0; // where the pending block's code byte goes
    let mut write = 1; // next data byte position
    let mut code: u8 = 1; // 1 + data bytes in the pending block
                          // Reserve the first code byte.
    dst.get(code_idx)?;
    for &byte in src {
        if byte == 0 {
            *dst.get_mut(code_idx)? = code;
            code_idx = write;
            write += 1;
            code = 1;
        } else {
            *dst.get_mut(write)? = byte;
            write += 1;
            code += 1;
            if code == 0xFF {
                *dst.get_mut(code_idx)? = code;
                code_idx = write;
                write += 1;
                code = 1;
            }
        }
    }
    *dst.get_mut(code_idx)? = code;
    Some(write)
}

/// Strictly COBS-decodes `src` (no delimiter) into `dst`; returns the decoded length.
/// `None` on a zero byte anywhere in `src`, a block running past the end of `src`, or
/// output longer than `dst`.
fn cobs_decode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    let mut read = 0;
    let mut write = 0;
    while let Some(&code) = src.get(read) {
        if code == 0 {
            return None;
        }
        read += 1;
        let end = read + usize::from(code) - 1;
        let block = src.get(read..end)?;
        for &byte in block {
            if byte == 0 {
                return None;
            }
            *dst.get_mut(write)? = byte;
            write += 1;
        }
        read = end;
        // A block shorter than 254 data bytes stands for its data followed by a zero,
        // except at the very end of the frame.
        if code != 0xFF && read < src.len() {
            *dst.get_mut(write)? = 0;
            write += 1;
        }
    }
    Some(write)
}

// ---------------------------------------------------------------------------------------
// Encode / decode
// ---------------------------------------------------------------------------------------

/// Encode `msg` into `buf`; returns the frame (delimiter included), a prefix of `buf` of
/// at most [`MAX_FRAME_LEN`] bytes.
///
/// # Errors
///
/// [`EncodeError::BufferTooSmall`] if the frame does not fit in `buf` (the contents of
/// `buf` are then unspecified). A `buf` of [`MAX_FRAME_LEN`] bytes always suffices.
pub fn encode<'a>(msg: &BusMessage, buf: &'a mut [u8]) -> Result<&'a mut [u8], EncodeError> {
    // The postcard bytes go straight into the body, followed by their CRC.
    let mut body = [0u8; MAX_BODY_LEN];
    let area = body.get_mut(..MAX_MESSAGE_LEN).ok_or(EncodeError::Postcard)?;
    let msg_len = postcard::to_slice(msg, area).map_err(|_| EncodeError::Postcard)?.len();
    frame_body(&mut body, msg_len, buf)
}

/// Frame an already postcard-encoded message (`postcard(BusMessage)`, at most
/// [`MAX_MESSAGE_LEN`] bytes) into `buf`: the frame [`encode`] gives for that message.
/// Used to rebuild the wire frames of a log, which stores the postcard bytes.
///
/// # Errors
///
/// [`EncodeError::Postcard`] if `message` is longer than [`MAX_MESSAGE_LEN`];
/// [`EncodeError::BufferTooSmall`] if the frame does not fit in `buf`.
pub fn frame_message<'a>(message: &[u8], buf: &'a mut [u8]) -> Result<&'a mut [u8], EncodeError> {
    let mut body = [0u8; MAX_BODY_LEN];
    let msg_len = message.len();
    body.get_mut(..msg_len)
        .filter(|_| msg_len <= MAX_MESSAGE_LEN)
        .ok_or(EncodeError::Postcard)?
        .copy_from_slice(message);
    frame_body(&mut body, msg_len, buf)
}

/// Append the CRC of the first `msg_len` bytes of `body` (the postcard message) and
/// COBS-frame the result into `buf`.
fn frame_body<'a>(
    body: &mut [u8; MAX_BODY_LEN],
    msg_len: usize,
    buf: &'a mut [u8],
) -> Result<&'a mut [u8], EncodeError> {
    let body_len = msg_len + CRC_LEN;
    let crc = CRC32.checksum(body.get(..msg_len).ok_or(EncodeError::Postcard)?);
    let crc_area: &mut [u8; CRC_LEN] = body
        .get_mut(msg_len..body_len)
        .and_then(|area| area.try_into().ok())
        .ok_or(EncodeError::Postcard)?;
    *crc_area = crc.to_le_bytes();
    let body = body.get(..body_len).ok_or(EncodeError::Postcard)?;

    let encoded_len = cobs_encode(body, buf).ok_or(EncodeError::BufferTooSmall)?;
    *buf.get_mut(encoded_len).ok_or(EncodeError::BufferTooSmall)? = 0;
    buf.get_mut(..=encoded_len).ok_or(EncodeError::BufferTooSmall)
}

/// Decode one frame (with or without its trailing delimiter).
///
/// Never panics: any byte string yields `Ok` or an error.
///
/// # Errors
///
/// A [`DecodeError`] saying which layer (length, COBS, CRC, postcard) rejected `frame`.
pub fn decode(frame: &[u8]) -> Result<BusMessage, DecodeError> {
    let encoded = match frame.split_last() {
        Some((0, rest)) => rest,
        _ => frame,
    };
    if encoded.is_empty() {
        return Err(DecodeError::Empty);
    }
    if encoded.len() > MAX_FRAME_LEN - 1 {
        return Err(DecodeError::TooLong);
    }

    let mut buf = [0u8; MAX_BODY_LEN];
    let body_len = cobs_decode(encoded, &mut buf).ok_or(DecodeError::Cobs)?;
    let body = buf.get(..body_len).ok_or(DecodeError::Cobs)?;
    let (payload, crc_bytes) = body.split_last_chunk::<CRC_LEN>().ok_or(DecodeError::TooShort)?;

    let received = u32::from_le_bytes(*crc_bytes);
    let computed = CRC32.checksum(payload);
    if received != computed {
        return Err(DecodeError::Crc { received, computed });
    }

    let (msg, rest) = postcard::take_from_bytes::<BusMessage>(payload).map_err(|_| DecodeError::Postcard)?;
    if !rest.is_empty() {
        return Err(DecodeError::TrailingBytes);
    }
    Ok(msg)
}

// ---------------------------------------------------------------------------------------
// Stream splitting
