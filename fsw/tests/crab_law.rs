//! The crab law of `crab_track_hold` (`fsw::guidance::CrabLaw`): the track
//! heading, plus the crab angle that cancels the cross wind, plus an intercept towards
//! the track, bounded.

use fsw::guidance::{CrabInput, CrabLaw, CrabParams, GuidanceParams, TrackState};
use fsw::model::ModelState;

/// Level canopy heading `psi_deg`, flying 20 m/s through the air along its body x axis.
fn flying(psi_deg: f32) -> ModelState {
    ModelState {
        altitude_m: 30_000.0,
        euler_canopy_rad: [0.0, 0.0, psi_deg.to_radians()],
        omega_canopy_radps: [0.0; 3],
        euler_payload_rad: [0.0, 0.0, psi_deg.to_radians()],
        omega_payload_radps: [0.0; 3],
        air_velocity_canopy_body_mps: [20.0, 0.0, 0.0],
        heading_continuous_rad: psi_deg.to_radians(),
    }
}

/// Ground velocity [North, East] of a canopy flying `x` in the wind `wind_ne`.
fn ground_velocity(x: &ModelState, wind_ne: [f32; 2]) -> [f32; 2] {
    let psi = x.euler_canopy_rad[2];
    let v = x.air_velocity_canopy_body_mps[0];
    [v * psi.cos() + wind_ne[0], v * psi.sin() + wind_ne[1]]
}

/// \[rad\] the crab law's heading command for `p` at state `x`, position and velocity of C.
fn crab_heading_rad(p: &GuidanceParams, x: &ModelState, pos: [f32; 2], vel: [f32; 2]) -> f32 {
    let law = CrabLaw::new(&CrabParams::from_guidance(p)).expect("valid crab parameters");
    law.step(&CrabInput {
        state: x,
        track: TrackState {
            position_ne_m: pos,
            velocity_ne_mps: vel,
        },
    })
}

fn params(track_heading_deg: f32) -> GuidanceParams {
    GuidanceParams {
        track_heading_deg,
        ..GuidanceParams::default()
    }
}

#[test]
fn on_the_track_in_still_air_it_commands_the_track_heading() {
    for track in [0.0_f32, 45.0, -120.0] {
        let x = flying(track);
        let cmd = crab_heading_rad(&params(track), &x, [0.0, 0.0], ground_velocity(&x, [0.0, 0.0]));
        assert!((cmd - track.to_radians()).abs() < 1e-5, "track {track}: {cmd}");
    }
}

#[test]
fn a_cross_wind_is_cancelled_by_crabbing_into_it() {
    // Northbound track, 10 m/s towards East at 20 m/s airspeed: crab asin(10/20) = 30°
    // to the West of North, whatever the heading flown when the wind is estimated.
    for psi in [0.0_f32, -20.0, 15.0] {
        let x = flying(psi);
        let cmd = crab_heading_rad(&params(0.0), &x, [0.0, 0.0], ground_velocity(&x, [0.0, 10.0]));
        assert!((cmd.to_degrees() + 30.0).abs() < 1e-3, "ψ {psi}: {}", cmd.to_degrees());
    }
    // Flying the command cancels the cross-track velocity.
    let x = flying(-30.0);
    let v = ground_velocity(&x, [0.0, 10.0]);
    assert!(v[1].abs() < 1e-5, "cross-track {}", v[1]);
    // Mirror: the wind towards West gives the mirrored crab.
    let x = flying(0.0);
    let west = crab_heading_rad(&params(0.0), &x, [0.0, 0.0], ground_velocity(&x, [0.0, -10.0]));
    assert!((west.to_degrees() - 30.0).abs() < 1e-3, "{}", west.to_degrees());
    // A wind along the track needs no crab.
    let along = crab_heading_rad(&params(0.0), &x, [0.0, 0.0], ground_velocity(&x, [8.0, 0.0]));
    assert!(along.abs() < 1e-5, "{along}");
    // A cross wind faster than the air speed is met at the bound asin(0.95) = 71.8°.
    let storm = crab_heading_rad(&params(0.0), &x, [0.0, 0.0], ground_velocity(&x, [0.0, 40.0]));
    assert!((storm.to_degrees() + 71.805).abs() < 1e-2, "{}", storm.to_degrees());
}

#[test]
fn an_offset_is_met_by_an_intercept_towards_the_track_bounded_by_its_maximum() {
    let p = params(0.0);
    let x = flying(0.0);
    let v = ground_velocity(&x, [0.0, 0.0]);
    // 100 m right (East) of a northbound track, look-ahead 1000 m: atan(0.1) = 5.71° left.
    assert!((p.crab_lookahead_m - 1000.0).abs() < 1e-3);
    let right = crab_heading_rad(&p, &x, [0.0, 100.0], v);
    assert!((right.to_degrees() + 5.7106).abs() < 1e-3, "{}", right.to_degrees());
    let left = crab_heading_rad(&p, &x, [0.0, -100.0], v);
    assert!((left + right).abs() < 1e-6, "mirror: {left} {right}");
    // Far off, the intercept stops at crab_max_intercept_deg (30°).
    let far = crab_heading_rad(&p, &x, [0.0, 50_000.0], v);
    assert!(
        (far.to_degrees() + p.crab_max_intercept_deg).abs() < 1e-3,
        "{}",
        far.to_degrees()
    );
    // Along the track the position does not matter.
    let ahead = crab_heading_rad(&p, &x, [5_000.0, 0.0], v);
    assert!(ahead.abs() < 1e-6, "{ahead}");
}
