//! The laws one by one, on small cases with known answers (as PX4's rate_control_test and
//! Basilisk's module unit tests do): the NDI heading law, the lateral PD law, the command
//! shaper, the motor voltage loops and the payload attitude law's inputs. Signs,
//! saturation, the first step and a reset in the middle of a run; the whole-descent tests
//! are elsewhere.

use fsw::attitude::{AttitudeActuator, AttitudeLaw, AttitudeLawParams, AttitudeRateInput};
use fsw::control::{CommandShaper, MotorControlParams, MotorLoopInput, MotorLoops, ShaperInput};
use fsw::guidance::{LateralPd, LateralPdParams, NdiHeading, NdiInput, NdiParams, TrackState};
use fsw::model::{ModelState, OnboardModel, VehicleParams};
use fsw::nav::PayloadAttitudeEstimate;

const DT_S: f32 = 0.01;

fn model() -> OnboardModel {
    OnboardModel::new(&VehicleParams::default())
}

/// Level flight heading `psi_rad` at 20 m/s, 10 km up, rates `omega` (canopy body).
fn level(psi_rad: f32, omega: [f32; 3]) -> ModelState {
    ModelState {
        altitude_m: 10_000.0,
        euler_canopy_rad: [0.0, 0.0, psi_rad],
        omega_canopy_radps: omega,
        euler_payload_rad: [0.0, 0.0, psi_rad],
        omega_payload_radps: omega,
        air_velocity_canopy_body_mps: [20.0, 0.0, 2.0],
        heading_continuous_rad: psi_rad,
    }
}

fn ndi(max_delta_a_m: f32) -> NdiHeading {
    let p = NdiParams {
        heading_bandwidth_radps: 1.0,
        yaw_rate_bandwidth_radps: 100.0,
        max_delta_a_m,
    };
    NdiHeading::new(&p, model()).expect("valid NDI parameters")
}

#[test]
fn ndi_inverts_the_model_exactly_at_level_flight() {
    // Level, no rates: ψ̇_d = ω_ψ·(ψ_c − ψ) and r_c = ψ̇_d (10.10–10.11 with φ = θ = 0),
    // ṙ_d = min(ω_r, 1/Δt)·(r_c − r), δa_d = (ṙ_d − ṙ_free)/(∂ṙ/∂δa) (10.12–10.14).
    let law = ndi(1.0);
    let x = level(0.3, [0.0; 3]);
    let affine = model().yaw_accel_affine(&x).expect("invertible at level flight");
    for (cmd, dt) in [(0.35f32, DT_S), (0.25, DT_S), (0.31, 0.02)] {
        let o = law
            .step(&NdiInput {
                state: &x,
                heading_cmd_rad: cmd,
                dt_s: dt,
            })
            .expect("invertible");
        let r_c = 1.0 * (cmd - 0.3);
        assert!(
            (o.yaw_rate_cmd_radps - r_c).abs() < 1e-6,
            "r_c {}",
            o.yaw_rate_cmd_radps
        );
        let w_r = 100.0f32.min(1.0 / dt);
        let expected = (w_r * r_c - affine.r_dot_free) / affine.r_dot_per_delta_a;
        assert!(
            (o.delta_a_desired_m - expected).abs() < 1e-6 * expected.abs().max(1e-3),
            "dt {dt}: δa_d {} vs {expected}",
            o.delta_a_desired_m
        );
        assert!(!o.saturated);
        assert_eq!(o.delta_a_m, o.delta_a_desired_m);
    }
}

#[test]
fn ndi_turns_right_for_a_heading_to_the_right_and_saturates() {
    let law = ndi(0.1);
    let x = level(0.0, [0.0; 3]);
    let at = |cmd: f32| {
        law.step(&NdiInput {
            state: &x,
            heading_cmd_rad: cmd,
            dt_s: DT_S,
        })
        .expect("invertible")
    };
    let hold = at(0.0);
    let right = at(0.01);
    let left = at(-0.01);
    // δa > 0 pulls the right line: more of it to turn right.
    assert!(right.delta_a_m > hold.delta_a_m && left.delta_a_m < hold.delta_a_m);
    assert!(right.yaw_rate_cmd_radps > 0.0 && left.yaw_rate_cmd_radps < 0.0);
    // A half turn to the right asks for far more than δ_max: clipped, flagged.
    let big = at(core::f32::consts::PI);
    assert!(big.saturated && big.delta_a_m == 0.1 && big.delta_a_desired_m > 0.1);
    let big = at(-core::f32::consts::PI);
    assert!(big.saturated && big.delta_a_m == -0.1);
    // The heading is continuous: ψ_c = ψ + 2π is a full turn right, not "no error".
    assert!(at(core::f32::consts::TAU).yaw_rate_cmd_radps > 6.0);
}

#[test]
fn ndi_refuses_where_the_kinematics_are_singular() {
    let law = ndi(0.1);
    let mut x = level(0.0, [0.0; 3]);
    x.euler_canopy_rad[0] = core::f32::consts::FRAC_PI_2; // banked 90°: cos φ = 0
    let input = NdiInput {
        state: &x,
        heading_cmd_rad: 0.1,
        dt_s: DT_S,
    };
    assert_eq!(law.step(&input), None);
}

#[test]
fn ndi_parameters_are_checked_once_at_new() {
    let bad = NdiParams {
        heading_bandwidth_radps: 0.0,
        yaw_rate_bandwidth_radps: 100.0,
        max_delta_a_m: 0.1,
    };
    let e = NdiHeading::new(&bad, model()).expect_err("zero bandwidth refused");
    assert_eq!(e.key, "fsw.guidance.heading_bandwidth_radps");
}

fn pd(track_heading_deg: f32) -> LateralPd {
    LateralPd::new(&LateralPdParams {
        position_gain: 5e-5,
        velocity_gain: 1e-2,
        track_heading_deg,
        max_delta_a_m: 0.1,
    })
    .expect("valid PD parameters")
}

fn track(position_ne_m: [f32; 2], velocity_ne_mps: [f32; 2]) -> TrackState {
    TrackState {
        position_ne_m,
        velocity_ne_mps,
    }
}

#[test]
fn lateral_pd_steers_back_towards_the_track() {
    // Northbound track: 100 m East of it is 100 m to its right → pull the left line.
    let o = pd(0.0).step(&track([500.0, 100.0], [20.0, 0.0]));
    assert!((o.delta_a_desired_m - -5e-3).abs() < 1e-9, "{}", o.delta_a_desired_m);
    // Drifting right at 1 m/s adds −k2·1.
    let o = pd(0.0).step(&track([500.0, 100.0], [20.0, 1.0]));
    assert!((o.delta_a_desired_m - -0.015).abs() < 1e-8, "{}", o.delta_a_desired_m);
    // Eastbound track: North of it is to its left → pull the right line.
    let o = pd(90.0).step(&track([100.0, 0.0], [0.0, 0.0]));
    assert!((o.delta_a_desired_m - 5e-3).abs() < 1e-8, "{}", o.delta_a_desired_m);
    // On the track, moving along it: nothing.
    assert_eq!(pd(0.0).step(&track([1e4, 0.0], [25.0, 0.0])).delta_a_desired_m, 0.0);
}

#[test]
fn lateral_pd_saturates_at_delta_max() {
    let o = pd(0.0).step(&track([0.0, 1e4], [0.0, 0.0]));
    assert!((o.delta_a_desired_m - -0.5).abs() < 1e-6);
    assert_eq!(o.delta_a_m, -0.1);
    assert!(o.saturated);
}

fn motors(params: &MotorControlParams) -> MotorLoops {
    MotorLoops::new(params).expect("valid motor parameters")
}

#[test]
fn motor_loops_pull_the_commanded_line_at_the_voltage_limit() {
    let p = MotorControlParams::default(); // K = 3 V/rad, 0.1 V, R = 0.04775 m, 0.004 rad
    let m = motors(&p);
    // δa > 0: the right line; its pulley must turn 0.01/0.04775 = 0.209 rad: 0.63 V → 0.1 V.
    let c = m.step(&MotorLoopInput {
        delta_a_m: 0.01,
        pulley_angle_rad: Some([0.0, 0.0]),
    });
    assert_eq!(c.line_deflection_desired_m, [0.0, 0.01]);
    assert_eq!(c.supply_voltage_v, [0.0, 0.1]);
    // Past the reference the voltage reverses; a small error is linear: K·err.
    let theta_d = 0.01 / p.pulley_radius_m;
    let c = m.step(&MotorLoopInput {
        delta_a_m: 0.01,
        pulley_angle_rad: Some([0.0, theta_d + 0.02]),
    });
    assert!((c.supply_voltage_v[1] - -0.06).abs() < 1e-6, "{:?}", c.supply_voltage_v);
    // Inside the deadband: no voltage.
    let c = m.step(&MotorLoopInput {
        delta_a_m: 0.01,
        pulley_angle_rad: Some([0.003, theta_d - 0.003]),
    });
    assert_eq!(c.supply_voltage_v, [0.0, 0.0]);
    // δa < 0: the left line.
    let c = m.step(&MotorLoopInput {
        delta_a_m: -0.02,
        pulley_angle_rad: Some([0.0, 0.0]),
    });
    assert_eq!(c.line_deflection_desired_m, [0.02, 0.0]);
    assert_eq!(c.supply_voltage_v, [0.1, 0.0]);
}

#[test]
fn motor_loops_command_nothing_without_a_measurement_or_on_a_bad_one() {
    let m = motors(&MotorControlParams::default());
    let c = m.step(&MotorLoopInput {
        delta_a_m: 0.05,
        pulley_angle_rad: None,
    });
    assert_eq!(c.supply_voltage_v, [0.0, 0.0]);
    assert_eq!(c.line_deflection_desired_m, [0.0, 0.05]);
    let c = m.step(&MotorLoopInput {
        delta_a_m: 0.05,
        pulley_angle_rad: Some([f32::NAN, f32::INFINITY]),
    });
    assert_eq!(c.supply_voltage_v, [0.0, 0.0]);
}

fn shaper(cutoff_hz: f32, hysteresis_m: f32, neutral_zone_m: f32) -> CommandShaper {
    CommandShaper::new(&MotorControlParams {
        command_cutoff_hz: cutoff_hz,
        command_hysteresis_m: hysteresis_m,
        neutral_zone_m,
        ..MotorControlParams::default()
    })
    .expect("valid shaper parameters")
}

fn shape(s: &mut CommandShaper, delta_a_m: f32) -> f32 {
    s.step(&ShaperInput { delta_a_m, dt_s: DT_S })
}

#[test]
fn shaper_off_passes_the_command_bit_for_bit() {
    let mut s = shaper(0.0, 0.0, 0.0);
    for d in [0.0f32, 1e-7, -0.03, 0.1, -1e-30] {
        assert_eq!(shape(&mut s, d).to_bits(), d.to_bits());
    }
}

#[test]
fn shaper_low_pass_is_seeded_then_exact_first_order() {
    let fc = 2.0;
    let mut s = shaper(fc, 0.0, 0.0);
    // First step: the first command is taken as is (no start-up transient).
    assert_eq!(shape(&mut s, 0.02), 0.02);
    let alpha = 1.0 - (-core::f32::consts::TAU * fc * DT_S).exp();
    let mut y = 0.02f32;
    for _ in 0..50 {
        let out = shape(&mut s, 0.05);
        y += alpha * (0.05 - y);
        assert!((out - y).abs() < 1e-7, "{out} vs {y}");
    }
    // A non-finite command is ignored: the filter holds.
    assert_eq!(shape(&mut s, f32::NAN), y);
    // Reset in the middle of the run: the next command seeds the filter again.
    s.reset();
    assert_eq!(shape(&mut s, -0.01), -0.01);
}

#[test]
fn shaper_play_holds_small_swings_and_follows_at_distance_h() {
    let h = 0.003;
    let mut s = shaper(0.0, h, 0.0);
    assert_eq!(shape(&mut s, 0.01), 0.01);
    // Swings within ±h of the held value change nothing.
    for d in [0.012f32, 0.008, 0.0125, 0.0075] {
        assert_eq!(shape(&mut s, d), 0.01, "{d}");
    }
    // Leaving the band: the output follows at distance h.
    assert!((shape(&mut s, 0.02) - 0.017).abs() < 1e-7);
    assert!((shape(&mut s, 0.0) - 0.003).abs() < 1e-7);
    s.reset();
    assert_eq!(shape(&mut s, 0.05), 0.05);
}

#[test]
fn shaper_neutral_zone_zeroes_small_commands_of_either_sign() {
    let mut s = shaper(0.0, 0.0, 0.002);
    assert_eq!(shape(&mut s, 0.0019), 0.0);
    assert_eq!(shape(&mut s, -0.0019), 0.0);
    assert_eq!(shape(&mut s, 0.0021), 0.0021);
    assert_eq!(shape(&mut s, -0.0021), -0.0021);
}

fn payload(euler: Option<[f32; 3]>, filtered: [f32; 3], gyro: [f32; 3], bias: [f32; 3]) -> PayloadAttitudeEstimate {
    PayloadAttitudeEstimate {
        euler_rad: euler,
        gyro_filtered_radps: Some(filtered),
        gyro_radps: Some(gyro),
        gyro_bias_radps: bias,
    }
}

#[test]
fn attitude_law_takes_the_chosen_rate_less_the_bias() {
    let p = AttitudeLawParams::discrete_ideal_torque(); // K_d = [450, 450, 165]
    let th = p.theta_desired_rad;
    let at_rest = [0.0, th, 0.0];
    let filtered = AttitudeLaw::new(&p).expect("valid");
    let gyro = AttitudeLaw::new(&AttitudeLawParams {
        rate_input: AttitudeRateInput::Gyro,
        ..p.clone()
    })
    .expect("valid");
    let est = payload(Some(at_rest), [0.01, 0.0, 0.0], [0.02, 0.0, 0.0], [0.005, 0.0, 0.0]);
    // τ = −K_d·(ω − b): filtered 0.01 − 0.005, raw gyro 0.02 − 0.005.
    let t = filtered.step(&est, None);
    assert!(t.valid);
    assert!((t.torque_payload_body_nm[0] - -450.0 * 0.005).abs() < 1e-4, "{:?}", t);
    let t = gyro.step(&est, None);
    assert!((t.torque_payload_body_nm[0] - -450.0 * 0.015).abs() < 1e-4, "{:?}", t);
}

#[test]
fn attitude_law_is_invalid_before_the_estimate_or_when_off() {
    let p = AttitudeLawParams::discrete_ideal_torque();
    let law = AttitudeLaw::new(&p).expect("valid");
    let t = law.step(&payload(None, [0.0; 3], [0.0; 3], [0.0; 3]), None);
    assert!(!t.valid && t.torque_payload_body_nm == [0.0; 3]);
    let off = AttitudeLaw::new(&AttitudeLawParams {
        actuator: AttitudeActuator::None,
        ..p
    })
    .expect("valid");
    let t = off.step(&payload(Some([0.2, 0.1, 0.3]), [0.1; 3], [0.1; 3], [0.0; 3]), None);
    assert!(!t.valid && t.torque_payload_body_nm == [0.0; 3]);
}
