//! The landing target given as latitude/longitude (`[fsw.guidance.landing]
//! target_latitude_deg`, `target_longitude_deg`), resolved on the ground to the
//! `target_north_m` / `target_east_m` the fsw flies.
//!
//! **Geodesy.** The plant's, in one place: the sphere of radius
//! `[plant.environment] planet_radius_m` (Titan's by default), and the local map by which
//! the plant moves latitude/longitude with a North/East displacement (plant/src/sensors.rs,
//! 9.56–9.57 for a small step): λ = λ₀ + n / r, l = l₀ + e / (r·cos λ₀), taken at the
//! surface (r = R, the frame of the release point's surface projection) and inverted:
//! n = R·(λ − λ₀), e = R·cos λ₀·(l − l₀), the longitude difference wrapped to ±180°.
//! λ₀, l₀ are the release point's `[initial] latitude_deg` / `longitude_deg`.
//!
//! The plant integrates latitude/longitude with the ground velocity over r = R + h, while
//! the NED position integrates it flat: a flight's touchdown latitude/longitude and its
//! NED position differ by about h̄/R of the distance flown (≈ 190 m over the 25 km of
//! `landing_site`, most of it flown high), so a target given by latitude/longitude and
//! reached exactly in NED is missed by that much in latitude/longitude.

use super::{Scenario, Violation};

const LAT: &str = "fsw.guidance.landing.target_latitude_deg";
const LON: &str = "fsw.guidance.landing.target_longitude_deg";

/// \[m\] the range of `target_north_m` / `target_east_m` (fsw/src/guidance/landing).
const TARGET_RANGE_M: f64 = 1e6;

/// \[m\] [North, East] of (`latitude_deg`, `longitude_deg`) from the surface projection of
/// (`origin_latitude_deg`, `origin_longitude_deg`) on a sphere of radius `radius_m`.
#[must_use]
pub fn lat_lon_to_north_east_m(
    origin_latitude_deg: f64,
    origin_longitude_deg: f64,
    latitude_deg: f64,
    longitude_deg: f64,
    radius_m: f64,
) -> [f64; 2] {
    let mut dlon = (longitude_deg - origin_longitude_deg) % 360.0;
    if dlon > 180.0 {
        dlon -= 360.0;
    } else if dlon <= -180.0 {
        dlon += 360.0;
    }
    [
        radius_m * (latitude_deg - origin_latitude_deg).to_radians(),
        radius_m * origin_latitude_deg.to_radians().cos() * dlon.to_radians(),
    ]
}

/// The inverse: (latitude, longitude) \[deg\] of [North, East] \[m\] (the plant's local map at
/// the surface; the longitude not wrapped).
#[must_use]
pub fn north_east_to_lat_lon_deg(
    origin_latitude_deg: f64,
    origin_longitude_deg: f64,
    north_east_m: [f64; 2],
    radius_m: f64,
) -> (f64, f64) {
    (
        origin_latitude_deg + (north_east_m[0] / radius_m).to_degrees(),
        origin_longitude_deg + (north_east_m[1] / (radius_m * origin_latitude_deg.to_radians().cos())).to_degrees(),
    )
}

fn violation(key: &str, value: String, expected: String) -> Violation {
    Violation {
        key: key.to_owned(),
        value,
        expected,
        numeric_value: None,
    }
}

/// Before the ranges: a target by latitude/longitude gives both and no North/East.
pub(super) fn check(scenario: &Scenario) -> Result<(), Violation> {
    let p = &scenario.fsw.guidance.landing;
    match (p.target_latitude_deg, p.target_longitude_deg) {
        (None, None) => return Ok(()),
        (Some(lat), None) => {
            return Err(violation(
                LAT,
                lat.to_string(),
                format!("given together with `{LON}` (a target by latitude/longitude needs both), or removed to give the target as `target_north_m` / `target_east_m`"),
            ))
        }
        (None, Some(lon)) => {
            return Err(violation(
                LON,
                lon.to_string(),
                format!("given together with `{LAT}` (a target by latitude/longitude needs both), or removed to give the target as `target_north_m` / `target_east_m`"),
            ))
        }
        (Some(_), Some(_)) => {}
    }
    for (key, v) in [
        ("fsw.guidance.landing.target_north_m", p.target_north_m),
        ("fsw.guidance.landing.target_east_m", p.target_east_m),
    ] {
        if v != 0.0 {
            return Err(violation(
                key,
                v.to_string(),
                format!("not given (0) when the target is given by `{LAT}` / `{LON}`: give the target either as North/East of the release point or as latitude/longitude, not both"),
            ));
        }
    }
    Ok(())
}

/// After the ranges: a target by latitude/longitude converted to `target_north_m` /
/// `target_east_m` (the latitude/longitude stay as given; the fsw ignores them).
pub(super) fn resolve(scenario: &mut Scenario) -> Result<(), Violation> {
    let p = scenario.fsw.guidance.landing;
    let (Some(lat), Some(lon)) = (p.target_latitude_deg, p.target_longitude_deg) else {
        return Ok(());
    };
    let init = &scenario.initial;
    let [n, e] = lat_lon_to_north_east_m(
        init.latitude_deg,
        init.longitude_deg,
        lat,
        lon,
        scenario.plant.environment.planet_radius_m,
    );
    if !(n.abs() <= TARGET_RANGE_M && e.abs() <= TARGET_RANGE_M) {
        return Err(violation(
            LAT,
            format!("{lat}, longitude {lon}"),
            format!("a target within {TARGET_RANGE_M} m North and East of the release point (latitude {}, longitude {}): this one is {n:.0} m North, {e:.0} m East", init.latitude_deg, init.longitude_deg),
        ));
    }
    let l = &mut scenario.fsw.guidance.landing;
    l.target_north_m = n as f32;
    l.target_east_m = e as f32;
    Ok(())
}

/// The on-board camera model of the fix-bias filter (`[fsw.camera_nav] enabled` without
/// its own `[fsw.camera_nav.camera]`): the calibration and landmark map of the plant's
/// camera (`[plant.target_camera]`, `[plant.camera] position_from_joint_m`), uploaded as
/// a mission would, so that one table describes the camera. A scenario that gives
/// `[fsw.camera_nav.camera]` keeps it (an on-board calibration off the truth).
pub(super) fn upload_camera_model(scenario: &mut Scenario) {
    let nav = &mut scenario.fsw.camera_nav;
    if !nav.enabled || nav.camera.is_some() {
        return;
    }
    let c = &scenario.plant.target_camera;
    let mut landmarks_ne_m = [[0.0f32; 2]; interfaces::MAX_LANDMARKS];
    for (to, from) in landmarks_ne_m.iter_mut().zip(&c.landmarks_ne_m) {
        *to = [from[0] as f32, from[1] as f32];
    }
    nav.camera = Some(fsw::nav::camera::CameraModelParams {
        depression_deg: c.depression_deg as f32,
        image_width_px: c.image_width_px,
        image_height_px: c.image_height_px,
        horizontal_fov_deg: c.horizontal_fov_deg as f32,
        position_from_joint_m: scenario.plant.camera.position_from_joint_m.map(|v| v as f32),
        landmarks_ne_m,
        landmark_count: c.landmarks_ne_m.len().min(interfaces::MAX_LANDMARKS) as u8,
    });
}
