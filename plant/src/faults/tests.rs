//! Faults: their checks, their timeline, and what each does to the sensors and actuators.

use interfaces::rates::FSW_DT_US;
use interfaces::{ActuatorCommand, BusMessage};

use super::*;
use crate::params::{InitialState, PlantParams, SensorParams, TargetCameraParams};
use crate::plant::{rng_for, RngStream};
use crate::{Plant, Sensors};

fn spec(component: FaultComponent, kind: FaultKind) -> FaultSpec {
    FaultSpec {
        component,
        kind,
        start_s: 1.0,
        duration_s: Some(2.0),
        value: None,
        factor: None,
        ticks: None,
        probability: None,
    }
}

#[test]
fn every_component_takes_only_its_kinds_and_each_kind_its_parameter() {
    let all_kinds = [
        FaultKind::Off,
        FaultKind::Stuck,
        FaultKind::Bias,
        FaultKind::Noise,
        FaultKind::Garbage,
        FaultKind::Delayed,
        FaultKind::Intermittent,
        FaultKind::Open,
        FaultKind::Weak,
        FaultKind::Slack,
        FaultKind::Drop,
        FaultKind::Duplicate,
        FaultKind::BitFlip,
        FaultKind::Reset,
    ];
    for c in FaultComponent::ALL {
        for k in all_kinds {
            let mut f = spec(c, k);
            if k == FaultKind::Reset {
                f.duration_s = None;
            }
            match k.parameter() {
                Some(FaultParameter::Value) => f.value = Some(0.5),
                Some(FaultParameter::Factor) => f.factor = Some(if k == FaultKind::Noise { 3.0 } else { 0.5 }),
                Some(FaultParameter::Ticks) => f.ticks = Some(5),
                Some(FaultParameter::Probability) => f.probability = Some(0.001),
                None => {}
            }
            let r = f.validate(3);
            assert_eq!(r.is_ok(), c.kinds().contains(&k), "{} {}: {r:?}", c.name(), k.name());
            if let Err(e) = r {
                assert_eq!((e.index, e.field), (3, "kind"));
                assert!(e.help.starts_with("use one of"), "{e}");
            }
        }
    }
    // A missing parameter, one the kind does not take, and each range.
    let bias = spec(FaultComponent::Gyro, FaultKind::Bias);
    assert_eq!(bias.validate(0).unwrap_err().field, "value");
    let wrong = FaultSpec {
        factor: Some(2.0),
        value: Some(1.0),
        ..bias.clone()
    };
    let e = wrong.validate(0).unwrap_err();
    assert_eq!(e.field, "factor");
    assert!(e.help.contains("takes `value`"), "{e}");
    let out = |f: FaultSpec, field: &str| assert_eq!(f.validate(0).unwrap_err().field, field, "{f:?}");
    out(
        FaultSpec {
            value: Some(f64::NAN),
            ..bias.clone()
        },
        "value",
    );
    let noise = spec(FaultComponent::AirData, FaultKind::Noise);
    out(
        FaultSpec {
            factor: Some(0.5),
            ..noise.clone()
        },
        "factor",
    );
    let weak = spec(FaultComponent::MotorLeft, FaultKind::Weak);
    out(
        FaultSpec {
            factor: Some(1.0),
            ..weak
        },
        "factor",
    );
    let delayed = spec(FaultComponent::NavFix, FaultKind::Delayed);
    out(
        FaultSpec {
            ticks: Some(0),
            ..delayed.clone()
        },
        "ticks",
    );
    out(
        FaultSpec {
            ticks: Some(MAX_DELAY_TICKS + 1),
            ..delayed
        },
        "ticks",
    );
    let flip = spec(FaultComponent::BusPlantToFsw, FaultKind::BitFlip);
    out(
        FaultSpec {
            probability: Some(0.5),
            ..flip
        },
        "probability",
    );
    let lost = spec(FaultComponent::Camera, FaultKind::Intermittent);
    out(
        FaultSpec {
            probability: Some(0.0),
            ..lost.clone()
        },
        "probability",
    );
    out(
        FaultSpec {
            probability: Some(1.5),
            ..lost
        },
        "probability",
    );
    let off = spec(FaultComponent::NavFix, FaultKind::Off);
    out(
        FaultSpec {
            start_s: -1.0,
            ..off.clone()
        },
        "start_s",
    );
    out(
        FaultSpec {
            duration_s: Some(0.0),
            ..off.clone()
        },
        "duration_s",
    );
    out(
        FaultSpec {
            duration_s: Some(f64::INFINITY),
            ..off
        },
        "duration_s",
    );
    let reset = spec(FaultComponent::Fsw, FaultKind::Reset);
    out(reset, "duration_s");
    // validate_all names the entry.
    let faults = [
        spec(FaultComponent::LineLeft, FaultKind::Slack),
        spec(FaultComponent::LineLeft, FaultKind::Open),
    ];
    assert_eq!(validate_all(&faults).unwrap_err().index, 1);
}

#[test]
fn the_timeline_tells_each_start_and_end_once_and_a_reset_as_it_happens() {
    let reset = FaultSpec {
        start_s: 1.5,
        duration_s: None,
        ..spec(FaultComponent::Fsw, FaultKind::Reset)
    };
    let forever = FaultSpec {
        duration_s: None,
        ..spec(FaultComponent::LineRight, FaultKind::Slack)
    };
    let mut t = FaultTimeline::new(&[spec(FaultComponent::NavFix, FaultKind::Off), reset, forever]);
    let mut events = Vec::new();
    for k in 0..500u64 {
        t.advance(k as f64 * 0.01, &mut events);
    }
    let got: Vec<_> = events
        .iter()
        .map(|e| (e.index, e.event, (e.time_s * 100.0).round() as u64))
        .collect();
    assert_eq!(
        got,
        vec![
            (0, FaultEventKind::Start, 100),
            (2, FaultEventKind::Start, 100),
            (1, FaultEventKind::Happened, 150),
            (0, FaultEventKind::End, 300),
        ]
    );
    assert!(!spec(FaultComponent::NavFix, FaultKind::Off).active_at(3.0));
    assert!(spec(FaultComponent::NavFix, FaultKind::Off).active_at(1.0));
}

/// 600 ticks (6 s) of the sensors with `faults` and without, side by side: (tick, sample)
/// of every message but the tick boundary.
/// (tick, sample) of a flight's messages.
type Samples = Vec<(u64, BusMessage)>;

fn fly_sensors(faults: &[FaultSpec]) -> (Samples, Samples, Sensors) {
    let plant = Plant::new(&PlantParams::default(), &InitialState::default(), 0, 0.01).unwrap();
    let p = SensorParams::default();
    let mut nominal = Sensors::new(&p, 4);
    let mut faulty = Sensors::new(&p, 4);
    faulty.set_faults(faults, 2_575_000.0, &TargetCameraParams::default());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let (mut out_a, mut out_b) = (Vec::new(), Vec::new());
    for tick in 0..600u64 {
        out_a.clear();
        out_b.clear();
        nominal.sample(tick, tick * FSW_DT_US, &plant, &mut out_a);
        faulty.sample(tick, tick * FSW_DT_US, &plant, &mut out_b);
        a.extend(out_a.iter().map(|m| (tick, *m)));
        b.extend(out_b.iter().map(|m| (tick, *m)));
    }
    (a, b, faulty)
}

fn of(v: &[(u64, BusMessage)], pick: fn(&BusMessage) -> bool, ticks: core::ops::Range<u64>) -> Vec<(u64, BusMessage)> {
    v.iter()
        .filter(|(t, m)| pick(m) && ticks.contains(t))
        .copied()
        .collect()
}

fn is_fix(m: &BusMessage) -> bool {
    matches!(m, BusMessage::NavFix(_))
}

fn is_gyro(m: &BusMessage) -> bool {
    matches!(m, BusMessage::Gyro(_))
}

fn is_air(m: &BusMessage) -> bool {
    matches!(m, BusMessage::AirData(_))
}

#[test]
fn an_off_sensor_sends_nothing_in_its_window_and_the_others_are_untouched() {
    let (a, b, faulty) = fly_sensors(&[spec(FaultComponent::NavFix, FaultKind::Off)]);
    assert!(of(&b, is_fix, 100..300).is_empty());
    assert_eq!(of(&a, is_fix, 0..100), of(&b, is_fix, 0..100));
    assert_eq!(of(&a, is_fix, 300..600), of(&b, is_fix, 300..600));
    let others = |m: &BusMessage| !is_fix(m);
    assert_eq!(of(&a, others, 0..600), of(&b, others, 0..600));
    // 10 Hz fix over 2 s.
    assert_eq!(faulty.faults().unwrap().samples_lost, 20);
}

#[test]
fn a_stuck_sensor_repeats_its_last_sample_with_a_fresh_header() {
    let (a, b, _) = fly_sensors(&[spec(FaultComponent::Gyro, FaultKind::Stuck)]);
    let before = of(&a, is_gyro, 0..100).last().unwrap().1;
    let stuck = of(&b, is_gyro, 100..300);
    let nominal = of(&a, is_gyro, 100..300);
    assert_eq!(stuck.len(), nominal.len());
    for ((_, s), (_, n)) in stuck.iter().zip(&nominal) {
        let (BusMessage::Gyro(s), BusMessage::Gyro(n), BusMessage::Gyro(last)) = (s, n, before) else {
            panic!()
        };
        assert_eq!(s.omega_payload_body_radps, last.omega_payload_body_radps);
        assert_eq!(s.header, n.header);
    }
    assert_eq!(of(&a, is_gyro, 300..600), of(&b, is_gyro, 300..600));
}

#[test]
fn a_biased_fix_is_offset_by_the_value_and_its_latitude_follows() {
    let f = FaultSpec {
        value: Some(250.0),
        ..spec(FaultComponent::NavFix, FaultKind::Bias)
    };
    let (a, b, _) = fly_sensors(&[f]);
    let (na, nb) = (of(&a, is_fix, 100..300), of(&b, is_fix, 100..300));
    assert_eq!(na.len(), 20);
    for ((_, x), (_, y)) in na.iter().zip(&nb) {
        let (BusMessage::NavFix(x), BusMessage::NavFix(y)) = (x, y) else {
            panic!()
        };
        for i in 0..3 {
            assert!((f64::from(y.position_ned_m[i] - x.position_ned_m[i]) - 250.0).abs() < 0.01);
            assert!((f64::from(y.velocity_ned_mps[i] - x.velocity_ned_mps[i]) - 250.0).abs() < 1e-3);
        }
        let dlat_m = (y.latitude_rad - x.latitude_rad) * 2_575_000.0;
        assert!((dlat_m - 250.0).abs() < 0.01, "{dlat_m}");
    }
}

#[test]
fn a_noisy_gyro_has_factor_times_its_noise() {
    let f = FaultSpec {
        factor: Some(10.0),
        start_s: 0.0,
        duration_s: None,
        ..spec(FaultComponent::Gyro, FaultKind::Noise)
    };
    let (a, b, _) = fly_sensors(&[f]);
    let p = SensorParams::default();
    let dt = 1.0 / f64::from(interfaces::rates::GYRO_RATE_HZ);
    let sigma = (p.gyro_sigma_v.powi(2) / dt + p.gyro_sigma_u.powi(2) * dt / 12.0).sqrt();
    let (mut sum2, mut n) = (0.0, 0);
    for ((_, x), (_, y)) in of(&a, is_gyro, 0..600).iter().zip(&of(&b, is_gyro, 0..600)) {
        let (BusMessage::Gyro(x), BusMessage::Gyro(y)) = (x, y) else {
            panic!()
        };
        for i in 0..3 {
            let d = f64::from(y.omega_payload_body_radps[i]) - f64::from(x.omega_payload_body_radps[i]);
            sum2 += d * d;
            n += 1;
        }
    }
    // The added noise is σ·√(10² − 1); 900 draws give its σ within ≈ 2.4 % (1 σ).
    let added = (sum2 / f64::from(n)).sqrt();
    assert!((added / (sigma * 99f64.sqrt()) - 1.0).abs() < 0.1, "{added} vs {sigma}");
}

#[test]
fn garbage_is_within_full_scale_or_not_finite_and_claims_to_be_valid() {
    let f = FaultSpec {
        start_s: 0.0,
        duration_s: None,
        ..spec(FaultComponent::AirData, FaultKind::Garbage)
    };
    let (_, b, _) = fly_sensors(&[f]);
    let (mut nan, mut n) = (0, 0);
    for (_, m) in of(&b, is_air, 0..600) {
        let BusMessage::AirData(m) = m else { panic!() };
        assert!(m.valid);
        for v in [
            m.airspeed_mps,
            m.flight_path_angle_rad,
            m.heading_angle_rad,
            m.angle_of_attack_rad,
            m.sideslip_rad,
        ] {
            n += 1;
            if v.is_nan() {
                nan += 1;
            } else {
                assert!(v.abs() <= 50.0);
            }
        }
    }
    // 5 % of the values (±4 σ of the binomial).
    let expected = 0.05 * f64::from(n);
    assert!(
        (f64::from(nan) - expected).abs() < 4.0 * (expected * 0.95).sqrt(),
        "{nan} of {n}"
    );
}

#[test]
fn delayed_samples_arrive_ticks_later_unchanged_and_in_order() {
    let f = FaultSpec {
        ticks: Some(30),
        ..spec(FaultComponent::NavFix, FaultKind::Delayed)
    };
    let (a, b, _) = fly_sensors(&[f]);
    let sent = of(&a, is_fix, 100..300);
    let got = of(&b, is_fix, 130..330);
    // The 20 delayed samples, then the first fresh one at 300 arrives before the held ones
    // due at 300..330 (a FIFO link: the held ones first).
    let delayed: Vec<_> = got
        .iter()
        .filter(|(t, m)| {
            let BusMessage::NavFix(m) = m else { return false };
            m.header.time_us / FSW_DT_US + 30 == *t
        })
        .copied()
        .collect();
    assert_eq!(delayed.len(), 20);
    for ((ts, s), (tr, r)) in sent.iter().zip(&delayed) {
        assert_eq!(*tr, ts + 30);
        assert_eq!(s, r);
    }
    assert!(of(&b, is_fix, 100..130).is_empty());
}

#[test]
fn an_intermittent_sensor_loses_its_share_of_samples() {
    let f = FaultSpec {
        probability: Some(0.3),
        start_s: 0.0,
        duration_s: None,
        ..spec(FaultComponent::Gyro, FaultKind::Intermittent)
    };
    let (a, b, faulty) = fly_sensors(&[f]);
    let (sent, got) = (of(&a, is_gyro, 0..600).len(), of(&b, is_gyro, 0..600).len());
    let lost = (sent - got) as f64 / sent as f64;
    // 300 samples at p = 0.3: σ ≈ 0.026.
    assert!((lost - 0.3).abs() < 0.08, "{lost}");
    assert_eq!(faulty.faults().unwrap().samples_lost as usize, sent - got);
}

#[test]
fn sensor_faults_draw_on_their_own_stream() {
    // Two faults drawing randoms leave every other sensor's values as they were.
    let faults = [
        FaultSpec {
            probability: Some(0.5),
            start_s: 0.0,
            duration_s: None,
            ..spec(FaultComponent::Gyro, FaultKind::Intermittent)
        },
        FaultSpec {
            factor: Some(3.0),
            start_s: 0.0,
            duration_s: None,
            ..spec(FaultComponent::AirData, FaultKind::Noise)
        },
    ];
    let (a, b, _) = fly_sensors(&faults);
    let others = |m: &BusMessage| matches!(m, BusMessage::NavFix(_) | BusMessage::Attitude(_));
    assert_eq!(of(&a, others, 0..600), of(&b, others, 0..600));
    let _ = rng_for(0, RngStream::SensorFaults);
}

/// A plant with motors, both driven at +0.05 V for `seconds`, with `faults` set at 0.
fn drive(faults: ActuatorFaults, seconds: f64) -> Plant {
    let mut plant = Plant::new(&PlantParams::default(), &InitialState::default(), 0, 0.0025).unwrap();
    plant.set_actuator_faults(faults);
    plant.apply_command(&ActuatorCommand {
        motor_voltage_v: [0.05, 0.05],
        valid: true,
        ..ActuatorCommand::default()
    });
    for _ in 0..(seconds / 0.0025).round() as u64 {
        plant.step().unwrap();
    }
    plant
}

#[test]
fn a_stuck_pulley_holds_its_angle_and_an_open_motor_carries_no_current() {
    let nominal = drive(ActuatorFaults::NONE, 2.0);
    let s = nominal.state();
    assert!(s.pulley_angle_rad[0] > 0.1 && s.motor_current_a[0] > 0.0, "{s:?}");
    let stuck = drive(
        ActuatorFaults {
            stuck: [true, false],
            ..ActuatorFaults::NONE
        },
        2.0,
    );
    let t = stuck.state();
    assert_eq!((t.pulley_angle_rad[0], t.pulley_rate_radps[0]), (0.0, 0.0));
    // Stalled: the current settles at e/R_a.
    assert!(
        (t.motor_current_a[0] - 0.05 / 0.01).abs() < 0.05,
        "{}",
        t.motor_current_a[0]
    );
    assert!(t.pulley_angle_rad[1] > 0.1);
    let open = drive(
        ActuatorFaults {
            open: [false, true],
            ..ActuatorFaults::NONE
        },
        2.0,
    );
    let o = open.state();
    assert_eq!(o.motor_current_a[1], 0.0);
    assert!(o.pulley_angle_rad[1] <= 0.0, "{}", o.pulley_angle_rad[1]);
    // A seized pulley that is released turns again.
    let mut released = stuck;
    released.set_actuator_faults(ActuatorFaults::NONE);
    for _ in 0..400 {
        released.step().unwrap();
    }
    assert!(released.state().pulley_angle_rad[0] > 0.01);
}

#[test]
fn a_weak_motor_reels_slower_and_a_slack_line_deflects_nothing() {
    // Early on the pulley is torque-limited (later the back-EMF sets its speed, e/k,
    // whatever the torque): half the torque, about half the angle.
    let nominal = drive(ActuatorFaults::NONE, 0.02);
    let weak = drive(
        ActuatorFaults {
            torque_factor: [0.5, 1.0],
            ..ActuatorFaults::NONE
        },
        0.02,
    );
    let (n, w) = (nominal.state().pulley_angle_rad[0], weak.state().pulley_angle_rad[0]);
    assert!((w / n - 0.5).abs() < 0.1, "weak {w} vs {n}");
    // The right motor (coupled only through the canopy's line tension) is as it was.
    assert!((weak.state().pulley_angle_rad[1] / n - 1.0).abs() < 1e-6);
    let slack = drive(
        ActuatorFaults {
            slack: [false, true],
            ..ActuatorFaults::NONE
        },
        2.0,
    );
    let truth = slack.truth();
    assert_eq!(truth.line_tension_n[1], 0.0);
    assert!(truth.line_tension_n[0] > 0.0);
    // δa = δr − δl with the right line slack: only the left deflects, a left turn.
    assert!(truth.delta_a_m < 0.0, "{}", truth.delta_a_m);
    // The unloaded motor on the slack side still reels.
    assert!(slack.state().pulley_angle_rad[1] > 0.1);
}
