//! Thesis §11.3: the maneuvers with the motors, pulleys and lines in the loop.

use sil::log::read_log;
use system_tests::{assert_no_chatter, builtin, fly};

/// Thesis §11.3: line tension ≈ 13 N (asserted 7–16 N), line power 0.05–3 W.
fn assert_line_loads_of_the_thesis_order(s: &sil::summary::Summary) {
    assert!(
        (7.0..=16.0).contains(&s.max_line_tension_n),
        "tension {}",
        s.max_line_tension_n
    );
    assert!(
        (0.05..=3.0).contains(&s.max_motor_power_w),
        "power {}",
        s.max_motor_power_w
    );
}

#[test]
fn s_maneuver_with_motors_tracks_without_chatter_and_loads_the_lines_as_the_thesis() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("s.mcap");
    let out = fly(&builtin("s_maneuver"), 0, Some(&log));
    let s = &out.summary;
    let err = s.yaw_tracking_error_max_deg.unwrap();
    assert!(err < 2.0, "tracking error {err}");
    // Thesis: ≈ 13 N and 1.3 W (an implementation with the exact line speed: 0.58 W).
    assert_line_loads_of_the_thesis_order(s);
    assert!(
        (s.max_supply_voltage_v - 0.1).abs() < 1e-9,
        "the turns use the full voltage"
    );
    // No chatter once settled: < 20 sign changes per 100 s, saturated < 5 % of the time.
    assert_no_chatter(s);
    // The effective δa lags the commanded one: one second into the first turn the line
    // is still travelling.
    let contents = read_log(&log).unwrap();
    let at = |t: f64| -> serde_json::Value {
        let m = contents
            .messages
            .iter()
            .find(|m| m.topic == "/plant/truth" && m.log_time_ns >= (t * 1e9) as u64)
            .unwrap();
        serde_json::from_slice(&m.data).unwrap()
    };
    let v = at(301.0);
    let cmd = v["delta_a_cmd_m"].as_f64().unwrap();
    let eff = v["delta_a_m"].as_f64().unwrap();
    assert!(cmd > 0.09 && eff > 0.0 && eff < cmd - 0.02, "cmd {cmd} eff {eff}");
}

#[test]
fn spiral_with_motors_matches_the_ideal_spiral_and_the_thesis_loads() {
    let out = fly(&builtin("spiral"), 0, None);
    let s = &out.summary;
    let d = s.spiral_diameter_m.unwrap();
    assert!((500.0..=650.0).contains(&d), "diameter {d}");
    // Thesis: ≈ 13 N and 0.75 W (exact line speed: 0.19 W).
    assert_line_loads_of_the_thesis_order(s);
    assert_no_chatter(s);
}
