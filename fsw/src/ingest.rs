//! Assembling one tick's inputs from decoded bus messages.

use crate::math::all_finite;
use interfaces::{
    AirData, AttitudeSample, BusMessage, GyroSample, MotorTelemetry, NavFix, TargetObservation, TickSync,
    WheelTelemetry, MAX_LANDMARKS,
};

/// \[µs\] Oldest target observation taken, by the time of its capture before the tick it
/// arrives in (the camera's latency is at most 10 s, `[plant.target_camera] latency_s`).
pub const TARGET_OBSERVATION_MAX_AGE_US: u64 = 10_000_000;

/// \[px\] Largest pixel coordinate of a sound target observation (the largest image the
/// camera may have, 65536 pixels a side).
pub const TARGET_OBSERVATION_MAX_PIXEL: f32 = 65_536.0;

/// Message counters carried into telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IngestCounters {
    /// Messages accepted.
    pub accepted: u32,
    /// Messages rejected (invalid flag, non-finite values, out-of-order time, wrong
    /// direction) and frames that did not decode.
    pub rejected: u32,
}

/// The inputs of one fsw tick: the latest sample of each stream received during the tick
/// (`None` when none arrived), and the tick boundary.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FswInputs {
    /// Payload gyro.
    pub gyro: Option<GyroSample>,
    /// Canopy and payload attitude and rates.
    pub attitude: Option<AttitudeSample>,
    /// Navigation fix.
    pub nav_fix: Option<NavFix>,
    /// Air data.
    pub air_data: Option<AirData>,
    /// Motor telemetry.
    pub motor: Option<MotorTelemetry>,
    /// Reaction-wheel telemetry.
    pub wheels: Option<WheelTelemetry>,
    /// The payload camera's observation of the landing target (captured before this tick
    /// by the camera's latency; the fix-bias filter's input).
    pub target_observation: Option<TargetObservation>,
    /// Tick boundary (time of this step).
    pub tick: TickSync,
    /// Counters since start.
    pub counters: IngestCounters,
}

/// \[µs\] time of validity of the last accepted sample of each stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct LastTimes {
    gyro: Option<u64>,
    attitude: Option<u64>,
    nav_fix: Option<u64>,
    air_data: Option<u64>,
    motor: Option<u64>,
    wheels: Option<u64>,
    target_observation: Option<u64>,
}

/// `true` when `time_us` is newer than the stream's last accepted sample (or the first),
/// and then records it.
fn in_order(last: &mut Option<u64>, time_us: u64) -> bool {
    let newer = last.is_none_or(|t| time_us > t);
    if newer {
        *last = Some(time_us);
    }
    newer
}

/// Whether a target observation is sound: valid; at most [`MAX_LANDMARKS`] detections,
/// `in_view` exactly when there is one; the first `detection_count` entries valid, with
/// distinct landmark indices below [`MAX_LANDMARKS`] and finite pixels in
/// [0, [`TARGET_OBSERVATION_MAX_PIXEL`]], the others not; quality in [0, 1] and a finite,
/// non-negative σ.
#[must_use]
pub fn target_observation_is_sound(o: &TargetObservation) -> bool {
    let count = usize::from(o.detection_count);
    let mut seen = [false; MAX_LANDMARKS];
    let detections_ok = o.detections.iter().enumerate().all(|(i, d)| {
        if i >= count {
            return !d.valid;
        }
        let pixel_ok = |p: f32| (0.0..=TARGET_OBSERVATION_MAX_PIXEL).contains(&p);
        let fresh = match seen.get_mut(usize::from(d.landmark)) {
            Some(s) if !*s => {
                *s = true;
                true
            }
            _ => false,
        };
        d.valid && fresh && pixel_ok(d.u_px) && pixel_ok(d.v_px)
    });
    o.valid
        && count <= MAX_LANDMARKS
        && o.in_view == (count > 0)
        && detections_ok
        && (0.0..=1.0).contains(&o.quality)
        && o.pixel_sigma_px.is_finite()
        && o.pixel_sigma_px >= 0.0
}

/// Collects messages until a [`TickSync`] closes the tick.
///
/// A sample is taken when it is marked valid, every field is finite and its time of
/// validity is newer than that of the last sample taken from its stream; otherwise it is
/// rejected (counted): a repeated or out-of-order sample never reaches the filters. The
/// tick boundary itself is always taken: its time is the runner's clock.
///
/// A target observation is time-stamped at its capture, before the tick it arrives in:
/// a sound one ([`target_observation_is_sound`]) is held until the tick boundary, then
/// taken if its capture time is not after the tick, at most
/// [`TARGET_OBSERVATION_MAX_AGE_US`] before it, and newer than the last one taken;
/// otherwise rejected. A second, newer one in the same tick supersedes the held one (which
/// counts as taken, like any sample overwritten within a tick).
#[derive(Debug, Clone, Default)]
pub struct InputAssembler {
    pending: FswInputs,
    counters: IngestCounters,
    last: LastTimes,
    /// The target observation of this tick, judged at the tick boundary.
    held_observation: Option<TargetObservation>,
}

impl InputAssembler {
    /// Empty assembler.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Count a frame that could not be decoded at all.
    pub fn reject_frame(&mut self) {
        self.counters.rejected = self.counters.rejected.wrapping_add(1);
    }

    /// Take one message. Returns the completed inputs when `msg` is the tick boundary.
    pub fn push(&mut self, msg: &BusMessage) -> Option<FswInputs> {
        let ok = match msg {
            BusMessage::Gyro(m)
                if m.valid
                    && all_finite(&m.omega_payload_body_radps)
                    && in_order(&mut self.last.gyro, m.header.time_us) =>
            {
                self.pending.gyro = Some(*m);
                true
            }
            BusMessage::Attitude(m)
                if m.valid
                    && all_finite(&m.euler_canopy_rad)
                    && all_finite(&m.omega_canopy_body_radps)
                    && all_finite(&m.euler_payload_rad)
                    && all_finite(&m.omega_payload_body_radps)
                    && in_order(&mut self.last.attitude, m.header.time_us) =>
            {
                self.pending.attitude = Some(*m);
                true
            }
            BusMessage::NavFix(m)
                if m.valid
                    && all_finite(&m.position_ned_m)
                    && all_finite(&m.velocity_ned_mps)
                    && in_order(&mut self.last.nav_fix, m.header.time_us) =>
            {
                self.pending.nav_fix = Some(*m);
                true
            }
            BusMessage::AirData(m)
                if m.valid
                    && all_finite(&[
                        m.airspeed_mps,
                        m.flight_path_angle_rad,
                        m.heading_angle_rad,
                        m.angle_of_attack_rad,
                        m.sideslip_rad,
                    ])
                    && in_order(&mut self.last.air_data, m.header.time_us) =>
            {
                self.pending.air_data = Some(*m);
                true
            }
            BusMessage::Motor(m)
                if m.valid
                    && all_finite(&m.pulley_angle_rad)
                    && all_finite(&m.pulley_rate_radps)
                    && all_finite(&m.motor_current_a)
                    && in_order(&mut self.last.motor, m.header.time_us) =>
            {
                self.pending.motor = Some(*m);
                true
            }
            BusMessage::Wheels(m)
                if m.valid
                    && all_finite(&m.wheel_momentum_nms)
                    && in_order(&mut self.last.wheels, m.header.time_us) =>
            {
                self.pending.wheels = Some(*m);
                true
            }
            BusMessage::TargetObservation(m) if target_observation_is_sound(m) => match self.held_observation {
                Some(held) if m.header.time_us <= held.header.time_us => false,
                Some(_) => {
                    self.held_observation = Some(*m);
                    true
                }
                None => {
                    self.held_observation = Some(*m);
                    return None;
                }
            },
            BusMessage::Tick(t) => {
                if let Some(o) = self.held_observation.take() {
                    let (captured, now) = (o.header.time_us, t.header.time_us);
                    if captured <= now
                        && now - captured <= TARGET_OBSERVATION_MAX_AGE_US
                        && in_order(&mut self.last.target_observation, captured)
                    {
                        self.pending.target_observation = Some(o);
                        self.counters.accepted = self.counters.accepted.wrapping_add(1);
                    } else {
                        self.counters.rejected = self.counters.rejected.wrapping_add(1);
                    }
                }
                self.counters.accepted = self.counters.accepted.wrapping_add(1);
                let mut done = core::mem::take(&mut self.pending);
                done.tick = *t;
                done.counters = self.counters;
                return Some(done);
            }
            // Invalid samples, non-finite values, repeated or out-of-order times, unsound
            // target observations, and fsw → plant messages arriving at the fsw.
            _ => false,
        };
        if ok {
            self.counters.accepted = self.counters.accepted.wrapping_add(1);
        } else {
            self.counters.rejected = self.counters.rejected.wrapping_add(1);
        }
        None
    }
}
