//! Every rate of the system, in one place.
//!
//! The fsw tick is the lockstep unit: the plant integrates `PLANT_SUBSTEPS_PER_TICK`
//! fixed steps per fsw tick (with the fast payload attitude loop,
//! `PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK` per attitude sub-tick) and every sensor rate
//! divides the fsw rate.

/// \[Hz\] Flight-software tick rate (guidance, control, estimation run once per tick).
/// 100 Hz makes the thesis' yaw-rate bandwidth ω_r = 100 rad/s a deadbeat discrete
/// loop (ω_r·Δt = 1; above 1 the discrete loop overshoots, at 2 it oscillates).
pub const FSW_RATE_HZ: u32 = 100;
/// \[s\] Flight-software tick period.
pub const FSW_DT_S: f64 = 1.0 / FSW_RATE_HZ as f64;
/// \[µs\] Flight-software tick period.
pub const FSW_DT_US: u64 = 1_000_000 / FSW_RATE_HZ as u64;
/// Plant integration steps per fsw tick (plant step = `FSW_DT_S / PLANT_SUBSTEPS_PER_TICK`).
/// One RK4 step of 10 ms: the 9-DOF model's fastest eigenvalue (−34 rad/s) and the
/// motors' (−71 rad/s) give |λ|·h ≤ 0.71, inside RK4's stability boundary (2.8), and
/// halving the step moves no summary figure of the thesis scenarios by 0.1 % except those
/// near zero (docs/architecture.md, "How a run works").
pub const PLANT_SUBSTEPS_PER_TICK: u32 = 1;
/// \[Hz\] Plant fixed-step integration rate.
pub const PLANT_RATE_HZ: u32 = FSW_RATE_HZ * PLANT_SUBSTEPS_PER_TICK;
/// \[Hz\] Payload gyro sample rate.
pub const GYRO_RATE_HZ: u32 = 100;
/// \[Hz\] Rate of the fast payload attitude loop (`[fsw.attitude] fast_loop = true`): the
/// plant samples the payload gyro and the fsw answers with a payload torque at this rate,
/// on `ATTITUDE_SUBTICKS_PER_TICK − 1` attitude sub-ticks between two fsw ticks (each
/// closed by its own `TickSync`, whose time is not a multiple of `FSW_DT_US`). The plant
/// then steps at this rate (`PLANT_FAST_LOOP_RATE_HZ`), so every plant step flies a fresh
/// torque: at 100 Hz a gust kick grows the payload rate for a whole tick before the law
/// can answer it.
pub const ATTITUDE_FAST_RATE_HZ: u32 = 200;
/// Attitude-loop periods per fsw tick in the fast loop (the first is the fsw tick itself).
pub const ATTITUDE_SUBTICKS_PER_TICK: u32 = ATTITUDE_FAST_RATE_HZ / FSW_RATE_HZ;
/// \[µs\] Period of the fast payload attitude loop.
pub const ATTITUDE_FAST_DT_US: u64 = 1_000_000 / ATTITUDE_FAST_RATE_HZ as u64;
/// Plant integration steps per attitude sub-tick in the fast loop.
pub const PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK: u32 = 1;
/// \[Hz\] Plant fixed-step integration rate with the fast payload attitude loop.
pub const PLANT_FAST_LOOP_RATE_HZ: u32 = ATTITUDE_FAST_RATE_HZ * PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK;
/// \[Hz\] Canopy and payload attitude/rate sample rate.
pub const ATTITUDE_RATE_HZ: u32 = 100;
/// \[Hz\] Navigation fix (position, ground velocity) rate.
pub const NAV_FIX_RATE_HZ: u32 = 10;
/// \[Hz\] Air-data (airspeed, flight-path and heading angles) rate.
pub const AIR_DATA_RATE_HZ: u32 = 50;
/// \[Hz\] Motor telemetry (pulley angle, current) rate.
pub const MOTOR_TELEMETRY_RATE_HZ: u32 = 100;
/// \[Hz\] Reaction-wheel telemetry (wheel momenta) rate.
pub const WHEEL_TELEMETRY_RATE_HZ: u32 = 100;
/// \[Hz\] Actuator command rate (one per fsw tick).
pub const ACTUATOR_COMMAND_RATE_HZ: u32 = FSW_RATE_HZ;
/// \[Hz\] Flight-software telemetry rate (one per fsw tick).
pub const FSW_TELEMETRY_RATE_HZ: u32 = FSW_RATE_HZ;
/// \[Hz\] Navigation-filter telemetry rate (`NavTelemetry`: covariance, payload attitude
/// estimate, gyro bias). The filter runs every tick; its covariance changes on the time
/// scale of the 10 Hz fix, so a tenth of the ticks carry it.
pub const NAV_TELEMETRY_RATE_HZ: u32 = 10;
/// \[Hz\] Atmosphere-estimation telemetry rate (`AtmosphereTelemetry`: wind, its forward
/// prediction, density). The estimators run every tick; the filtered wind has a 0.1 Hz
/// cut-off and the density filter a time scale of minutes.
pub const ATMOSPHERE_TELEMETRY_RATE_HZ: u32 = 10;
/// \[Hz\] Landing-planner telemetry rate (`LandingTelemetry`, mode `landing_site` only):
/// the planner replans at 1 Hz and its commands change on the time scale of turns.
pub const LANDING_TELEMETRY_RATE_HZ: u32 = 10;
/// \[Hz\] Payload camera frame rate (`TargetObservation`, only when `[plant.target_camera]
/// enabled`): frames are captured on the ticks due at this rate and delivered the camera's
/// latency later, stamped with their capture time.
pub const TARGET_CAMERA_RATE_HZ: u32 = 2;
/// \[Hz\] Rate at which the SIL records plant truth to the log.
pub const TRUTH_LOG_RATE_HZ: u32 = 10;

/// \[Hz\] Rate of the JSON mirrors of the fsw messages in a SIL log (for Foxglove; the
/// postcard channels hold every message).
pub const JSON_LOG_RATE_HZ: u32 = 5;
/// \[Hz\] Rate of the `foxglove.LocationFix` channel of a SIL log.
pub const LOCATION_LOG_RATE_HZ: u32 = 1;

/// Number of fsw ticks between two samples of a stream at `rate_hz`.
/// `rate_hz` must divide [`FSW_RATE_HZ`] (checked at compile time below for every rate).
#[must_use]
pub const fn ticks_per_sample(rate_hz: u32) -> u32 {
    FSW_RATE_HZ / rate_hz
}

/// Whether a stream at `rate_hz` has a sample at the tick starting at `time_us` (samples
/// fall on the ticks whose time is a multiple of the stream's period, starting at 0).
#[must_use]
pub const fn is_due(time_us: u64, rate_hz: u32) -> bool {
    time_us.is_multiple_of(1_000_000 / rate_hz as u64)
}

const _: () = {
    assert!(PLANT_RATE_HZ.is_multiple_of(FSW_RATE_HZ));
    assert!(ATTITUDE_FAST_RATE_HZ.is_multiple_of(FSW_RATE_HZ));
    assert!(PLANT_FAST_LOOP_RATE_HZ.is_multiple_of(PLANT_RATE_HZ));
    assert!(1_000_000 % ATTITUDE_FAST_RATE_HZ == 0);
    assert!(FSW_RATE_HZ.is_multiple_of(GYRO_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(ATTITUDE_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(NAV_FIX_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(AIR_DATA_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(MOTOR_TELEMETRY_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(WHEEL_TELEMETRY_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(TRUTH_LOG_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(NAV_TELEMETRY_RATE_HZ));
    assert!(TRUTH_LOG_RATE_HZ.is_multiple_of(JSON_LOG_RATE_HZ));
    assert!(TRUTH_LOG_RATE_HZ.is_multiple_of(LOCATION_LOG_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(ATMOSPHERE_TELEMETRY_RATE_HZ));
    assert!(FSW_RATE_HZ.is_multiple_of(TARGET_CAMERA_RATE_HZ));
    assert!(1_000_000 % TARGET_CAMERA_RATE_HZ == 0);
    assert!(
        NAV_TELEMETRY_RATE_HZ.is_multiple_of(TRUTH_LOG_RATE_HZ)
            || TRUTH_LOG_RATE_HZ.is_multiple_of(NAV_TELEMETRY_RATE_HZ)
    );
};
