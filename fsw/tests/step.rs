//! The flight software's step: first-step behaviour, ingest, staleness, determinism.

use fsw::{ConfigError, Fsw, FswConfig, FswOutputs, InputAssembler};
use interfaces::{AirData, AttitudeSample, BusMessage, GyroSample, NavFix, TickSync};
use interfaces::{FswMode, Header};

fn tick(k: u64) -> BusMessage {
    let time_us = k * interfaces::rates::FSW_DT_US;
    BusMessage::Tick(TickSync {
        header: Header { seq: k as u32, time_us },
        tick: k,
    })
}

fn fix(k: u64, north_m: f32) -> BusMessage {
    let time_us = k * interfaces::rates::FSW_DT_US;
    BusMessage::NavFix(NavFix {
        header: Header { seq: k as u32, time_us },
        position_ned_m: [north_m, 0.0, -40_000.0],
        velocity_ned_mps: [10.0, 0.0, 3.0],
        valid: true,
        ..NavFix::default()
    })
}

#[test]
fn first_step_without_inputs_stays_in_init_and_reports_nan_state() {
    let mut fsw = Fsw::new(&FswConfig::default()).unwrap();
    let mut asm = InputAssembler::new();
    let inputs = asm.push(&tick(0)).unwrap();
    let out = fsw.step(&inputs);
    assert_eq!(out.telemetry.mode, FswMode::Init);
    assert!(out.telemetry.position_ned_m[0].is_nan());
    assert_eq!(out.telemetry.nav_fix_stale_ticks, 1);
    assert_eq!(out.actuator.header.seq, 0);
    assert_eq!(out.actuator.header.time_us, 0);
    assert!(out.actuator.valid);
    assert_eq!(out.actuator.delta_a_m, 0.0);
}

#[test]
fn a_fix_moves_the_mode_to_ballistic_and_feeds_the_state() {
    let mut fsw = Fsw::new(&FswConfig::default()).unwrap();
    let mut asm = InputAssembler::new();
    assert!(asm.push(&fix(1, 12.5)).is_none());
    let inputs = asm.push(&tick(1)).unwrap();
    let out = fsw.step(&inputs);
    assert_eq!(out.telemetry.mode, FswMode::Ballistic);
    assert_eq!(out.telemetry.position_ned_m, [12.5, 0.0, -40_000.0]);
    assert_eq!(out.telemetry.header.time_us, interfaces::rates::FSW_DT_US);
    assert_eq!(out.telemetry.messages_accepted, 2);
    assert_eq!(out.telemetry.nav_fix_stale_ticks, 0);
}

#[test]
fn stale_fix_is_counted_after_the_timeout() {
    let mut fsw = Fsw::new(&FswConfig {
        nav_fix_timeout_s: 0.1,
        ..FswConfig::default()
    })
    .unwrap();
    let mut asm = InputAssembler::new();
    asm.push(&fix(0, 0.0));
    let mut stale = 0;
    for k in 0..20 {
        let inputs = asm.push(&tick(k)).unwrap();
        stale = fsw.step(&inputs).telemetry.nav_fix_stale_ticks;
    }
    // At 100 Hz, ticks 11..=19 are more than 0.1 s (10 ticks) after the fix at t = 0.
    assert_eq!(stale, 9);
}

#[test]
fn invalid_and_non_finite_messages_are_rejected_and_counted() {
    let mut asm = InputAssembler::new();
    let h = Header::default();
    asm.push(&BusMessage::Gyro(GyroSample {
        header: h,
        omega_payload_body_radps: [f32::NAN, 0.0, 0.0],
        valid: true,
    }));
    asm.push(&BusMessage::AirData(AirData {
        header: h,
        valid: false,
        ..AirData::default()
    }));
    asm.push(&BusMessage::Attitude(AttitudeSample {
        header: h,
        euler_canopy_rad: [0.0, f32::INFINITY, 0.0],
        valid: true,
        ..AttitudeSample::default()
    }));
    asm.push(&BusMessage::Actuator(interfaces::ActuatorCommand::default()));
    asm.reject_frame();
    let inputs = asm.push(&tick(0)).unwrap();
    assert!(inputs.gyro.is_none() && inputs.air_data.is_none() && inputs.attitude.is_none());
    assert_eq!(inputs.counters.rejected, 5);
    assert_eq!(inputs.counters.accepted, 1);
}

#[test]
fn inputs_do_not_carry_over_to_the_next_tick() {
    let mut asm = InputAssembler::new();
    asm.push(&fix(0, 1.0));
    assert!(asm.push(&tick(0)).unwrap().nav_fix.is_some());
    assert!(asm.push(&tick(1)).unwrap().nav_fix.is_none());
}

#[test]
fn same_inputs_give_bit_identical_outputs_and_reset_restarts() {
    let run = |fsw: &mut Fsw| {
        let mut asm = InputAssembler::new();
        let mut last = None;
        for k in 0..50 {
            if k % 5 == 0 {
                asm.push(&fix(k, k as f32 * 0.3));
            }
            let inputs = asm.push(&tick(k)).unwrap();
            last = Some(fsw.step(&inputs));
        }
        last.unwrap()
    };
    // Compare the wire bytes: bit identity, NaN fields included.
    let bytes = |o: &FswOutputs| {
        let mut buf = [0u8; 2 * interfaces::wire::MAX_FRAME_LEN];
        let (first, second) = buf.split_at_mut(interfaces::wire::MAX_FRAME_LEN);
        let n1 = interfaces::wire::encode(&BusMessage::Actuator(o.actuator), first)
            .unwrap()
            .len();
        let n2 = interfaces::wire::encode(&BusMessage::Telemetry(o.telemetry), second)
            .unwrap()
            .len();
        let mut v = [0u8; 2 * interfaces::wire::MAX_FRAME_LEN];
        v[..n1].copy_from_slice(&first[..n1]);
        v[n1..n1 + n2].copy_from_slice(&second[..n2]);
        (v, n1 + n2)
    };
    let mut a = Fsw::new(&FswConfig::default()).unwrap();
    let mut b = Fsw::new(&FswConfig::default()).unwrap();
    let oa = bytes(&run(&mut a));
    assert_eq!(oa, bytes(&run(&mut b)));
    a.reset();
    assert_eq!(oa, bytes(&run(&mut a)));
    // The infallible constructor of a checked configuration builds the same fsw.
    let mut c = Fsw::from_valid(FswConfig::default().validated().unwrap());
    assert_eq!(oa, bytes(&run(&mut c)));
}

#[test]
fn a_bad_estimator_parameter_is_refused_before_anything_is_built() {
    // The estimators' own parameters are checked by `FswConfig::validate`, so
    // `validated()` (and with it `Fsw::new`) refuses them with their key.
    let mut config = FswConfig::default();
    config.density.mass_kg = -1.0;
    assert_eq!(config.validated().err().unwrap().key, "fsw.density.mass_kg");
    assert_eq!(Fsw::new(&config).err().unwrap().key, "fsw.density.mass_kg");
    let mut config = FswConfig::default();
    config.wind_prediction.update_times_s.clear();
    config.wind_prediction.update_times_s.push(5.0).unwrap();
    config.wind_prediction.update_times_s.push(1.0).unwrap();
    assert_eq!(
        Fsw::new(&config).err().unwrap().key,
        "fsw.wind_prediction.update_times_s"
    );
}

#[test]
fn config_out_of_range_is_refused() {
    for t in [0.0, -1.0, 61.0, f32::NAN] {
        let err: ConfigError = Fsw::new(&FswConfig {
            nav_fix_timeout_s: t,
            ..FswConfig::default()
        })
        .err()
        .unwrap();
        assert_eq!(err.key, "fsw.nav_fix_timeout_s");
        assert!(err.value.is_nan() || err.value == t);
    }
}

#[test]
fn config_error_is_an_error() {
    let err = Fsw::new(&FswConfig {
        nav_fix_timeout_s: 0.0,
        ..FswConfig::default()
    })
    .err()
    .unwrap();
    let boxed: Box<dyn std::error::Error + Send + Sync> = Box::new(err);
    assert!(boxed.source().is_none());
    assert_eq!(
        boxed.to_string(),
        "fsw.nav_fix_timeout_s = 0 is out of range: expected (0, 60]"
    );
    assert_eq!(boxed.downcast_ref::<ConfigError>(), Some(&err));
}

#[test]
fn heading_profile_and_constant_deflection_modes_are_validated() {
    use fsw::guidance::{GuidanceMode, HeadingStep};
    let mut c = FswConfig::default();
    c.guidance.mode = GuidanceMode::HeadingProfile;
    assert_eq!(Fsw::new(&c).err().unwrap().key, "fsw.guidance.heading_profile");
    c.guidance
        .heading_profile
        .push(HeadingStep {
            start_time_s: 10.0,
            heading_deg: 90.0,
        })
        .unwrap();
    c.guidance
        .heading_profile
        .push(HeadingStep {
            start_time_s: 5.0,
            heading_deg: 0.0,
        })
        .unwrap();
    assert_eq!(
        Fsw::new(&c).err().unwrap().key,
        "fsw.guidance.heading_profile.start_time_s"
    );
    c.guidance.heading_profile.pop();
    assert!(Fsw::new(&c).is_ok());
    c.guidance.yaw_rate_bandwidth_radps = 0.0;
    assert_eq!(Fsw::new(&c).err().unwrap().key, "fsw.guidance.yaw_rate_bandwidth_radps");
}

#[test]
fn heading_command_follows_the_latest_started_step() {
    use fsw::guidance::{heading_command_rad, HeadingStep};
    let p = [
        HeadingStep {
            start_time_s: 0.0,
            heading_deg: 0.0,
        },
        HeadingStep {
            start_time_s: 300.0,
            heading_deg: 180.0,
        },
        HeadingStep {
            start_time_s: 2000.0,
            heading_deg: 0.0,
        },
    ];
    assert_eq!(heading_command_rad(&p[1..], 10.0), None);
    assert_eq!(heading_command_rad(&p, 299.99), Some(0.0));
    assert_eq!(heading_command_rad(&p, 300.0), Some(core::f32::consts::PI));
    assert_eq!(heading_command_rad(&p, 2500.0), Some(0.0));
}

/// Pointing the camera at the landing target needs the landing target: refused outside
/// guidance mode `landing_site`, taken in it.
#[test]
fn pointing_at_the_target_needs_the_landing_mode() {
    let attitude = fsw::attitude::AttitudeLawParams {
        point_at_target: true,
        ..fsw::attitude::AttitudeLawParams::thesis_reaction_wheels()
    };
    let mut config = FswConfig {
        attitude,
        ..FswConfig::default()
    };
    let err = Fsw::new(&config).unwrap_err();
    assert_eq!(err.key, "fsw.attitude.point_at_target");
    assert!(err.to_string().contains("landing_site"), "{err}");
    config.guidance.mode = fsw::guidance::GuidanceMode::LandingSite;
    config.guidance.landing.target_north_m = 1000.0;
    assert!(Fsw::new(&config).is_ok());
}
