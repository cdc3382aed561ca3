//! The fsw's ingest under a million random and mutated frames (issue 22: "rejected and
//! missing frames counted, never acted on"): the full `landing_site_camera` flight
//! software (navigation filter, wind and density estimators, landing planner, motor loops,
//! payload attitude law, fix-bias filter) behind its [`FrameLoop`], fed plausible sensor
//! frames mixed with garbage bytes, bit-flipped frames, mutated bodies with a valid CRC,
//! wild values (NaN, ±∞, 1e30, denormals), stale, repeated and future times. No panic; every
//! command it sends is finite or marked invalid; it steps on every intact tick boundary and
//! flies on cleanly afterwards.

use fsw::frame_loop::{FrameLoop, ReplySink};
use fsw::Fsw;
use interfaces::rates::FSW_DT_US;
use interfaces::wire::{self, MAX_FRAME_LEN};
use interfaces::{AirData, AttitudeSample, BusMessage, GyroSample, Header, MotorTelemetry, NavFix, TickSync};

/// xorshift64*: the test's own deterministic generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// A wild f32: NaN, ±∞, huge, tiny, denormal, or a plain value.
    fn wild(&mut self) -> f32 {
        match self.below(8) {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => 1e30,
            4 => -1e30,
            5 => 1e-40,
            6 => f32::from_bits(self.next() as u32),
            _ => (self.unit() - 0.5) * 2e4,
        }
    }
}

/// The reply's commands, checked.
#[derive(Default)]
struct Check {
    commands: u64,
}

impl ReplySink for Check {
    type Error = String;
    fn message(&mut self, msg: &BusMessage) -> Result<(), String> {
        match msg {
            BusMessage::Actuator(c) => {
                self.commands += 1;
                let finite = c.delta_a_m.is_finite()
                    && c.delta_s_m.is_finite()
                    && c.motor_voltage_v.iter().all(|v| v.is_finite());
                if c.valid && !finite {
                    return Err(format!("non-finite valid actuator command {c:?}"));
                }
            }
            BusMessage::PayloadTorque(t) if t.valid && !t.torque_payload_body_nm.iter().all(|v| v.is_finite()) => {
                return Err(format!("non-finite valid payload torque {t:?}"));
            }
            _ => {}
        }
        Ok(())
    }
}

/// Plausible samples of tick `k` at 3 km, descending.
fn samples(k: u64) -> [BusMessage; 5] {
    let header = Header {
        seq: k as u32,
        time_us: k * FSW_DT_US,
    };
    let t = k as f32 * 0.01;
    [
        BusMessage::Gyro(GyroSample {
            header,
            omega_payload_body_radps: [0.01, -0.02, 0.005],
            valid: true,
        }),
        BusMessage::Attitude(AttitudeSample {
            header,
            euler_canopy_rad: [0.02, 0.1, 0.3],
            omega_canopy_body_radps: [0.0, 0.0, 0.01],
            euler_payload_rad: [0.01, 0.05, 0.3],
            omega_payload_body_radps: [0.0, 0.0, 0.01],
            valid: true,
        }),
        BusMessage::NavFix(NavFix {
            header,
            position_ned_m: [18_000.0 + 5.0 * t, -14_000.0, -3000.0 + 4.5 * t],
            velocity_ned_mps: [5.0, 0.0, 4.5],
            position_sigma_m: 2.0,
            velocity_sigma_mps: 0.1,
            valid: true,
            ..NavFix::default()
        }),
        BusMessage::AirData(AirData {
            header,
            airspeed_mps: 6.5,
            flight_path_angle_rad: -0.6,
            heading_angle_rad: 0.3,
            angle_of_attack_rad: 0.48,
            sideslip_rad: 0.0,
            valid: true,
        }),
        BusMessage::Motor(MotorTelemetry {
            header,
            pulley_angle_rad: [0.1, 0.2],
            pulley_rate_radps: [0.0, 0.0],
            motor_current_a: [0.1, 0.1],
            valid: true,
        }),
    ]
}

/// `msg` with wild values in its fields, a random validity and a random time.
fn wilder(msg: BusMessage, rng: &mut Rng, k: u64) -> BusMessage {
    let time_us = match rng.below(4) {
        0 => 0,
        1 => k.saturating_sub(rng.below(200)) * FSW_DT_US,
        2 => (k + rng.below(1_000_000)) * FSW_DT_US,
        _ => k * FSW_DT_US,
    };
    let header = Header {
        seq: rng.next() as u32,
        time_us,
    };
    let valid = rng.below(4) != 0;
    let mut w = |v: &mut [f32]| {
        v.iter_mut()
            .for_each(|x| *x = if rng.below(2) == 0 { rng.wild() } else { *x })
    };
    match msg {
        BusMessage::Gyro(mut m) => {
            w(&mut m.omega_payload_body_radps);
            BusMessage::Gyro(GyroSample { header, valid, ..m })
        }
        BusMessage::Attitude(mut m) => {
            w(&mut m.euler_canopy_rad);
            w(&mut m.euler_payload_rad);
            w(&mut m.omega_canopy_body_radps);
            BusMessage::Attitude(AttitudeSample { header, valid, ..m })
        }
        BusMessage::NavFix(mut m) => {
            w(&mut m.position_ned_m);
            w(&mut m.velocity_ned_mps);
            let mut s = [m.position_sigma_m];
            w(&mut s);
            BusMessage::NavFix(NavFix {
                header,
                valid,
                position_sigma_m: s[0],
                ..m
            })
        }
        BusMessage::AirData(mut m) => {
            let mut v = [m.airspeed_mps, m.angle_of_attack_rad, m.heading_angle_rad];
            w(&mut v);
            (m.airspeed_mps, m.angle_of_attack_rad, m.heading_angle_rad) = (v[0], v[1], v[2]);
            BusMessage::AirData(AirData { header, valid, ..m })
        }
        BusMessage::Motor(mut m) => {
            w(&mut m.pulley_angle_rad);
            w(&mut m.motor_current_a);
            BusMessage::Motor(MotorTelemetry { header, valid, ..m })
        }
        other => other,
    }
}

#[test]
fn a_million_random_and_mutated_frames_cause_no_panic_and_no_non_finite_command() {
    let sc = sil::scenario::load("landing_site_camera").unwrap();
    let mut fsw = Fsw::new(&sc.scenario.fsw).unwrap();
    let mut frames = FrameLoop::new();
    let mut check = Check::default();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut stream: Vec<u8> = Vec::new();
    let (mut sent, mut intact_ticks, mut k) = (0u64, 0u64, 0u64);
    while sent < 1_000_000 {
        stream.clear();
        for msg in samples(k) {
            let frame = match rng.below(10) {
                // Plausible, as sent.
                0..=4 => wire::encode(&msg, &mut buf).unwrap().to_vec(),
                // Wild values, validity and times, framed soundly.
                5 => wire::encode(&wilder(msg, &mut rng, k), &mut buf).unwrap().to_vec(),
                // Garbage bytes.
                6 => (0..1 + rng.below(90)).map(|_| rng.next() as u8).collect(),
                // A sound frame with bits flipped (the delimiter included).
                7 => {
                    let mut f = wire::encode(&msg, &mut buf).unwrap().to_vec();
                    for _ in 0..1 + rng.below(3) {
                        let i = rng.below(f.len() as u64) as usize;
                        f[i] ^= 1 << rng.below(8);
                    }
                    f
                }
                // A mutated postcard body with a valid CRC: it may decode into anything.
                8 => {
                    let mut body = postcard::to_allocvec(&msg).unwrap();
                    let i = rng.below(body.len() as u64) as usize;
                    body[i] = rng.next() as u8;
                    if rng.below(4) == 0 {
                        body.truncate(i.max(1));
                    }
                    match wire::frame_message(&body, &mut buf) {
                        Ok(f) => f.to_vec(),
                        Err(_) => vec![0],
                    }
                }
                // The same sample twice.
                _ => {
                    let f = wire::encode(&msg, &mut buf).unwrap().to_vec();
                    [f.clone(), f].concat()
                }
            };
            stream.extend_from_slice(&frame);
            sent += 1;
        }
        // The tick boundary, intact four times in five.
        let tick = BusMessage::Tick(TickSync {
            header: Header {
                seq: k as u32,
                time_us: k * FSW_DT_US,
            },
            tick: k,
        });
        let mut f = wire::encode(&tick, &mut buf).unwrap().to_vec();
        if rng.below(5) == 0 {
            let i = rng.below(f.len() as u64 - 1) as usize;
            f[i] ^= 1 << rng.below(8);
        } else {
            intact_ticks += 1;
        }
        // A frame cut short by a flipped delimiter must not swallow the tick: end the
        // stream's garbage first.
        stream.push(0);
        stream.extend_from_slice(&f);
        sent += 1;
        frames
            .push_bytes(&mut fsw, &stream, &mut check)
            .unwrap_or_else(|e| panic!("tick {k}: {e}"));
        k += 1;
    }
    assert!(
        frames.ticks() >= intact_ticks,
        "{} steps for {intact_ticks} intact ticks",
        frames.ticks()
    );
    assert!(frames.frames_rejected() > 100_000, "{}", frames.frames_rejected());
    assert_eq!(check.commands, frames.ticks());
    // Afterwards, clean ticks: the fsw flies on, its commands valid and finite.
    let before = check.commands;
    for j in 0..500 {
        stream.clear();
        for msg in samples(k + j) {
            stream.extend_from_slice(wire::encode(&msg, &mut buf).unwrap());
        }
        let tick = BusMessage::Tick(TickSync {
            header: Header {
                seq: (k + j) as u32,
                time_us: (k + j) * FSW_DT_US,
            },
            tick: k + j,
        });
        stream.extend_from_slice(wire::encode(&tick, &mut buf).unwrap());
        frames.push_bytes(&mut fsw, &stream, &mut check).unwrap();
    }
    assert_eq!(check.commands - before, 500);
}
