//! Thesis §10.4: lateral wind rejection with the PD law 10.16, in the thesis set-up
//! (advective wind, steps) and the physical twins (wind in the aerodynamics, 60 s ramps).

use system_tests::{builtin, fly};

fn check_lands_on_track(name: &str) -> sil::summary::Summary {
    let out = fly(&builtin(name), 0, None);
    let s = out.summary;
    assert!(s.touched_down, "{name}");
    let lateral = s.touchdown_lateral_m.unwrap();
    assert!(
        lateral.abs() < 10.0,
        "{name}: touchdown {lateral} m off the nominal track"
    );
    // The wind does push the vehicle off: an excursion of the thesis' order (≈ 100–150 m).
    assert!(
        (50.0..=300.0).contains(&s.max_lateral_excursion_m),
        "{name}: excursion {}",
        s.max_lateral_excursion_m
    );
    // No chatter: < 20 voltage sign changes per 100 s, saturated < 5 % of the time.
    if s.settled_time_s > 0.0 {
        let per_100s = s.voltage_sign_changes as f64 / s.settled_time_s * 100.0;
        assert!(per_100s < 20.0, "{name}: {per_100s} sign changes per 100 s");
        assert!(s.voltage_saturated_time_s < 0.05 * s.settled_time_s, "{name}");
    }
    s
}

#[test]
fn blast_of_wind_lands_within_ten_metres_of_the_track() {
    let s = check_lands_on_track("blast_of_wind");
    assert!(
        (0.05..=3.0).contains(&s.max_motor_power_w),
        "power {}",
        s.max_motor_power_w
    );
}

#[test]
fn steady_crosswind_lands_within_ten_metres_of_the_track() {
    check_lands_on_track("steady_crosswind");
    check_lands_on_track("steady_crosswind_ideal");
}

#[test]
fn physical_twins_land_within_ten_metres_of_the_track() {
    check_lands_on_track("blast_of_wind_physical");
    check_lands_on_track("steady_crosswind_physical");
}
