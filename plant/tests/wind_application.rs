//! The two wind models (`[plant] wind_application`): physics invariants.

use plant::params::WindApplication;
use plant::{InitialState, Plant, PlantParams};

/// A uniform wind towards East of `w` m/s from t = 0 (a1 huge relative to the profile's
/// shape: w(h) = a1 / (1 + e^((a2 − h)/a3)) with a2 far below the flight → w ≈ a1).
fn params(mode: WindApplication, w: f64) -> PlantParams {
    let mut p = PlantParams::default();
    p.actuators.ideal_actuators = true;
    p.wind_application = mode;
    p.drift_wind.enabled = w != 0.0;
    p.drift_wind.a1_mps = w;
    p.drift_wind.a2_km = -100.0;
    p.drift_wind.a3_km = 1.0;
    p.drift_wind.towards_deg = 90.0;
    p
}

fn fly(p: &PlantParams, init: &InitialState, seconds: f64) -> Plant {
    let mut plant = Plant::new(p, init, 0, 0.005).unwrap();
    while plant.time_s() < seconds - 1e-9 {
        plant.step().unwrap();
    }
    plant
}

#[test]
fn advective_wind_only_carries_the_position() {
    let still = fly(
        &params(WindApplication::Advective, 0.0),
        &InitialState::default(),
        300.0,
    );
    let windy = fly(
        &params(WindApplication::Advective, 5.0),
        &InitialState::default(),
        300.0,
    );
    // Same air-relative flight, shifted East by W·t.
    let a = still.state();
    let b = windy.state();
    assert!((b.position_ned_m.y - a.position_ned_m.y - 5.0 * 300.0).abs() < 1e-6);
    assert!((b.position_ned_m.x - a.position_ned_m.x).abs() < 1e-9);
    assert_eq!(a.euler_canopy_rad, b.euler_canopy_rad);
    assert!((windy.ground_velocity_ned_mps().y - 5.0).abs() < 1e-9);
}

#[test]
fn aerodynamic_wind_is_galilean_once_the_vehicle_moves_with_the_air() {
    // Released already drifting with a uniform steady wind (ground velocity = still-air
    // velocity + W), the flight relative to the air is the still-air flight.
    let w = 4.0;
    let still = fly(
        &params(WindApplication::Aerodynamic, 0.0),
        &InitialState::default(),
        300.0,
    );
    let mut init = InitialState::default();
    init.velocity_ned_mps[1] += w;
    let windy = fly(&params(WindApplication::Aerodynamic, w), &init, 300.0);
    let a = still.state();
    let b = windy.state();
    assert!(
        (b.position_ned_m.y - a.position_ned_m.y - w * 300.0).abs() < 1e-6,
        "{}",
        b.position_ned_m.y
    );
    assert!((b.position_ned_m.x - a.position_ned_m.x).abs() < 1e-6);
    assert!((b.position_ned_m.z - a.position_ned_m.z).abs() < 1e-6);
    assert!((b.velocity_ned_mps.y - a.velocity_ned_mps.y - w).abs() < 1e-9);
    assert!((b.euler_canopy_rad - a.euler_canopy_rad).norm() < 1e-9);
}

#[test]
fn aerodynamic_crosswind_step_yaws_the_canopy_into_the_wind_advective_does_not() {
    let mut p = params(WindApplication::Aerodynamic, 5.0);
    p.drift_wind.on_time_s = 100.0;
    let physical = fly(&p, &InitialState::default(), 130.0);
    p.wind_application = WindApplication::Advective;
    let advective = fly(&p, &InitialState::default(), 130.0);
    assert!(
        physical.state().euler_canopy_rad.z.abs() > 1e-3,
        "sideslip from the gust turns the canopy"
    );
    assert!(advective.state().euler_canopy_rad.z.abs() < 1e-12);
}
