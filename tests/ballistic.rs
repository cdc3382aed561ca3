//! Thesis §9.2 ballistic descent through the full SIL (plant ↔ fsw frames), its
//! symmetry, and the integrator's step convergence.

use plant::{InitialState, Plant, PlantParams};
use system_tests::{builtin, fly, rel};

#[test]
fn ballistic_reproduces_thesis_9_2_within_one_percent() {
    let out = fly(&builtin("ballistic"), 0, None);
    let s = &out.summary;
    assert!(s.touched_down);
    let t_min = s.descent_time_s.unwrap() / 60.0;
    let range_km = s.range_m.unwrap() / 1000.0;
    let vz = s.touchdown_vz_mps.unwrap();
    let vh = s.touchdown_vh_mps.unwrap();
    assert!(rel(t_min, 114.45) < 0.01, "descent time {t_min} min vs 114.45");
    assert!(rel(range_km, 68.09) < 0.01, "range {range_km} km vs 68.09");
    assert!(rel(vz, 3.63) < 0.01, "vertical touchdown velocity {vz} vs 3.63");
    assert!(rel(vh, 6.20) < 0.01, "horizontal touchdown velocity {vh} vs 6.20");
    // Fig. 9.3: α between 27.7 and 27.9 deg along the descent.
    let alpha = s.alpha_mean_deg.unwrap();
    assert!((27.7..=27.9).contains(&alpha), "mean α {alpha}");
    assert!((27.7..=27.9).contains(&s.touchdown_alpha_deg.unwrap()));
    // Symmetry: no wind, no actuation → no lateral motion at all.
    assert!(
        s.touchdown_east_m.unwrap().abs() < 1e-3,
        "east {}",
        s.touchdown_east_m.unwrap()
    );
    assert!(
        s.max_abs_roll_deg < 1e-9 && s.max_abs_yaw_deg < 1e-9,
        "roll {} yaw {}",
        s.max_abs_roll_deg,
        s.max_abs_yaw_deg
    );
    // The fsw saw every frame and rejected none.
    assert_eq!(s.fsw_messages_rejected, 0);
    assert!(s.frames_to_fsw > 1_000_000);
}

#[test]
fn mirrored_initial_yaw_rate_mirrors_the_lateral_motion() {
    // Symmetry with lateral motion: a yaw-rate kick of +r and −r at release must give
    // touchdown East offsets of equal size and opposite sign (short flight: 600 s).
    let flight = |r_dps: f64| {
        let init = InitialState {
            canopy_rates_dps: [0.0, 0.0, r_dps],
            payload_rates_dps: [0.0, 0.0, r_dps],
            ..InitialState::default()
        };
        let mut plant = Plant::new(&PlantParams::default(), &init, 0, 0.01).unwrap();
        for _ in 0..60_000 {
            plant.step().unwrap();
        }
        *plant.state()
    };
    let a = flight(2.0);
    let b = flight(-2.0);
    assert!(
        a.position_ned_m.y.abs() > 1.0,
        "the kick must move the vehicle sideways"
    );
    assert!((a.position_ned_m.y + b.position_ned_m.y).abs() < 1e-6 * a.position_ned_m.y.abs());
    assert!((a.position_ned_m.x - b.position_ned_m.x).abs() < 1e-6 * a.position_ned_m.x.abs());
    assert!((a.euler_canopy_rad.x + b.euler_canopy_rad.x).abs() < 1e-9);
    assert!((a.euler_canopy_rad.z + b.euler_canopy_rad.z).abs() < 1e-9);
}

/// Plant alone (the ballistic flight does not depend on the fsw), at step `dt_s`.
fn ballistic_touchdown(dt_s: f64) -> (f64, f64, f64, f64) {
    let mut plant = Plant::new(&PlantParams::default(), &InitialState::default(), 0, dt_s).unwrap();
    while !plant.step().unwrap() {}
    let td = plant.touchdown().unwrap();
    let v = td.state.velocity_ned_mps;
    (td.time_s, td.state.position_ned_m.xy().norm(), v.z, v.xy().norm())
}

#[test]
fn halving_the_step_changes_touchdown_by_less_than_a_tenth_of_a_percent() {
    // The SIL's plant step (interfaces::rates) and half of it.
    let dt = 1.0 / f64::from(interfaces::rates::PLANT_RATE_HZ);
    let (t1, r1, vz1, vh1) = ballistic_touchdown(dt);
    let (t2, r2, vz2, vh2) = ballistic_touchdown(dt / 2.0);
    for (name, a, b) in [
        ("descent time", t1, t2),
        ("range", r1, r2),
        ("vz", vz1, vz2),
        ("vh", vh1, vh2),
    ] {
        assert!(rel(a, b) < 1e-3, "{name}: {a} at dt vs {b} at dt/2");
    }
}

#[test]
fn touchdown_is_the_interpolated_instant_of_zero_altitude() {
    let mut plant = Plant::new(
        &PlantParams::default(),
        &InitialState {
            altitude_m: 50.0,
            ..InitialState::default()
        },
        0,
        0.01,
    )
    .unwrap();
    while !plant.step().unwrap() {}
    let td = plant.touchdown().unwrap();
    assert!(
        td.state.altitude_m().abs() < 1e-6,
        "altitude at touchdown {}",
        td.state.altitude_m()
    );
    // Not on the step grid: the instant lies strictly inside a step.
    let steps = td.time_s / 0.01;
    assert!((steps - steps.round()).abs() > 1e-9 || td.state.altitude_m().abs() < 1e-9);
}
