//! The size bound of the wire format: the largest postcard encoding of every message,
//! computed from its fields, and a compile-time tripwire that fails when a message changes.

use crate::{
    ActuatorCommand, AirData, AtmosphereTelemetry, AttitudeSample, BusMessage, CameraNavTelemetry, FswMode,
    FswTelemetry, GyroSample, Header, LandingPhase, LandingTelemetry, MotorTelemetry, NavFix, NavTelemetry,
    PayloadTorqueCommand, RetargetReason, TargetObservation, TickSync, WheelTelemetry, MAX_LANDMARKS,
};

// ---------------------------------------------------------------------------------------
// Size bound
// ---------------------------------------------------------------------------------------
//
// postcard encodes: u8 as 1 raw byte, u32 as a varint (at most 5 bytes), u64 as a varint (at most 10),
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
const U8: usize = 1;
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
const PAYLOAD_TORQUE: usize = HEADER + 3 * F32 + BOOL + F32 + BOOL;
const NAV: usize = HEADER + 21 * F32 + F32 + 3 * 3 * F32 + BOOL + F32 + VARINT_U32;
const ATMOSPHERE: usize = HEADER + 3 * F32 + 3 * F32 + F32 + 4 * F32 + 4 * VARINT_U32 + 2 * F32;
const LANDING: usize =
    HEADER + TAG + BOOL + TAG + 3 * 2 * F32 + 5 * F32 + 2 * F32 + F32 + 2 * F32 + 2 * F32 + VARINT_U32;
const LANDMARK_DETECTION: usize = U8 + 2 * F32 + BOOL;
const TARGET_OBSERVATION: usize = HEADER + BOOL + MAX_LANDMARKS * LANDMARK_DETECTION + U8 + 2 * F32 + BOOL;
const CAMERA_NAV: usize =
    HEADER + VARINT_U32 + VARINT_U64 + 2 * U8 + 2 * F32 + F32 + 2 * F32 + 3 * F32 + 3 * VARINT_U32;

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
        LANDING,
        TARGET_OBSERVATION,
        CAMERA_NAV,
    ]);

/// Length of the CRC-32 appended to the postcard body, in bytes.
pub const CRC_LEN: usize = 4;

/// Largest decoded frame body: postcard bytes plus CRC.
pub(super) const MAX_BODY_LEN: usize = MAX_MESSAGE_LEN + CRC_LEN;

/// Worst-case COBS output length for `n` input bytes (one code byte per started block of
/// 254 bytes, as this module's encoder produces).
const fn cobs_max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// Largest encoded frame, delimiter included, in bytes: COBS of the largest body
/// ([`MAX_MESSAGE_LEN`] + [`CRC_LEN`]) plus the `0x00` delimiter. A buffer of this size
/// always suffices for [`encode`](super::encode).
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
            psi_desired_rad,
            valid,
        }) => {
            header(h);
            let _: (&[f32; 3], &bool, &f32, &bool) = (torque_payload_body_nm, saturated, psi_desired_rad, valid);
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
        BusMessage::Landing(LandingTelemetry {
            header: h,
            phase,
            retargeted,
            retarget_reason,
            target_ne_m,
            aim_point_ne_m,
            predicted_touchdown_ne_m,
            time_to_go_s,
            distance_to_go_m,
            approach_heading_rad,
            along_track_error_m,
            cross_track_error_m,
            pattern_center_ne_m,
            pattern_radius_m,
            trim_airspeed_horizontal_mps,
            trim_sink_rate_mps,
            ground_wind_ne_mps,
            plans_done,
        }) => {
            header(h);
            // Both enums stay 1 byte while they have fewer than 128 (unit) variants.
            let _: (&LandingPhase, &bool, &RetargetReason) = (phase, retargeted, retarget_reason);
            let _: (&[f32; 2], &[f32; 2], &[f32; 2]) = (target_ne_m, aim_point_ne_m, predicted_touchdown_ne_m);
            let _: (&f32, &f32, &f32, &f32, &f32) = (
                time_to_go_s,
                distance_to_go_m,
                approach_heading_rad,
                along_track_error_m,
                cross_track_error_m,
            );
            let _: (&[f32; 2], &f32, &u32) = (pattern_center_ne_m, pattern_radius_m, plans_done);
            let _: (&f32, &f32, &[f32; 2]) = (trim_airspeed_horizontal_mps, trim_sink_rate_mps, ground_wind_ne_mps);
        }
        BusMessage::TargetObservation(TargetObservation {
            header: h,
            in_view,
            detections,
            detection_count,
            quality,
            pixel_sigma_px,
            valid,
        }) => {
            header(h);
            let _: (&bool, &u8, &f32, &f32, &bool) = (in_view, detection_count, quality, pixel_sigma_px, valid);
            for d in detections {
                let crate::LandmarkDetection {
                    landmark,
                    u_px,
                    v_px,
                    valid,
                } = d;
                let _: (&u8, &f32, &f32, &bool) = (landmark, u_px, v_px, valid);
            }
            let _: &[crate::LandmarkDetection; MAX_LANDMARKS] = detections;
        }
        BusMessage::CameraNav(CameraNavTelemetry {
            header: h,
            observation_seq,
            capture_time_us,
            accepted,
            rejected,
            innovation_px,
            nis,
            bias_ne_m,
            bias_covariance_m2,
            updates_accepted,
            updates_rejected,
            reacquisitions,
        }) => {
            header(h);
            let _: (&u32, &u64, &u8, &u8) = (observation_seq, capture_time_us, accepted, rejected);
            let _: (&[f32; 2], &f32, &[f32; 2], &[f32; 3]) = (innovation_px, nis, bias_ne_m, bias_covariance_m2);
            let _: (&u32, &u32, &u32) = (updates_accepted, updates_rejected, reacquisitions);
        }
    }
}
