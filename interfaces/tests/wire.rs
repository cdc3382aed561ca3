//! Wire format tests: round trips, size bound, corruption rejection, stream splitting.

use std::collections::BTreeSet;

use interfaces::rates;
use interfaces::wire::{
    decode, encode, DecodeError, EncodeError, FrameSplitter, CRC_LEN, FRAME_OVERHEAD, MAX_FRAME_LEN, MAX_MESSAGE_LEN,
};
use interfaces::{
    ActuatorCommand, AirData, AtmosphereTelemetry, AttitudeSample, BusMessage, CameraNavTelemetry, FswMode,
    FswTelemetry, GyroSample, Header, LandingPhase, LandingTelemetry, LandmarkDetection, MotorTelemetry, NavFix,
    NavTelemetry, PayloadTorqueCommand, RetargetReason, TargetObservation, TickSync, Topic, WheelTelemetry,
    MAX_LANDMARKS,
};

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

/// xorshift64* — small deterministic PRNG for the fuzz-style tests.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(seed | 1)
    }
    fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    fn byte(&mut self) -> u8 {
        (self.next_u64() >> 56) as u8
    }
    fn bytes(&mut self, len: usize) -> Vec<u8> {
        (0..len).map(|_| self.byte()).collect()
    }
}

fn frame_of(msg: &BusMessage) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    encode(msg, &mut buf).expect("encode").to_vec()
}

/// Bitwise reference CRC-32/ISO-HDLC, independent of the `crc` crate.
fn ref_crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Reference COBS encoder for inputs whose zero-free runs are shorter than 254 bytes.
fn ref_cobs(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    for block in data.split(|&b| b == 0) {
        assert!(block.len() < 254);
        out.push(block.len() as u8 + 1);
        out.extend_from_slice(block);
    }
    out
}

/// Builds a frame by hand: COBS(payload ++ crc_le) ++ 0x00.
fn hand_frame(payload: &[u8], crc: u32) -> Vec<u8> {
    let mut body = payload.to_vec();
    body.extend_from_slice(&crc.to_le_bytes());
    let mut frame = ref_cobs(&body);
    frame.push(0);
    frame
}

fn h(seq: u32, time_us: u64) -> Header {
    Header { seq, time_us }
}

/// Several messages of every variant, with non-trivial and extreme (NaN-free) values.
fn samples() -> Vec<BusMessage> {
    let tiny = f32::from_bits(1); // smallest subnormal
    vec![
        BusMessage::Gyro(GyroSample {
            header: h(1, 20_000),
            omega_payload_body_radps: [0.125, -3.5, 1.0e-7],
            valid: true,
        }),
        BusMessage::Gyro(GyroSample {
            header: h(u32::MAX, u64::MAX),
            omega_payload_body_radps: [f32::MAX, f32::MIN, -0.0],
            valid: false,
        }),
        BusMessage::Attitude(AttitudeSample {
            header: h(7, 140_000),
            euler_canopy_rad: [0.1, -0.2, std::f32::consts::PI],
            omega_canopy_body_radps: [0.01, 0.02, -0.03],
            euler_payload_rad: [-0.0, 0.0, -std::f32::consts::PI],
            omega_payload_body_radps: [tiny, f32::MIN_POSITIVE, f32::EPSILON],
            valid: true,
        }),
        BusMessage::NavFix(NavFix {
            header: h(42, 3_600_000_000),
            position_ned_m: [1234.5, -678.25, -11_000.0],
            velocity_ned_mps: [3.25, -1.5, 4.75],
            latitude_rad: -0.176_278_4,
            longitude_rad: 3.055_2,
            position_sigma_m: 10.0,
            velocity_sigma_mps: 0.1,
            valid: true,
        }),
        BusMessage::NavFix(NavFix {
            header: h(0, 0),
            position_ned_m: [f32::INFINITY, f32::NEG_INFINITY, -0.0],
            velocity_ned_mps: [f32::MAX, -f32::MAX, tiny],
            latitude_rad: f64::MAX,
            longitude_rad: -0.0,
            position_sigma_m: f32::MIN_POSITIVE,
            velocity_sigma_mps: 0.0,
            valid: false,
        }),
        BusMessage::AirData(AirData {
            header: h(99, 1_980_000),
            airspeed_mps: 5.5,
            flight_path_angle_rad: -0.3,
            heading_angle_rad: 2.9,
            angle_of_attack_rad: 0.12,
            sideslip_rad: -0.01,
            valid: true,
        }),
        BusMessage::Motor(MotorTelemetry {
            header: h(123_456, 2_469_120_000),
            pulley_angle_rad: [12.5, -12.5],
            pulley_rate_radps: [0.0, -0.0],
            motor_current_a: [1.25, f32::MAX],
            valid: true,
        }),
        BusMessage::Tick(TickSync {
            header: h(5, 100_000),
            tick: 5,
        }),
        BusMessage::Tick(TickSync {
            header: h(u32::MAX, u64::MAX),
            tick: u64::MAX,
        }),
        BusMessage::Actuator(ActuatorCommand {
            header: h(17, 340_000),
            motor_voltage_v: [12.0, -11.75],
            delta_a_m: 0.05,
            delta_s_m: -0.0,
            valid: true,
        }),
        BusMessage::Telemetry(FswTelemetry {
            header: h(300, 6_000_000),
            mode: FswMode::Ballistic,
            position_ned_m: [10.0, 20.0, -5000.0],
            velocity_ned_mps: [1.0, -2.0, 3.0],
            heading_rad: -1.5,
            airspeed_mps: 6.25,
            delta_a_cmd_m: 0.0,
            delta_a_desired_m: 0.0,
            heading_cmd_rad: 0.0,
            yaw_rate_cmd_radps: 0.0,
            saturated: true,
            line_deflection_desired_m: [0.5, -0.25],
            messages_accepted: 1_000_000,
            messages_rejected: 3,
            nav_fix_stale_ticks: 0,
        }),
        BusMessage::Telemetry(FswTelemetry {
            header: h(1, 20_000),
            mode: FswMode::Init,
            position_ned_m: [-0.0, f32::MIN, f32::MAX],
            velocity_ned_mps: [tiny, -tiny, 0.0],
            heading_rad: f32::NEG_INFINITY,
            airspeed_mps: f32::INFINITY,
            delta_a_cmd_m: -0.0,
            delta_a_desired_m: -0.0,
            heading_cmd_rad: -0.0,
            yaw_rate_cmd_radps: -0.0,
            saturated: true,
            line_deflection_desired_m: [0.5, -0.25],
            messages_accepted: u32::MAX,
            messages_rejected: u32::MAX,
            nav_fix_stale_ticks: u32::MAX,
        }),
        BusMessage::Wheels(WheelTelemetry {
            header: h(7, 70_000),
            wheel_momentum_nms: [1.5, -100.0, 0.0],
            valid: true,
        }),
        BusMessage::PayloadTorque(PayloadTorqueCommand {
            header: h(8, 80_000),
            torque_payload_body_nm: [-36.0, 0.25, f32::MIN_POSITIVE],
            saturated: true,
            psi_desired_rad: -3.1,
            valid: false,
        }),
        BusMessage::Nav(NavTelemetry {
            header: h(9, 90_000),
            position_velocity_covariance: core::array::from_fn(|i| i as f32 * 0.5 - 3.0),
            heading_sigma_rad: 0.017,
            euler_payload_est_rad: [0.01, -0.0366, 3.1],
            omega_payload_filtered_radps: [1e-3, -2e-3, -0.0],
            gyro_bias_est_radps: [4.85e-6; 3],
            filtering: true,
            fix_nis: 5.9,
            samples_rejected: 3,
        }),
        BusMessage::Atmosphere(AtmosphereTelemetry {
            header: h(10, 100_000),
            wind_raw_ned_mps: [0.5, 12.0, -0.1],
            wind_filtered_ned_mps: [0.4, 11.9, 0.0],
            wind_predicted_error_mps: 0.35,
            wind_profile_fit: [25.0, 38.0, 11.0, 1.5707964],
            wind_profile_updates: 6,
            wind_profile_failed_fits: 1,
            wind_profile_samples_rejected: 200,
            wind_samples_rejected: 70_000,
            density_est_kg_m3: 0.21,
            density_sigma_kg_m3: 0.01,
        }),
        BusMessage::Landing(LandingTelemetry {
            header: h(11, 110_000),
            phase: LandingPhase::EnergyManagement,
            retargeted: false,
            retarget_reason: RetargetReason::None,
            target_ne_m: [25_000.0, -8_000.0],
            aim_point_ne_m: [23_100.0, -8_600.0],
            predicted_touchdown_ne_m: [61_000.0, 12_000.0],
            time_to_go_s: 4_321.5,
            distance_to_go_m: 350.0,
            approach_heading_rad: -2.8,
            along_track_error_m: 41_000.0,
            cross_track_error_m: -12.5,
            pattern_center_ne_m: [23_100.0, -8_600.0],
            pattern_radius_m: 366.0,
            trim_airspeed_horizontal_mps: 6.4,
            trim_sink_rate_mps: 3.8,
            ground_wind_ne_mps: [0.3, 1.2],
            plans_done: 4_100,
        }),
        BusMessage::TargetObservation(TargetObservation {
            header: h(12, 6_000_000),
            in_view: true,
            detections: [
                LandmarkDetection {
                    landmark: 0,
                    u_px: 512.25,
                    v_px: 300.5,
                    valid: true,
                },
                LandmarkDetection {
                    landmark: 2,
                    u_px: 0.0,
                    v_px: 1023.75,
                    valid: true,
                },
                LandmarkDetection::default(),
                LandmarkDetection::default(),
            ],
            detection_count: 2,
            quality: 0.93,
            pixel_sigma_px: 1.0,
            valid: true,
        }),
        BusMessage::TargetObservation(TargetObservation {
            header: h(13, 6_500_000),
            pixel_sigma_px: 1.0,
            valid: true,
            ..TargetObservation::default()
        }),
        BusMessage::CameraNav(CameraNavTelemetry {
            header: h(14, 6_700_000),
            observation_seq: 12,
            capture_time_us: 6_500_000,
            accepted: 1,
            rejected: 1,
            innovation_px: [0.75, -2.5],
            nis: 3.25,
            bias_ne_m: [212.5, -301.0],
            bias_covariance_m2: [400.0, -12.5, 380.0],
            updates_accepted: 1_200,
            updates_rejected: 14,
            reacquisitions: 1,
        }),
    ]
}

/// One message per variant with every varint at its longest: the largest encodings.
fn worst_cases() -> Vec<BusMessage> {
    let hd = h(u32::MAX, u64::MAX);
    let f = f32::MAX;
    vec![
        BusMessage::Gyro(GyroSample {
            header: hd,
            omega_payload_body_radps: [f; 3],
            valid: true,
        }),
        BusMessage::Attitude(AttitudeSample {
            header: hd,
            euler_canopy_rad: [f; 3],
            omega_canopy_body_radps: [f; 3],
            euler_payload_rad: [f; 3],
            omega_payload_body_radps: [f; 3],
            valid: true,
        }),
        BusMessage::NavFix(NavFix {
            header: hd,
            position_ned_m: [f; 3],
            velocity_ned_mps: [f; 3],
            latitude_rad: f64::MAX,
            longitude_rad: f64::MAX,
            position_sigma_m: f,
            velocity_sigma_mps: f,
            valid: true,
        }),
        BusMessage::AirData(AirData {
            header: hd,
            airspeed_mps: f,
            flight_path_angle_rad: f,
            heading_angle_rad: f,
            angle_of_attack_rad: f,
            sideslip_rad: f,
            valid: true,
        }),
        BusMessage::Motor(MotorTelemetry {
            header: hd,
            pulley_angle_rad: [f; 2],
            pulley_rate_radps: [f; 2],
            motor_current_a: [f; 2],
            valid: true,
        }),
        BusMessage::Tick(TickSync {
            header: hd,
            tick: u64::MAX,
        }),
        BusMessage::Actuator(ActuatorCommand {
            header: hd,
            motor_voltage_v: [f; 2],
            delta_a_m: f,
            delta_s_m: f,
            valid: true,
        }),
        BusMessage::Telemetry(FswTelemetry {
            header: hd,
            mode: FswMode::Ballistic,
            position_ned_m: [f; 3],
            velocity_ned_mps: [f; 3],
            heading_rad: f,
            airspeed_mps: f,
            delta_a_cmd_m: f,
            delta_a_desired_m: f,
            heading_cmd_rad: f,
            yaw_rate_cmd_radps: f,
            saturated: true,
            line_deflection_desired_m: [0.5, -0.25],
            messages_accepted: u32::MAX,
            messages_rejected: u32::MAX,
            nav_fix_stale_ticks: u32::MAX,
        }),
        BusMessage::Wheels(WheelTelemetry {
            header: hd,
            wheel_momentum_nms: [f; 3],
            valid: true,
        }),
        BusMessage::PayloadTorque(PayloadTorqueCommand {
            header: hd,
            torque_payload_body_nm: [f; 3],
            saturated: true,
            psi_desired_rad: f,
            valid: true,
        }),
        BusMessage::Nav(NavTelemetry {
            header: hd,
            position_velocity_covariance: [f; 21],
            heading_sigma_rad: f,
            euler_payload_est_rad: [f; 3],
            omega_payload_filtered_radps: [f; 3],
            gyro_bias_est_radps: [f; 3],
            filtering: true,
            fix_nis: f,
            samples_rejected: u32::MAX,
        }),
        BusMessage::Atmosphere(AtmosphereTelemetry {
            header: hd,
            wind_raw_ned_mps: [f; 3],
            wind_filtered_ned_mps: [f; 3],
            wind_predicted_error_mps: f,
            wind_profile_fit: [f; 4],
            wind_profile_updates: u32::MAX,
            wind_profile_failed_fits: u32::MAX,
            wind_profile_samples_rejected: u32::MAX,
            wind_samples_rejected: u32::MAX,
            density_est_kg_m3: f,
            density_sigma_kg_m3: f,
        }),
        BusMessage::Landing(LandingTelemetry {
            header: hd,
            phase: LandingPhase::Final,
            retargeted: true,
            retarget_reason: RetargetReason::OutsideFootprint,
            target_ne_m: [f; 2],
            aim_point_ne_m: [f; 2],
            predicted_touchdown_ne_m: [f; 2],
            time_to_go_s: f,
            distance_to_go_m: f,
            approach_heading_rad: f,
            along_track_error_m: f,
            cross_track_error_m: f,
            pattern_center_ne_m: [f; 2],
            pattern_radius_m: f,
            trim_airspeed_horizontal_mps: f,
            trim_sink_rate_mps: f,
            ground_wind_ne_mps: [f; 2],
            plans_done: u32::MAX,
        }),
        BusMessage::TargetObservation(TargetObservation {
            header: hd,
            in_view: true,
            detections: [LandmarkDetection {
                landmark: u8::MAX,
                u_px: f,
                v_px: f,
                valid: true,
            }; MAX_LANDMARKS],
            detection_count: u8::MAX,
            quality: f,
            pixel_sigma_px: f,
            valid: true,
        }),
        BusMessage::CameraNav(CameraNavTelemetry {
            header: hd,
            observation_seq: u32::MAX,
            capture_time_us: u64::MAX,
            accepted: u8::MAX,
            rejected: u8::MAX,
            innovation_px: [f; 2],
            nis: f,
            bias_ne_m: [f; 2],
            bias_covariance_m2: [f; 3],
            updates_accepted: u32::MAX,
            updates_rejected: u32::MAX,
            reacquisitions: u32::MAX,
        }),
    ]
}

/// Stream of `n` frames cycling through the samples with distinct sequence numbers.
fn stream_of(n: usize) -> (Vec<BusMessage>, Vec<u8>) {
    let base = samples();
    let mut msgs = Vec::new();
    let mut stream = Vec::new();
    for i in 0..n {
        let mut m = base[i % base.len()];
        let seq = i as u32;
        match &mut m {
            BusMessage::Gyro(x) => x.header.seq = seq,
            BusMessage::Attitude(x) => x.header.seq = seq,
            BusMessage::NavFix(x) => x.header.seq = seq,
            BusMessage::AirData(x) => x.header.seq = seq,
            BusMessage::Motor(x) => x.header.seq = seq,
            BusMessage::Tick(x) => x.header.seq = seq,
            BusMessage::Actuator(x) => x.header.seq = seq,
            BusMessage::Telemetry(x) => x.header.seq = seq,
            BusMessage::Wheels(x) => x.header.seq = seq,
            BusMessage::PayloadTorque(x) => x.header.seq = seq,
            BusMessage::Nav(x) => x.header.seq = seq,
            BusMessage::Atmosphere(x) => x.header.seq = seq,
            BusMessage::Landing(x) => x.header.seq = seq,
            BusMessage::TargetObservation(x) => x.header.seq = seq,
            BusMessage::CameraNav(x) => x.header.seq = seq,
        }
        stream.extend_from_slice(&frame_of(&m));
        msgs.push(m);
    }
    (msgs, stream)
}

/// Feeds `stream` to a fresh splitter in chunks of `chunk` bytes; returns every item.
fn split_all(stream: &[u8], chunk: usize) -> Vec<Result<BusMessage, DecodeError>> {
    let mut splitter = FrameSplitter::new();
    let mut out = Vec::new();
    for piece in stream.chunks(chunk) {
        out.extend(splitter.push(piece));
    }
    out
}

// ---------------------------------------------------------------------------------------
// Round trip and format
// ---------------------------------------------------------------------------------------

#[test]
fn samples_cover_every_variant() {
    let topics: BTreeSet<Topic> = samples().iter().map(BusMessage::topic).collect();
    assert_eq!(topics.len(), Topic::ALL.len());
    let topics: BTreeSet<Topic> = worst_cases().iter().map(BusMessage::topic).collect();
    assert_eq!(topics.len(), Topic::ALL.len());
}

#[test]
fn round_trip_every_variant() {
    for msg in samples().iter().chain(worst_cases().iter()) {
        let frame = frame_of(msg);
        assert_eq!(decode(&frame), Ok(*msg), "with delimiter: {msg:?}");
        assert_eq!(
            decode(&frame[..frame.len() - 1]),
            Ok(*msg),
            "without delimiter: {msg:?}"
        );
        // Bit-exact: re-encoding gives the same bytes (catches -0.0 vs 0.0, which `==`
        // does not distinguish).
        assert_eq!(frame_of(&decode(&frame).unwrap()), frame);
    }
}

/// The camera's observation: every field and every detection survives the wire, and its
/// postcard layout is the documented one (tag 13, header, in_view, four detections of
/// u8 + 2 f32 + bool, count, quality, σ, valid).
#[test]
fn target_observation_round_trips_field_by_field() {
    let msg = samples()
        .into_iter()
        .find(|m| matches!(m, BusMessage::TargetObservation(o) if o.in_view))
        .unwrap();
    let BusMessage::TargetObservation(sent) = msg else {
        unreachable!()
    };
    let BusMessage::TargetObservation(got) = decode(&frame_of(&msg)).unwrap() else {
        panic!("wrong variant");
    };
    assert_eq!(got, sent);
    assert_eq!(got.detections[1].landmark, 2);
    assert_eq!(got.detections[1].v_px.to_bits(), 1023.75f32.to_bits());
    assert!(!got.detections[2].valid && !got.detections[3].valid);
    let body = postcard::to_allocvec(&msg).unwrap();
    assert_eq!(body[0], 13, "variant tag");
    // seq 12, time 6 000 000 µs (varint 0x80 0x9B 0xEE 0x02), in_view, landmark 0, u = 512.25.
    assert_eq!(&body[1..7], &[12, 0x80, 0x9B, 0xEE, 0x02, 1]);
    assert_eq!(body[7], 0);
    assert_eq!(&body[8..12], &512.25f32.to_le_bytes());
    assert_eq!(body.len(), 1 + 5 + 1 + 4 * 10 + 1 + 4 + 4 + 1);
}

#[test]
fn negative_zero_and_nan_survive_bit_exactly() {
    let nan = f32::from_bits(0x7FC0_1234); // quiet NaN with payload
    let msg = BusMessage::Telemetry(FswTelemetry {
        header: h(9, 180_000),
        mode: FswMode::Init,
        position_ned_m: [nan, -0.0, f32::NAN],
        velocity_ned_mps: [-nan, 1.0, -0.0],
        heading_rad: nan,
        airspeed_mps: f32::NAN,
        delta_a_cmd_m: -0.0,
        delta_a_desired_m: -0.0,
        heading_cmd_rad: -0.0,
        yaw_rate_cmd_radps: -0.0,
        saturated: true,
        line_deflection_desired_m: [0.5, -0.25],
        messages_accepted: 0,
        messages_rejected: 0,
        nav_fix_stale_ticks: 0,
    });
    let BusMessage::Telemetry(t) = decode(&frame_of(&msg)).unwrap() else {
        panic!("wrong variant");
    };
    assert_eq!(t.position_ned_m[0].to_bits(), 0x7FC0_1234);
    assert_eq!(t.position_ned_m[1].to_bits(), 0x8000_0000);
    assert_eq!(t.velocity_ned_mps[0].to_bits(), 0xFFC0_1234);
    assert_eq!(t.velocity_ned_mps[2].to_bits(), 0x8000_0000);
    assert_eq!(t.heading_rad.to_bits(), 0x7FC0_1234);
    assert!(t.airspeed_mps.is_nan());
    assert_eq!(t.delta_a_cmd_m.to_bits(), 0x8000_0000);
}

#[test]
fn frame_matches_independent_construction() {
    // CRC-32/ISO-HDLC check value.
    assert_eq!(ref_crc32(b"123456789"), 0xCBF4_3926);
    for msg in samples().iter().chain(worst_cases().iter()) {
        let payload = postcard::to_allocvec(msg).unwrap();
        let expected = hand_frame(&payload, ref_crc32(&payload));
        assert_eq!(frame_of(msg), expected, "{msg:?}");
        assert_eq!(expected.len(), payload.len() + FRAME_OVERHEAD);
    }
}

#[test]
fn frame_has_single_zero_at_end() {
    for msg in samples().iter().chain(worst_cases().iter()) {
        let frame = frame_of(msg);
        assert_eq!(frame.last(), Some(&0));
        assert_eq!(frame.iter().filter(|&&b| b == 0).count(), 1, "{msg:?}");
    }
}

#[test]
fn tick_frame_golden_bytes() {
    // Tick is variant 5; header seq 1, time 20_000 (varint 0xA0 0x9C 0x01); tick 1.
    let msg = BusMessage::Tick(TickSync {
        header: h(1, 20_000),
        tick: 1,
    });
    let payload = [5u8, 1, 0xA0, 0x9C, 0x01, 1];
    assert_eq!(postcard::to_allocvec(&msg).unwrap(), payload);
    let crc = ref_crc32(&payload).to_le_bytes();
    // No zero in payload or CRC here, so COBS is one block: code byte = len + 1.
    assert!(!crc.contains(&0));
    let mut expected = vec![(payload.len() + CRC_LEN + 1) as u8];
    expected.extend_from_slice(&payload);
    expected.extend_from_slice(&crc);
    expected.push(0);
    assert_eq!(frame_of(&msg), expected);
}

// ---------------------------------------------------------------------------------------
// Size bound
// ---------------------------------------------------------------------------------------

#[test]
fn max_frame_len_bound_holds_and_is_tight() {
    // Postcard worst case per variant: 1 tag byte + header (5 + 10) + fields.
    let expected_postcard = [
        (Topic::Gyro, 1 + 15 + 12 + 1),
        (Topic::Attitude, 1 + 15 + 48 + 1),
        (Topic::NavFix, 1 + 15 + 24 + 16 + 8 + 1),
        (Topic::AirData, 1 + 15 + 20 + 1),
        (Topic::Motor, 1 + 15 + 24 + 1),
        (Topic::Tick, 1 + 15 + 10),
        (Topic::Actuator, 1 + 15 + 16 + 1),
        (Topic::Telemetry, 1 + 15 + 1 + 48 + 1 + 8 + 15),
        (Topic::Wheels, 1 + 15 + 12 + 1),
        (Topic::PayloadTorque, 1 + 15 + 12 + 4 + 2),
        (Topic::Nav, 1 + 15 + 84 + 4 + 36 + 1 + 4 + 5),
        (Topic::Atmosphere, 1 + 15 + 24 + 4 + 16 + 4 * 5 + 8),
        (Topic::Landing, 1 + 15 + 3 + 24 + 20 + 8 + 4 + 16 + 5),
        (Topic::TargetObservation, 1 + 15 + 1 + 4 * (1 + 8 + 1) + 1 + 8 + 1),
        (Topic::CameraNav, 1 + 15 + 5 + 10 + 2 + 8 + 4 + 8 + 12 + 15),
    ];
    let mut longest = 0;
    for (msg, (topic, len)) in worst_cases().iter().zip(expected_postcard) {
        assert_eq!(msg.topic(), topic);
        let postcard_len = postcard::to_allocvec(msg).unwrap().len();
        assert_eq!(postcard_len, len, "{topic:?}");
        let frame_len = frame_of(msg).len();
        assert_eq!(frame_len, postcard_len + FRAME_OVERHEAD, "{topic:?}");
        assert!(frame_len <= MAX_FRAME_LEN, "{topic:?}: {frame_len} > {MAX_FRAME_LEN}");
        longest = longest.max(frame_len);
    }
    assert_eq!(MAX_MESSAGE_LEN, 150);
    assert_eq!(FRAME_OVERHEAD, 6);
    assert_eq!(MAX_FRAME_LEN, 156);
    assert_eq!(longest, MAX_FRAME_LEN, "bound is tight");
    // Ordinary samples never exceed the bound either.
    for msg in samples() {
        assert!(frame_of(&msg).len() <= MAX_FRAME_LEN);
    }
}

#[test]
fn encode_into_small_buffer_fails_cleanly() {
    for msg in samples().iter().chain(worst_cases().iter()) {
        let need = frame_of(msg).len();
        for len in 0..need {
            let mut buf = vec![0u8; len];
            assert_eq!(encode(msg, &mut buf), Err(EncodeError::BufferTooSmall), "len {len}");
        }
        let mut buf = vec![0u8; need];
        assert_eq!(encode(msg, &mut buf).unwrap().len(), need);
        // A larger buffer is fine; only a prefix is used.
        let mut buf = vec![0xAAu8; MAX_FRAME_LEN + 10];
        let frame = encode(msg, &mut buf).unwrap().to_vec();
        assert_eq!(frame, frame_of(msg));
        assert!(buf[need..].iter().all(|&b| b == 0xAA));
    }
}

// ---------------------------------------------------------------------------------------
// Corruption
// ---------------------------------------------------------------------------------------

#[test]
fn every_single_bit_flip_is_rejected() {
    let mut checked = 0;
    for msg in samples().iter().chain(worst_cases().iter()) {
        let frame = frame_of(msg);
        for bit in 0..frame.len() * 8 {
            let mut bad = frame.clone();
            bad[bit / 8] ^= 1 << (bit % 8);
            let result = decode(&bad);
            assert!(result.is_err(), "bit {bit} of {msg:?} decoded to {result:?}");
            checked += 1;
        }
    }
    assert!(checked > 5000);
}

#[test]
fn every_double_bit_flip_is_rejected() {
    for msg in [samples()[3], worst_cases()[7]] {
        let frame = frame_of(&msg);
        let bits = frame.len() * 8;
        for a in 0..bits {
            for b in a + 1..bits {
                let mut bad = frame.clone();
                bad[a / 8] ^= 1 << (a % 8);
                bad[b / 8] ^= 1 << (b % 8);
                assert!(decode(&bad).is_err(), "bits {a},{b} of {msg:?}");
            }
        }
    }
}

#[test]
fn zero_byte_inside_frame_is_a_cobs_error() {
    for msg in samples().iter().chain(worst_cases().iter()) {
        let frame = frame_of(msg);
        for pos in 0..frame.len() - 1 {
            let mut bad = frame.clone();
            bad[pos] = 0;
            assert_eq!(decode(&bad), Err(DecodeError::Cobs), "pos {pos} of {msg:?}");
        }
    }
}

#[test]
fn every_truncation_is_rejected() {
    for msg in samples().iter().chain(worst_cases().iter()) {
        let frame = frame_of(msg);
        let encoded_len = frame.len() - 1;
        for len in 0..encoded_len {
            let prefix = &frame[..len];
            assert!(decode(prefix).is_err(), "prefix {len} of {msg:?}");
            // As a receiver sees it when a frame is cut off and the next delimiter arrives.
            let mut cut = prefix.to_vec();
            cut.push(0);
            assert!(decode(&cut).is_err(), "prefix {len} + 0x00 of {msg:?}");
        }
        assert_eq!(decode(&frame[..encoded_len]), Ok(*msg));
    }
}

#[test]
fn random_byte_strings_never_panic_and_are_rejected() {
    let mut rng = Rng::new(0x7174_414E_2025);
    let mut accepted = 0;
    let mut kinds = BTreeSet::new();
    for _ in 0..100_000 {
        let len = rng.below(300);
        let bytes = rng.bytes(len);
        match decode(&bytes) {
            Ok(_) => accepted += 1,
            Err(e) => {
                kinds.insert(format!("{e:?}").split([' ', '{']).next().unwrap().to_owned());
            }
        }
    }
    assert_eq!(accepted, 0);
    // Mostly rejected by length or COBS, but every layer up to the CRC must be reached.
    for kind in ["Empty", "TooLong", "Cobs", "TooShort", "Crc"] {
        assert!(kinds.contains(kind), "{kind} never hit: {kinds:?}");
    }
}

#[test]
fn random_zero_free_strings_are_rejected() {
    // Zero-free strings get past the delimiter/COBS zero check far more often.
    let mut rng = Rng::new(42);
    for _ in 0..100_000 {
        let len = rng.below(MAX_FRAME_LEN + 2);
        let bytes: Vec<u8> = (0..len).map(|_| rng.byte().max(1)).collect();
        assert!(decode(&bytes).is_err(), "{bytes:02x?}");
    }
}

#[test]
fn random_bodies_with_valid_crc_never_panic() {
    // Reaches the postcard layer: random payloads behind a correct CRC. Some may be valid
    // messages. postcard accepts non-canonical varints (e.g. 0xC2 0x00 for 66), so a
    // decoded body need not re-encode to the same bytes; it must re-encode to a canonical
    // body that is a fixed point of decode → encode.
    let mut rng = Rng::new(0xDEAD_BEEF);
    let mut postcard_errors = 0;
    let mut ok = 0;
    for i in 0..100_000 {
        let len = rng.below(MAX_MESSAGE_LEN + 4);
        let mut payload = rng.bytes(len);
        if let Some(tag) = payload.first_mut() {
            // Bias towards valid variant tags so deeper fields get exercised.
            if i % 2 == 0 {
                *tag %= 8;
            }
        }
        let frame = hand_frame(&payload, ref_crc32(&payload));
        match decode(&frame) {
            Ok(msg) => {
                ok += 1;
                let canonical = postcard::to_allocvec(&msg).unwrap();
                assert!(canonical.len() <= payload.len());
                let again: BusMessage = postcard::from_bytes(&canonical).unwrap();
                assert_eq!(postcard::to_allocvec(&again).unwrap(), canonical);
            }
            Err(DecodeError::Postcard | DecodeError::TrailingBytes) => postcard_errors += 1,
            Err(DecodeError::TooLong) => assert!(frame.len() > MAX_FRAME_LEN),
            Err(e) => panic!("unexpected {e:?} for a well-formed frame"),
        }
    }
    assert!(postcard_errors > 50_000);
    let _ = ok;
}

#[test]
fn decode_error_kinds() {
    assert_eq!(decode(&[]), Err(DecodeError::Empty));
    assert_eq!(decode(&[0]), Err(DecodeError::Empty));
    assert_eq!(decode(&[0x55; MAX_FRAME_LEN]), Err(DecodeError::TooLong));
    let mut long = vec![0x55; MAX_FRAME_LEN];
    long.push(0);
    assert_eq!(decode(&long), Err(DecodeError::TooLong));
    // Zero inside; code byte pointing past the end; zero code byte.
    assert_eq!(decode(&[0x03, 0x11, 0x00, 0x22, 0x00]), Err(DecodeError::Cobs));
    assert_eq!(decode(&[0x05, 0x11, 0x22]), Err(DecodeError::Cobs));
    assert_eq!(decode(&[0x00, 0x00]), Err(DecodeError::Cobs));
    // Three empty blocks decode to two zero bytes: shorter than a CRC.
    assert_eq!(decode(&[0x01, 0x01, 0x01]), Err(DecodeError::TooShort));

    let msg = samples()[0];
    let payload = postcard::to_allocvec(&msg).unwrap();
    let good = ref_crc32(&payload);
    assert_eq!(
        decode(&hand_frame(&payload, good ^ 0x8000_0000)),
        Err(DecodeError::Crc {
            received: good ^ 0x8000_0000,
            computed: good
        })
    );
    // Unknown variant tag 200 behind a valid CRC.
    assert_eq!(
        decode(&hand_frame(&[200, 1, 1], ref_crc32(&[200, 1, 1]))),
        Err(DecodeError::Postcard)
    );
    // bool must be 0 or 1.
    let mut bad_bool = payload.clone();
    *bad_bool.last_mut().unwrap() = 2;
    assert_eq!(
        decode(&hand_frame(&bad_bool, ref_crc32(&bad_bool))),
        Err(DecodeError::Postcard)
    );
    let mut trailing = payload.clone();
    trailing.push(0x77);
    assert_eq!(
        decode(&hand_frame(&trailing, ref_crc32(&trailing))),
        Err(DecodeError::TrailingBytes)
    );
    // Two delimiters: only one is stripped, the other is a zero inside the frame.
    let mut doubled = frame_of(&msg);
    doubled.push(0);
    assert_eq!(decode(&doubled), Err(DecodeError::Cobs));
}

#[test]
fn error_display_is_human_readable() {
    assert_eq!(DecodeError::Empty.to_string(), "empty frame");
    assert!(DecodeError::TooLong.to_string().contains("156 bytes"));
    assert!(DecodeError::Cobs.to_string().contains("COBS"));
    assert!(DecodeError::TooShort.to_string().contains("CRC"));
    assert_eq!(
        DecodeError::Crc {
            received: 0x1234_abcd,
            computed: 0xdead_beef
        }
        .to_string(),
        "CRC-32 mismatch: frame carries 0x1234abcd, body hashes to 0xdeadbeef"
    );
    assert!(DecodeError::Postcard.to_string().contains("postcard"));
    assert!(DecodeError::TrailingBytes.to_string().contains("left over"));
    assert!(EncodeError::BufferTooSmall.to_string().contains("156 bytes"));
    assert!(EncodeError::Postcard.to_string().contains("150 bytes"));
    // Usable as std errors.
    let _: Box<dyn std::error::Error> = Box::new(DecodeError::Cobs);
    let _: Box<dyn std::error::Error> = Box::new(EncodeError::BufferTooSmall);
}

// ---------------------------------------------------------------------------------------
// Stream splitting
// ---------------------------------------------------------------------------------------

#[test]
fn splitter_yields_same_messages_for_every_chunk_size() {
    let (msgs, stream) = stream_of(300);
    let expected: Vec<Result<BusMessage, DecodeError>> = msgs.into_iter().map(Ok).collect();
    for chunk in 1..=64 {
        assert_eq!(split_all(&stream, chunk), expected, "chunk size {chunk}");
    }
    assert_eq!(split_all(&stream, stream.len()), expected, "one push");
}

#[test]
fn splitter_raw_frames_are_frames_without_delimiter() {
    let (msgs, stream) = stream_of(40);
    for chunk in [1, 7, 95, 96, 1000] {
        let mut splitter = FrameSplitter::new();
        let mut frames = Vec::new();
        for piece in stream.chunks(chunk) {
            let mut it = splitter.push(piece);
            while let Some(f) = it.next_frame() {
                frames.push(f.unwrap().to_vec());
            }
        }
        assert_eq!(frames.len(), msgs.len());
        for (frame, msg) in frames.iter().zip(&msgs) {
            let full = frame_of(msg);
            assert_eq!(frame[..], full[..full.len() - 1]);
        }
        assert_eq!(splitter.buffered_len(), 0);
    }
}

#[test]
fn splitter_buffers_partial_frame_across_pushes() {
    let msg = samples()[3];
    let frame = frame_of(&msg);
    let mut splitter = FrameSplitter::new();
    assert_eq!(splitter.push(&frame[..10]).count(), 0);
    assert_eq!(splitter.buffered_len(), 10);
    assert_eq!(splitter.push(&frame[10..20]).count(), 0);
    assert_eq!(splitter.buffered_len(), 20);
    assert_eq!(splitter.push(&frame[20..]).collect::<Vec<_>>(), vec![Ok(msg)]);
    assert_eq!(splitter.buffered_len(), 0);
    // reset drops a partial frame.
    assert_eq!(splitter.push(&frame[..10]).count(), 0);
    splitter.reset();
    assert_eq!(splitter.buffered_len(), 0);
    assert_eq!(splitter.push(&frame).collect::<Vec<_>>(), vec![Ok(msg)]);
}

#[test]
fn splitter_skips_extra_delimiters() {
    let (msgs, frames) = stream_of(20);
    let mut stream = vec![0, 0, 0];
    let mut start = 0;
    for (i, _) in frames.iter().enumerate().filter(|(_, &b)| b == 0) {
        stream.extend_from_slice(&frames[start..=i]);
        stream.extend_from_slice(&[0, 0]);
        start = i + 1;
    }
    let expected: Vec<_> = msgs.into_iter().map(Ok).collect();
    for chunk in 1..=64 {
        assert_eq!(split_all(&stream, chunk), expected, "chunk size {chunk}");
    }
}

#[test]
fn splitter_reports_overlong_run_once_and_resyncs() {
    let (msgs, frames) = stream_of(5);
    for run in [MAX_FRAME_LEN, MAX_FRAME_LEN + 1, 3 * MAX_FRAME_LEN + 17, 5000] {
        // frames, overlong garbage run, delimiter, frames again
        let mut stream = frames.clone();
        stream.extend(std::iter::repeat_n(0x55u8, run));
        stream.push(0);
        stream.extend_from_slice(&frames);
        let mut expected: Vec<_> = msgs.iter().copied().map(Ok).collect();
        expected.push(Err(DecodeError::TooLong));
        expected.extend(msgs.iter().copied().map(Ok));
        for chunk in (1..=64).chain([run, stream.len()]) {
            assert_eq!(split_all(&stream, chunk), expected, "run {run}, chunk {chunk}");
        }
    }
}

#[test]
fn splitter_accepts_longest_allowed_run() {
    // MAX_FRAME_LEN - 1 bytes + delimiter is a frame of the maximum length: it is passed on
    // (and fails to decode for other reasons), not reported as overlong.
    let mut stream = vec![0x55u8; MAX_FRAME_LEN - 1];
    stream.push(0);
    for chunk in 1..=64 {
        let mut splitter = FrameSplitter::new();
        let mut lens = Vec::new();
        for piece in stream.chunks(chunk) {
            let mut it = splitter.push(piece);
            while let Some(f) = it.next_frame() {
                lens.push(f.unwrap().len());
            }
        }
        assert_eq!(lens, vec![MAX_FRAME_LEN - 1], "chunk {chunk}");
    }
    let items = split_all(&stream, 5);
    assert_eq!(items.len(), 1);
    assert!(matches!(items[0], Err(e) if e != DecodeError::TooLong));
}

#[test]
fn splitter_resyncs_after_corrupted_frame() {
    let (msgs, _) = stream_of(6);
    let mut stream = Vec::new();
    for (i, m) in msgs.iter().enumerate() {
        let mut f = frame_of(m);
        if i == 2 {
            f[5] ^= 0x10;
        }
        if i == 4 {
            f.truncate(f.len() / 2); // cut off: runs into the next frame
        }
        stream.extend_from_slice(&f);
    }
    for chunk in 1..=64 {
        let items = split_all(&stream, chunk);
        assert_eq!(items.len(), 5, "chunk {chunk}");
        assert_eq!(items[0], Ok(msgs[0]));
        assert_eq!(items[1], Ok(msgs[1]));
        assert!(items[2].is_err());
        assert_eq!(items[3], Ok(msgs[3]));
        assert!(items[4].is_err()); // frame 4's head glued to frame 5
    }
}

#[test]
fn splitter_on_random_stream_never_panics() {
    let mut rng = Rng::new(7);
    let mut splitter = FrameSplitter::new();
    let mut items = 0;
    for _ in 0..20_000 {
        let len = rng.below(200);
        // Few zeros, so long runs (and overflows) happen.
        let piece: Vec<u8> = (0..len)
            .map(|_| if rng.below(150) == 0 { 0 } else { rng.byte().max(1) })
            .collect();
        let mut it = splitter.push(&piece);
        while let Some(f) = it.next_frame() {
            if let Ok(f) = f {
                assert!(!f.is_empty() && f.len() < MAX_FRAME_LEN);
                assert!(!f.contains(&0));
                assert!(decode(f).is_err());
            }
            items += 1;
        }
        assert!(splitter.buffered_len() < MAX_FRAME_LEN);
    }
    assert!(items > 1000);
}

// ---------------------------------------------------------------------------------------
// Rates
// ---------------------------------------------------------------------------------------

#[test]
fn rate_constants_are_consistent() {
    assert_eq!(rates::FSW_DT_US * u64::from(rates::FSW_RATE_HZ), 1_000_000);
    assert!((rates::FSW_DT_S * f64::from(rates::FSW_RATE_HZ) - 1.0).abs() < 1e-12);
    assert_eq!(
        rates::PLANT_RATE_HZ,
        rates::FSW_RATE_HZ * rates::PLANT_SUBSTEPS_PER_TICK
    );
    assert_eq!(
        rates::PLANT_FAST_LOOP_RATE_HZ,
        rates::FSW_RATE_HZ * rates::ATTITUDE_SUBTICKS_PER_TICK * rates::PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK
    );
    for rate in [
        rates::GYRO_RATE_HZ,
        rates::ATTITUDE_RATE_HZ,
        rates::NAV_FIX_RATE_HZ,
        rates::AIR_DATA_RATE_HZ,
        rates::MOTOR_TELEMETRY_RATE_HZ,
        rates::ACTUATOR_COMMAND_RATE_HZ,
        rates::FSW_TELEMETRY_RATE_HZ,
        rates::TRUTH_LOG_RATE_HZ,
        rates::TARGET_CAMERA_RATE_HZ,
    ] {
        assert_eq!(rates::FSW_RATE_HZ % rate, 0, "{rate} Hz");
        assert_eq!(rates::ticks_per_sample(rate) * rate, rates::FSW_RATE_HZ);
    }
}
