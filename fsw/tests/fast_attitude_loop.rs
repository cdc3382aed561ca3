//! The fast payload attitude loop: attitude sub-ticks between fsw ticks carry a gyro
//! sample and answer with a payload torque alone.

use fsw::attitude::AttitudeLawParams;
use fsw::nav::{NavMode, NavParams};
use fsw::{Fsw, FswConfig, InputAssembler};
use interfaces::rates::{ATTITUDE_FAST_DT_US, ATTITUDE_SUBTICKS_PER_TICK, FSW_DT_US};
use interfaces::{AttitudeSample, BusMessage, GyroSample, Header, TickSync};

const THETA_D: f32 = -0.0366;

fn header(seq: u32, time_us: u64) -> Header {
    Header { seq, time_us }
}

fn gyro(time_us: u64, q_radps: f32) -> BusMessage {
    BusMessage::Gyro(GyroSample {
        header: header(0, time_us),
        omega_payload_body_radps: [0.0, q_radps, 0.0],
        valid: true,
    })
}

fn attitude(time_us: u64) -> BusMessage {
    BusMessage::Attitude(AttitudeSample {
        header: header(0, time_us),
        euler_payload_rad: [0.0, THETA_D, 0.0],
        valid: true,
        ..AttitudeSample::default()
    })
}

fn sync(time_us: u64) -> BusMessage {
    BusMessage::Tick(TickSync {
        header: header(0, time_us),
        tick: time_us / FSW_DT_US,
    })
}

fn config(attitude: AttitudeLawParams) -> FswConfig {
    FswConfig {
        attitude,
        nav: NavParams {
            mode: NavMode::PassThrough,
            ..NavParams::default()
        },
        ..FswConfig::default()
    }
}

fn step(fsw: &mut Fsw, asm: &mut InputAssembler, msgs: &[BusMessage]) -> fsw::FswOutputs {
    let mut out = None;
    for m in msgs {
        if let Some(inputs) = asm.push(m) {
            out = Some(fsw.step(&inputs));
        }
    }
    out.expect("a TickSync closes the inputs")
}

fn topics(out: &fsw::FswOutputs) -> Vec<&'static str> {
    out.bus_messages()
        .iter()
        .flatten()
        .map(|m| match m {
            BusMessage::Actuator(_) => "actuator",
            BusMessage::Telemetry(_) => "telemetry",
            BusMessage::PayloadTorque(_) => "torque",
            BusMessage::Nav(_) => "nav",
            BusMessage::Atmosphere(_) => "atmosphere",
            _ => "other",
        })
        .collect()
}

#[test]
fn a_sub_tick_answers_a_gyro_sample_with_the_payload_torque_alone() {
    assert_eq!(ATTITUDE_SUBTICKS_PER_TICK, 2);
    let mut fsw = Fsw::new(&config(AttitudeLawParams::fast_loop_ideal_torque())).unwrap();
    let mut asm = InputAssembler::new();
    // The tick at t = 0: level at θ_d, no rate: no torque, every tick message.
    let t0 = step(&mut fsw, &mut asm, &[gyro(0, 0.0), attitude(0), sync(0)]);
    assert_eq!(topics(&t0), ["actuator", "telemetry", "torque", "nav", "atmosphere"]);
    assert!(t0.payload_torque.valid);
    assert!(t0.payload_torque.torque_payload_body_nm.iter().all(|t| t.abs() < 1e-3));

    // The sub-tick at 5 ms: q = 10 mrad/s. The pitch is carried 5 ms forward on it
    // (θ − θ_d = 50 µrad), so τ_y = −(30000·5e-5 + 1500·0.01) = −16.5 N·m.
    let s = step(
        &mut fsw,
        &mut asm,
        &[gyro(ATTITUDE_FAST_DT_US, 0.01), sync(ATTITUDE_FAST_DT_US)],
    );
    assert_eq!(topics(&s), ["torque"]);
    let tau = s.payload_torque.torque_payload_body_nm;
    assert!(
        (tau[1] + 16.5).abs() < 1e-3 && tau[0].abs() < 1e-3 && tau[2].abs() < 1e-3,
        "{tau:?}"
    );
    assert_eq!(s.payload_torque.header.time_us, ATTITUDE_FAST_DT_US);
    assert_eq!(s.payload_torque.header.seq, t0.payload_torque.header.seq + 1);
    // Nothing else ran: the tick's telemetry is repeated, not sent.
    assert_eq!(format!("{:?}", s.telemetry), format!("{:?}", t0.telemetry));
    assert_eq!(s.actuator, t0.actuator);

    // The next tick takes the measured attitude again (the carried angle is replaced).
    let t1 = step(
        &mut fsw,
        &mut asm,
        &[gyro(FSW_DT_US, 0.0), attitude(FSW_DT_US), sync(FSW_DT_US)],
    );
    assert_eq!(topics(&t1), ["actuator", "telemetry", "torque"]);
    assert!(t1.payload_torque.torque_payload_body_nm.iter().all(|t| t.abs() < 1e-3));
}

#[test]
fn without_the_fast_loop_a_sub_tick_holds_the_tick_torque() {
    let mut fsw = Fsw::new(&config(AttitudeLawParams::discrete_ideal_torque())).unwrap();
    let mut asm = InputAssembler::new();
    let t0 = step(&mut fsw, &mut asm, &[gyro(0, 0.01), attitude(0), sync(0)]);
    // The filtered rate starts at the first sample: τ_y = −450·0.01.
    assert!((t0.payload_torque.torque_payload_body_nm[1] + 4.5).abs() < 1e-3);
    let s = step(
        &mut fsw,
        &mut asm,
        &[gyro(ATTITUDE_FAST_DT_US, 0.05), sync(ATTITUDE_FAST_DT_US)],
    );
    assert_eq!(topics(&s), ["torque"]);
    assert_eq!(
        s.payload_torque.torque_payload_body_nm,
        t0.payload_torque.torque_payload_body_nm
    );
    assert_eq!(s.payload_torque.header.time_us, ATTITUDE_FAST_DT_US);
}

#[test]
fn the_fast_loop_is_deterministic_and_resets() {
    let run = |fsw: &mut Fsw| {
        let mut asm = InputAssembler::new();
        let mut torques = Vec::new();
        for k in 0..50u64 {
            let t = k * FSW_DT_US;
            let q = 0.01 * ((k as f32) * 0.3).sin();
            torques.push(step(fsw, &mut asm, &[gyro(t, q), attitude(t), sync(t)]).payload_torque);
            let ts = t + ATTITUDE_FAST_DT_US;
            torques.push(step(fsw, &mut asm, &[gyro(ts, 1.5 * q), sync(ts)]).payload_torque);
        }
        torques
    };
    let mut fsw = Fsw::new(&config(AttitudeLawParams::fast_loop_ideal_torque())).unwrap();
    let a = run(&mut fsw);
    fsw.reset();
    let b = run(&mut fsw);
    assert_eq!(a, b);
    assert!(a.iter().any(|t| t.torque_payload_body_nm[1].abs() > 1.0));
}
