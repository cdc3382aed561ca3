//! Faults of the sensors: each sample of a failing sensor is lost, frozen, offset, made
//! noisier, replaced by garbage or held back, as its `[[fault]]` tables say, after the
//! sensor has made it ([`crate::Sensors`] calls [`SensorFaults::apply`]).

use std::collections::VecDeque;

use interfaces::rates::FSW_DT_US;
use interfaces::{BusMessage, Header};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{FaultComponent, FaultKind, FaultSpec};
use crate::params::SensorParams;

/// The kind of quantity a sample carries, for the noise a `noise` fault scales and the
/// full scale a `garbage` fault draws over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    /// \[m\] navigation-fix position.
    Position,
    /// \[m/s\] navigation-fix velocity.
    Velocity,
    /// \[rad\] attitude-sensor Euler angle.
    Angle,
    /// \[rad/s\] attitude-sensor body rate.
    Rate,
    /// \[rad/s\] payload gyro rate.
    GyroRate,
    /// \[m/s\] airspeed.
    Airspeed,
    /// \[rad\] air-data angle (γ, χ, α, β).
    AirAngle,
    /// \[px\] image column.
    PixelU,
    /// \[px\] image row.
    PixelV,
}

const QUANTITIES: usize = 9;

impl Quantity {
    const fn index(self) -> usize {
        self as usize
    }
}

/// The sensor a message comes from, when it is one a fault can hit.
fn component_of(msg: &BusMessage) -> Option<FaultComponent> {
    match msg {
        BusMessage::NavFix(_) => Some(FaultComponent::NavFix),
        BusMessage::AirData(_) => Some(FaultComponent::AirData),
        BusMessage::Gyro(_) => Some(FaultComponent::Gyro),
        BusMessage::Attitude(_) => Some(FaultComponent::Attitude),
        BusMessage::TargetObservation(_) => Some(FaultComponent::Camera),
        _ => None,
    }
}

/// Index of a sensor component in [`SensorFaults::last`].
fn slot(c: FaultComponent) -> usize {
    match c {
        FaultComponent::NavFix => 0,
        FaultComponent::AirData => 1,
        FaultComponent::Gyro => 2,
        FaultComponent::Attitude => 3,
        _ => 4,
    }
}

/// The message's header.
fn header_of(msg: &BusMessage) -> Option<Header> {
    match msg {
        BusMessage::NavFix(m) => Some(m.header),
        BusMessage::AirData(m) => Some(m.header),
        BusMessage::Gyro(m) => Some(m.header),
        BusMessage::Attitude(m) => Some(m.header),
        BusMessage::TargetObservation(m) => Some(m.header),
        _ => None,
    }
}

/// `src` with the header `header` (a stuck sensor keeps counting and time-stamping).
fn with_header(src: &BusMessage, header: Header) -> BusMessage {
    let mut m = *src;
    match &mut m {
        BusMessage::NavFix(x) => x.header = header,
        BusMessage::AirData(x) => x.header = header,
        BusMessage::Gyro(x) => x.header = header,
        BusMessage::Attitude(x) => x.header = header,
        BusMessage::TargetObservation(x) => x.header = header,
        _ => {}
    }
    m
}

/// Call `f` on every measured quantity of `msg` (a navigation fix's latitude and
/// longitude follow its position: the caller moves them).
fn for_each_quantity(msg: &mut BusMessage, mut f: impl FnMut(Quantity, &mut f32)) {
    match msg {
        BusMessage::NavFix(m) => {
            m.position_ned_m.iter_mut().for_each(|x| f(Quantity::Position, x));
            m.velocity_ned_mps.iter_mut().for_each(|x| f(Quantity::Velocity, x));
        }
        BusMessage::AirData(m) => {
            f(Quantity::Airspeed, &mut m.airspeed_mps);
            f(Quantity::AirAngle, &mut m.flight_path_angle_rad);
            f(Quantity::AirAngle, &mut m.heading_angle_rad);
            f(Quantity::AirAngle, &mut m.angle_of_attack_rad);
            f(Quantity::AirAngle, &mut m.sideslip_rad);
        }
        BusMessage::Gyro(m) => m
            .omega_payload_body_radps
            .iter_mut()
            .for_each(|x| f(Quantity::GyroRate, x)),
        BusMessage::Attitude(m) => {
            m.euler_canopy_rad.iter_mut().for_each(|x| f(Quantity::Angle, x));
            m.omega_canopy_body_radps.iter_mut().for_each(|x| f(Quantity::Rate, x));
            m.euler_payload_rad.iter_mut().for_each(|x| f(Quantity::Angle, x));
            m.omega_payload_body_radps.iter_mut().for_each(|x| f(Quantity::Rate, x));
        }
        BusMessage::TargetObservation(m) => {
            let n = usize::from(m.detection_count).min(m.detections.len());
            for d in &mut m.detections[..n] {
                f(Quantity::PixelU, &mut d.u_px);
                f(Quantity::PixelV, &mut d.v_px);
            }
        }
        _ => {}
    }
}

/// Applies the sensor faults of a scenario to the samples the sensors make.
#[derive(Debug, Clone)]
pub struct SensorFaults {
    /// The sensor faults, with their index in the scenario's `[[fault]]` array.
    faults: Vec<(usize, FaultSpec)>,
    rng: ChaCha8Rng,
    /// 1-σ noise of each [`Quantity`] (what a `noise` fault multiplies).
    sigma: [f64; QUANTITIES],
    /// (low, high) full scale of each [`Quantity`] (what `garbage` draws over).
    full_scale: [(f64, f64); QUANTITIES],
    /// \[m\] planet radius (a fix's latitude/longitude follow its position).
    planet_radius_m: f64,
    /// Per sensor: its last sample before a `stuck` fault (what the fault repeats).
    last: [Option<BusMessage>; 5],
    /// Samples held back by `delayed` faults: (delivery time \[µs\], sample), in order.
    delayed: VecDeque<(u64, BusMessage)>,
    /// Scratch: this call's samples.
    scratch: Vec<BusMessage>,
    /// Samples lost (`off`, `intermittent`) since the start.
    pub samples_lost: u64,
    /// Samples altered (`stuck`, `bias`, `noise`, `garbage`) since the start.
    pub samples_altered: u64,
    /// Samples delayed since the start.
    pub samples_delayed: u64,
}

impl SensorFaults {
    /// The sensor faults among `faults` (`None` when there is none), with the noise of
    /// `params` (the gyro's at `gyro_period_s`; zero with perfect sensors) and the
    /// camera's pixel noise and image; `rng` is the faults' own stream.
    #[must_use]
    pub fn new(
        faults: &[FaultSpec],
        params: &SensorParams,
        gyro_period_s: f64,
        planet_radius_m: f64,
        rng: ChaCha8Rng,
    ) -> Option<Self> {
        let faults: Vec<_> = faults
            .iter()
            .enumerate()
            .filter(|(_, f)| f.component.is_sensor())
            .map(|(i, f)| (i, f.clone()))
            .collect();
        if faults.is_empty() {
            return None;
        }
        let mut s = Self {
            faults,
            rng,
            sigma: [0.0; QUANTITIES],
            full_scale: [(0.0, 0.0); QUANTITIES],
            planet_radius_m,
            last: [None; 5],
            delayed: VecDeque::new(),
            scratch: Vec::new(),
            samples_lost: 0,
            samples_altered: 0,
            samples_delayed: 0,
        };
        s.set_noise(params, gyro_period_s);
        let pi = core::f64::consts::PI;
        for (q, range) in [
            (Quantity::Position, (-1e5, 1e5)),
            (Quantity::Velocity, (-200.0, 200.0)),
            (Quantity::Angle, (-pi, pi)),
            (Quantity::Rate, (-2.0, 2.0)),
            (Quantity::GyroRate, (-2.0, 2.0)),
            (Quantity::Airspeed, (0.0, 50.0)),
            (Quantity::AirAngle, (-pi, pi)),
            (Quantity::PixelU, (0.0, 1024.0)),
            (Quantity::PixelV, (0.0, 1024.0)),
        ] {
            s.full_scale[q.index()] = range;
        }
        Some(s)
    }

    /// The noise a `noise` fault multiplies: the sensors' (Table 13.1; the gyro's white
    /// noise of eq. 12.23–12.24 at its sample period), zero with perfect sensors.
    pub fn set_noise(&mut self, params: &SensorParams, gyro_period_s: f64) {
        if params.perfect_sensors {
            self.sigma = [0.0; QUANTITIES];
            return;
        }
        let dt = gyro_period_s;
        let gyro = (params.gyro_sigma_v.powi(2) / dt + params.gyro_sigma_u.powi(2) * dt / 12.0).sqrt();
        self.sigma[Quantity::Position.index()] = params.nav_position_sigma_m;
        self.sigma[Quantity::Velocity.index()] = params.nav_velocity_sigma_mps;
        self.sigma[Quantity::Angle.index()] = params.attitude_sigma_deg.to_radians();
        self.sigma[Quantity::Rate.index()] = params.rate_sigma_dps.to_radians();
        self.sigma[Quantity::GyroRate.index()] = gyro;
        self.sigma[Quantity::Airspeed.index()] = params.airspeed_sigma_mps;
        self.sigma[Quantity::AirAngle.index()] = params.air_angle_sigma_deg.to_radians();
    }

    /// The camera's pixel noise and image size (its `garbage` full scale).
    pub fn set_camera(&mut self, pixel_sigma_px: f64, width_px: u32, height_px: u32, perfect: bool) {
        let s = if perfect { 0.0 } else { pixel_sigma_px };
        self.sigma[Quantity::PixelU.index()] = s;
        self.sigma[Quantity::PixelV.index()] = s;
        self.full_scale[Quantity::PixelU.index()] = (0.0, f64::from(width_px));
        self.full_scale[Quantity::PixelV.index()] = (0.0, f64::from(height_px));
    }

    /// Apply the faults active at `time_us` to the samples `out[from..]` (in place: lost
    /// ones removed, delayed ones held back), after first delivering the held-back samples
    /// due by `time_us`. `main_tick` is false on an attitude sub-tick, where only gyro
    /// samples are delivered.
    pub fn apply(&mut self, time_us: u64, out: &mut Vec<BusMessage>, from: usize, main_tick: bool) {
        let time_s = time_us as f64 * 1e-6;
        let mut scratch = core::mem::take(&mut self.scratch);
        scratch.clear();
        scratch.extend(out.drain(from..));
        // Held-back samples first, in the order they were made (a FIFO link).
        let mut kept = VecDeque::with_capacity(0);
        while let Some((due, m)) = self.delayed.pop_front() {
            let gyro = matches!(m, BusMessage::Gyro(_));
            if due <= time_us && (main_tick || gyro) {
                out.push(m);
            } else {
                kept.push_back((due, m));
            }
        }
        self.delayed = kept;
        for mut m in scratch.drain(..) {
            let Some(component) = component_of(&m) else {
                out.push(m);
                continue;
            };
            let active = |f: &FaultSpec| f.component == component && f.active_at(time_s);
            let stuck = self.faults.iter().any(|(_, f)| active(f) && f.kind == FaultKind::Stuck);
            let slot = slot(component);
            if !stuck || self.last[slot].is_none() {
                self.last[slot] = Some(m);
            }
            let position_before = match &m {
                BusMessage::NavFix(x) => Some(x.position_ned_m),
                _ => None,
            };
            let (mut keep, mut delay_ticks, mut altered) = (true, 0u32, false);
            for (_, f) in self.faults.iter().filter(|(_, f)| active(f)) {
                match f.kind {
                    FaultKind::Off => keep = false,
                    FaultKind::Intermittent => {
                        let u: f64 = self.rng.random();
                        if u < f.probability.unwrap_or(0.0) {
                            keep = false;
                        }
                    }
                    FaultKind::Stuck => {
                        if let (Some(last), Some(h)) = (self.last[slot], header_of(&m)) {
                            m = with_header(&last, h);
                            altered = true;
                        }
                    }
                    FaultKind::Bias => {
                        let b = f.value.unwrap_or(0.0);
                        for_each_quantity(&mut m, |_, v| *v = (f64::from(*v) + b) as f32);
                        altered = true;
                    }
                    FaultKind::Noise => {
                        let k = f.factor.unwrap_or(1.0);
                        let gain = (k * k - 1.0).max(0.0).sqrt();
                        let (sigma, rng) = (&self.sigma, &mut self.rng);
                        for_each_quantity(&mut m, |q, v| {
                            let n: f64 = rng.sample(StandardNormal);
                            *v = (f64::from(*v) + gain * sigma[q.index()] * n) as f32;
                        });
                        altered = true;
                    }
                    FaultKind::Garbage => {
                        let (scale, rng) = (&self.full_scale, &mut self.rng);
                        for_each_quantity(&mut m, |q, v| {
                            let (lo, hi) = scale[q.index()];
                            let u: f64 = rng.random();
                            *v = if rng.random::<f64>() < 0.05 {
                                f32::NAN
                            } else {
                                (lo + (hi - lo) * u) as f32
                            };
                        });
                        altered = true;
                    }
                    FaultKind::Delayed => delay_ticks = delay_ticks.max(f.ticks.unwrap_or(0)),
                    _ => {}
                }
            }
            // A fix's latitude and longitude move with its position.
            if let (Some(before), BusMessage::NavFix(x)) = (position_before, &mut m) {
                let dn = f64::from(x.position_ned_m[0]) - f64::from(before[0]);
                let de = f64::from(x.position_ned_m[1]) - f64::from(before[1]);
                let r = self.planet_radius_m;
                x.latitude_rad += dn / r;
                x.longitude_rad += de / (r * x.latitude_rad.cos());
            }
            if !keep {
                self.samples_lost += 1;
                continue;
            }
            if altered {
                self.samples_altered += 1;
            }
            if delay_ticks > 0 {
                self.samples_delayed += 1;
                self.delayed
                    .push_back((time_us + u64::from(delay_ticks) * FSW_DT_US, m));
                continue;
            }
            out.push(m);
        }
        self.scratch = scratch;
    }
}
