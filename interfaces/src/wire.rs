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

use crate::{
    ActuatorCommand, AirData, AtmosphereTelemetry, AttitudeSample, BusMessage, FswMode, FswTelemetry, GyroSample,
    Header, MotorTelemetry, NavFix, NavTelemetry, PayloadTorqueCommand, TickSync, WheelTelemetry,
};

// ---------------------------------------------------------------------------------------
// Size bound
// ---------------------------------------------------------------------------------------
//
// postcard encodes: u32 as a varint (at most 5 bytes), u64 as a varint (at most 10),
// f32/f64 as 4/8 raw little-endian bytes, bool as 1 byte, fixed-size arrays as their
// elements with no length prefix, structs as their fields in order, and an enum variant
// as a varint of its index (1 byte while an enum has fewer than 128 variants) followed by
// its payload. The per-type maxima below follow the field lists of the message structs;
// `wire_size_tripwire` makes the build fail when a field is added, removed or retyped so
// this table cannot silently go stale, and `tests/wire.rs` encodes worst-case messages
// and checks they hit these numbers exactly.

const VARINT_U32: usize = 5;
const VARINT_U64: usize = 10;
const F32: usize = 4;
const F64: usize = 8;
const BOOL: usize = 1;
/// Enum discriminant (varint of the variant index; 1 byte for fewer than 128 variants).
const TAG: usize = 1;

const HEADER: usize = VARINT_U32 + VARINT_U64;
const GYRO: usize = HEADER + 3 * F32 + BOOL;
const ATTITUDE: usize = HEADER + 4 * 3 * F32 + BOOL;
const NAV_FIX: usize = HEADER + 3 * F32 + 3 * F32 + 2 * F64 + 2 * F32 + BOOL;
const AIR_DATA: usize = HEADER + 5 * F32 + BOOL;
const MOTOR: usize = HEADER + 3 * 2 * F32 + BOOL;
const TICK: usize = HEADER + VARINT_U64;
const ACTUATOR: usize = HEADER + 2 * F32 + 2 * F32 + BOOL;
const TELEMETRY: usize = HEADER + TAG + 3 * F32 + 3 * F32 + 3 * F32 + 3 * F32 + BOOL + 2 * F32 + 3 * VARINT_U32;
const WHEELS: usize = HEADER + 3 * F32 + BOOL;
const PAYLOAD_TORQUE: usize = HEADER + 3 * F32 + BOOL + BOOL;
const NAV: usize = HEADER + 21 * F32 + F32 + 3 * 3 * F32 + BOOL + F32 + VARINT_U32;
const ATMOSPHERE: usize = HEADER + 3 * F32 + 3 * F32 + F32 + 4 * F32 + 4 * VARINT_U32 + 2 * F32;

const fn max_of(sizes: &[usize]) -> usize {
    let mut max = 0;
    let mut i = 0;
    while i < sizes.len() {
        if sizes[i] > max {
            max = sizes[i];
        }
        i += 1;
    }
    max
}

/// Largest postcard encoding of a [`BusMessage`] (worst case: every varint at its
/// longest), in bytes.
pub const MAX_MESSAGE_LEN: usize = TAG
    + max_of(&[
        GYRO,
        ATTITUDE,
        NAV_FIX,
        AIR_DATA,
        MOTOR,
        WHEELS,
        TICK,
        ACTUATOR,
        TELEMETRY,
        PAYLOAD_TORQUE,
        NAV,
        ATMOSPHERE,
    ]);

/// Length of the CRC-32 appended to the postcard body, in bytes.
pub const CRC_LEN: usize = 4;

/// Largest decoded frame body: postcard bytes plus CRC.
const MAX_BODY_LEN: usize = MAX_MESSAGE_LEN + CRC_LEN;

/// Worst-case COBS output length for `n` input bytes (one code byte per started block of
/// 254 bytes, as this module's encoder produces).
const fn cobs_max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// Largest encoded frame, delimiter included, in bytes: COBS of the largest body
/// ([`MAX_MESSAGE_LEN`] + [`CRC_LEN`]) plus the `0x00` delimiter. A buffer of this size
/// always suffices for [`encode`].
pub const MAX_FRAME_LEN: usize = cobs_max_encoded_len(MAX_BODY_LEN) + 1;

/// Bytes a frame adds to the postcard body when the body is at most 250 bytes long (true
/// of every [`BusMessage`]): CRC, one COBS code byte and the delimiter.
pub const FRAME_OVERHEAD: usize = CRC_LEN + 1 + 1;

const _: () = {
    assert!(MAX_MESSAGE_LEN == 150);
    assert!(MAX_FRAME_LEN == MAX_MESSAGE_LEN + FRAME_OVERHEAD);
    // One COBS block holds the whole body, so every frame has exactly FRAME_OVERHEAD.
    assert!(MAX_BODY_LEN <= 254);
};

/// Compile-time tripwire for the size table above: fails to build when a message gains,
/// loses or retypes a field, or `BusMessage` gains a variant. If it fires, update the
/// table (and `SCHEMA_VERSION`), then this function.
#[allow(dead_code)]
fn wire_size_tripwire(msg: &BusMessage) {
    fn header(h: &Header) {
        let Header { seq, time_us } = h;
        let _: (&u32, &u64) = (seq, time_us);
    }
    match msg {
        BusMessage::Gyro(GyroSample {
            header: h,
            omega_payload_body_radps,
            valid,
        }) => {
            header(h);
            let _: (&[f32; 3], &bool) = (omega_payload_body_radps, valid);
        }
        BusMessage::Attitude(AttitudeSample {
            header: h,
            euler_canopy_rad,
            omega_canopy_body_radps,
            euler_payload_rad,
            omega_payload_body_radps,
            valid,
        }) => {
            header(h);
            let _: (&[f32; 3], &[f32; 3], &[f32; 3], &[f32; 3], &bool) = (
                euler_canopy_rad,
                omega_canopy_body_radps,
                euler_payload_rad,
                omega_payload_body_radps,
                valid,
            );
        }
        BusMessage::NavFix(NavFix {
            header: h,
            position_ned_m,
            velocity_ned_mps,
            latitude_rad,
            longitude_rad,
            position_sigma_m,
            velocity_sigma_mps,
            valid,
        }) => {
            header(h);
            let _: (&[f32; 3], &[f32; 3], &f64, &f64, &f32, &f32, &bool) = (
                position_ned_m,
                velocity_ned_mps,
                latitude_rad,
                longitude_rad,
                position_sigma_m,
                velocity_sigma_mps,
                valid,
            );
        }
        BusMessage::AirData(AirData {
            header: h,
            airspeed_mps,
            flight_path_angle_rad,
            heading_angle_rad,
            angle_of_attack_rad,
            sideslip_rad,
            valid,
        }) => {
            header(h);
            let _: (&f32, &f32, &f32, &f32, &f32, &bool) = (
                airspeed_mps,
                flight_path_angle_rad,
                heading_angle_rad,
                angle_of_attack_rad,
                sideslip_rad,
                valid,
            );
        }
        BusMessage::Motor(MotorTelemetry {
            header: h,
            pulley_angle_rad,
            pulley_rate_radps,
            motor_current_a,
            valid,
        }) => {
            header(h);
            let _: (&[f32; 2], &[f32; 2], &[f32; 2], &bool) =
                (pulley_angle_rad, pulley_rate_radps, motor_current_a, valid);
        }
        BusMessage::Tick(TickSync { header: h, tick }) => {
            header(h);
            let _: &u64 = tick;
        }
        BusMessage::Actuator(ActuatorCommand {
            header: h,
            motor_voltage_v,
            delta_a_m,
            delta_s_m,
            valid,
        }) => {
            header(h);
            let _: (&[f32; 2], &f32, &f32, &bool) = (motor_voltage_v, delta_a_m, delta_s_m, valid);
        }
        BusMessage::Telemetry(FswTelemetry {
            header: h,
            mode,
            position_ned_m,
            velocity_ned_mps,
            heading_rad,
            airspeed_mps,
            delta_a_cmd_m,
            delta_a_desired_m,
            heading_cmd_rad,
            yaw_rate_cmd_radps,
            saturated,
            line_deflection_desired_m,
            messages_accepted,
            messages_rejected,
            nav_fix_stale_ticks,
        }) => {
            header(h);
            // FswMode stays 1 byte while it has fewer than 128 (unit) variants.
            let _: (&FswMode, &[f32; 3], &[f32; 3], &f32, &f32, &f32) = (
                mode,
                position_ned_m,
                velocity_ned_mps,
                heading_rad,
                airspeed_mps,
                delta_a_cmd_m,
            );
            let _: (&f32, &f32, &f32, &bool) = (delta_a_desired_m, heading_cmd_rad, yaw_rate_cmd_radps, saturated);
            let _: &[f32; 2] = line_deflection_desired_m;
            let _: (&u32, &u32, &u32) = (messages_accepted, messages_rejected, nav_fix_stale_ticks);
        }
        BusMessage::Wheels(WheelTelemetry {
            header: h,
            wheel_momentum_nms,
            valid,
        }) => {
            header(h);
            let _: (&[f32; 3], &bool) = (wheel_momentum_nms, valid);
        }
        BusMessage::PayloadTorque(PayloadTorqueCommand {
            header: h,
            torque_payload_body_nm,
            saturated,
            valid,
        }) => {
            header(h);
            let _: (&[f32; 3], &bool, &bool) = (torque_payload_body_nm, saturated, valid);
        }
        BusMessage::Nav(NavTelemetry {
            header: h,
            position_velocity_covariance,
            heading_sigma_rad,
            euler_payload_est_rad,
            omega_payload_filtered_radps,
            gyro_bias_est_radps,
            filtering,
            fix_nis,
            samples_rejected,
        }) => {
            header(h);
            let _: (&[f32; 21], &f32) = (position_velocity_covariance, heading_sigma_rad);
            let _: (&[f32; 3], &[f32; 3], &[f32; 3], &bool) = (
                euler_payload_est_rad,
                omega_payload_filtered_radps,
                gyro_bias_est_radps,
                filtering,
            );
            let _: (&f32, &u32) = (fix_nis, samples_rejected);
        }
        BusMessage::Atmosphere(AtmosphereTelemetry {
            header: h,
            wind_raw_ned_mps,
            wind_filtered_ned_mps,
            wind_predicted_error_mps,
            wind_profile_fit,
            wind_profile_updates,
            wind_profile_failed_fits,
            wind_profile_samples_rejected,
            wind_samples_rejected,
            density_est_kg_m3,
            density_sigma_kg_m3,
        }) => {
            header(h);
            let _: (&u32, &u32, &u32) = (
                wind_profile_failed_fits,
                wind_profile_samples_rejected,
                wind_samples_rejected,
            );
            let _: (&[f32; 3], &[f32; 3], &f32, &[f32; 4], &u32, &f32, &f32) = (
                wind_raw_ned_mps,
                wind_filtered_ned_mps,
                wind_predicted_error_mps,
                wind_profile_fit,
                wind_profile_updates,
                density_est_kg_m3,
                density_sigma_kg_m3,
            );
        }
    }
}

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
