//! Thesis §10.4: lateral wind rejection with the PD law 10.16, in the thesis set-up
//! (advective wind, steps) and the physical twins (wind in the aerodynamics, 60 s ramps).

use system_tests::{builtin, fly};

/// \[m\] the thesis' excursion (Fig. 10.33/10.36: ≈ 100–150 m), in its set-up (advective
/// wind, steps); ours is 145 m.
const THESIS_EXCURSION_M: std::ops::RangeInclusive<f64> = 100.0..=155.0;
/// \[m\] with the wind in the aerodynamics and 60 s ramps the vehicle is pushed less (118 m).
const PHYSICAL_EXCURSION_M: std::ops::RangeInclusive<f64> = 80.0..=155.0;

/// Fly `name`; it must land < 10 m off the track after an excursion inside `excursion_m`.
fn check_lands_on_track(name: &str, excursion_m: std::ops::RangeInclusive<f64>) -> sil::summary::Summary {
    check_flies_on_track(&builtin(name), excursion_m)
}

/// [`check_lands_on_track`] for a loaded scenario.
fn check_flies_on_track(
    sc: &sil::scenario::LoadedScenario,
    excursion_m: std::ops::RangeInclusive<f64>,
) -> sil::summary::Summary {
    let name = &sc.scenario.meta.name;
    let out = fly(sc, 0, None);
    let s = out.summary;
    assert!(s.touched_down, "{name}");
    let lateral = s.touchdown_lateral_m.unwrap();
    assert!(
        lateral.abs() < 10.0,
        "{name}: touchdown {lateral} m off the nominal track"
    );
    // The wind does push the vehicle off: an excursion of the thesis' order (≈ 100–150 m).
    assert!(
        excursion_m.contains(&s.max_lateral_excursion_m),
        "{name}: excursion {}",
        s.max_lateral_excursion_m
    );
    // No chatter: < 20 voltage sign changes in every 100 s, saturated < 5 % of the time.
    system_tests::assert_no_chatter(&s);
    s
}

#[test]
fn blast_of_wind_lands_within_ten_metres_of_the_track() {
    let s = check_lands_on_track("blast_of_wind", THESIS_EXCURSION_M);
    assert!(
        (0.05..=3.0).contains(&s.max_motor_power_w),
        "power {}",
        s.max_motor_power_w
    );
}

#[test]
fn steady_crosswind_lands_within_ten_metres_of_the_track() {
    check_lands_on_track("steady_crosswind", THESIS_EXCURSION_M);
    check_lands_on_track("steady_crosswind_ideal", THESIS_EXCURSION_M);
}

#[test]
fn physical_twins_land_within_ten_metres_of_the_track() {
    check_lands_on_track("blast_of_wind_physical", PHYSICAL_EXCURSION_M);
    check_lands_on_track("steady_crosswind_physical", PHYSICAL_EXCURSION_M);
}

#[test]
fn crab_law_holds_the_track_in_both_wind_models() {
    // Our alternative to 10.16: a heading command that crabs into the estimated cross
    // wind plus an intercept towards the track, flown by the NDI loop through the motors.
    // Measured: touchdown 0.03 mm and 0.15 mm off, excursions 145 m (the wind step is the
    // same as for the PD law) and 23 m (the PD law: 118 m; the crab turns into the wind as
    // the 60 s ramp builds).
    for (name, excursion_m) in [
        ("blast_of_wind", THESIS_EXCURSION_M),
        ("blast_of_wind_physical", 10.0..=40.0),
    ] {
        let mut sc = builtin(name);
        sc.scenario.fsw.guidance.mode = fsw::guidance::GuidanceMode::CrabTrackHold;
        let s = check_flies_on_track(&sc, excursion_m);
        let lateral = s.touchdown_lateral_m.unwrap();
        assert!(
            lateral.abs() < 0.1,
            "{name}: touchdown {lateral} m off the nominal track"
        );
        // The heading command settles (inside its ±1° band) after each change of wind.
        let tracking = s.yaw_tracking_error_max_deg.unwrap();
        assert!(tracking < 2.0, "{name}: settled heading error {tracking}°");
    }
}
