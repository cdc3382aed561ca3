//! The wind by direct computation (13.22–13.24) with the lever arm between the navigation
//! fix's point (joint C) and the air-data point (canopy mass centre P).

use fsw::estimation::wind::{air_velocity_ned_mps, WindEstimatorParams};
use fsw::nav::{NavMode, NavParams};
use fsw::{Fsw, FswConfig, InputAssembler};
use interfaces::{AirData, AttitudeSample, BusMessage, Header, NavFix, TickSync};

/// The raw wind of one tick in which the canopy, level and heading North, pitches at `q`
/// while C flies `v_c` through the wind `wind`.
fn raw_wind(lever_arm_compensation: bool, q_radps: f32, v_c: [f32; 3], wind: [f32; 3]) -> [f32; 3] {
    let config = FswConfig {
        nav: NavParams {
            mode: NavMode::PassThrough,
            ..NavParams::default()
        },
        wind_estimation: WindEstimatorParams {
            lever_arm_compensation,
            ..WindEstimatorParams::default()
        },
        ..FswConfig::default()
    };
    let mut fsw = Fsw::new(&config).unwrap();
    // r_CP of eq. 9.1 with the default geometry: r_P = R·cos(b / 2R), rigging μ = −12°.
    let (line, span, mu) = (1.84f32, 3.07f32, (-12.0f32).to_radians());
    let r_p = line * (span / (2.0 * line)).cos();
    let r_cp = [-r_p * mu.sin(), 0.0, -r_p * mu.cos()];
    // ω × r_CP with ω = (0, q, 0), body = NED for the level, North-heading canopy.
    let d = [q_radps * r_cp[2], 0.0, -q_radps * r_cp[0]];
    // What the air data see: the air velocity of P.
    let v_air_p = [
        v_c[0] + d[0] - wind[0],
        v_c[1] + d[1] - wind[1],
        v_c[2] + d[2] - wind[2],
    ];
    let va = (v_air_p[0].powi(2) + v_air_p[1].powi(2) + v_air_p[2].powi(2)).sqrt();
    let gamma = (-v_air_p[2] / va).asin();
    let chi = v_air_p[1].atan2(v_air_p[0]);
    let back = air_velocity_ned_mps(va, gamma, chi);
    assert!((0..3).all(|i| (back[i] - v_air_p[i]).abs() < 1e-4));
    let header = Header { seq: 0, time_us: 0 };
    let msgs = [
        BusMessage::Attitude(AttitudeSample {
            header,
            euler_canopy_rad: [0.0; 3],
            omega_canopy_body_radps: [0.0, q_radps, 0.0],
            valid: true,
            ..AttitudeSample::default()
        }),
        BusMessage::NavFix(NavFix {
            header,
            position_ned_m: [0.0, 0.0, -30_000.0],
            velocity_ned_mps: v_c,
            valid: true,
            ..NavFix::default()
        }),
        BusMessage::AirData(AirData {
            header,
            airspeed_mps: va,
            flight_path_angle_rad: gamma,
            heading_angle_rad: chi,
            angle_of_attack_rad: 0.4,
            sideslip_rad: 0.0,
            valid: true,
        }),
        BusMessage::Tick(TickSync { header, tick: 0 }),
    ];
    let mut asm = InputAssembler::new();
    let mut out = None;
    for m in &msgs {
        if let Some(inputs) = asm.push(m) {
            out = Some(fsw.step(&inputs));
        }
    }
    out.unwrap().atmosphere.wind_raw_ned_mps
}

#[test]
fn the_lever_arm_of_a_pitching_canopy_is_compensated() {
    let wind = [1.5, -0.7, 0.3];
    let v_c = [11.0, 0.5, 4.0];
    // The release transient: the canopy pitches at 2.3 rad/s.
    let q = 2.3;
    let with = raw_wind(true, q, v_c, wind);
    assert!((0..3).all(|i| (with[i] - wind[i]).abs() < 2e-3), "{with:?}");
    // As one point (the thesis' 13.22–13.24 as printed) the error is the whole ω × r_CP:
    // −ω × r_CP = (q·r_P·cos μ, 0, −q·r_P·sin μ) = (2.78, 0, 0.59) m/s: the canopy above C
    // moves back as it pitches up, and (rigging μ = −12°) slightly down.
    let without = raw_wind(false, q, v_c, wind);
    let err = [without[0] - wind[0], without[1] - wind[1], without[2] - wind[2]];
    assert!(err[0] > 2.7 && err[0] < 2.9, "{err:?}");
    assert!(err[1].abs() < 1e-3 && err[2] > 0.5 && err[2] < 0.7, "{err:?}");
    // Without rotation both give the wind.
    let still = raw_wind(false, 0.0, v_c, wind);
    assert!((0..3).all(|i| (still[i] - wind[i]).abs() < 2e-3), "{still:?}");
}
