use super::error::{closest_name, levenshtein};
use super::position::{glob, line_column};
use super::*;
use std::path::PathBuf;

#[test]
fn glob_matches() {
    assert!(glob("*", "cd0"));
    assert!(glob("*_euler_deg", "canopy_euler_deg"));
    assert!(!glob("*_euler_deg", "canopy_rates_dps"));
    assert!(glob("span_m", "span_m"));
    assert!(!glob("span_m", "span_mm"));
}

#[test]
fn names_are_safe_path_components() {
    for ok in ["ballistic", "blast_of_wind", "a.b-c_2", "X"] {
        assert!(is_safe_name(ok), "{ok}");
    }
    for bad in ["", "/abs/x", "../../x", "a/b", "..", ".hidden", "a b", "a\\b", "é"] {
        assert!(!is_safe_name(bad), "{bad}");
    }
    for (name, _) in builtins() {
        assert!(is_safe_name(name), "built-in {name}");
    }
}

#[test]
fn the_closest_builtin_is_suggested_for_a_typo() {
    assert_eq!(levenshtein("", "abc"), 3);
    assert_eq!(levenshtein("kitten", "sitting"), 3);
    assert_eq!(levenshtein("blast_of_wnd", "blast_of_wind"), 1);
    let names: Vec<String> = builtins().iter().map(|(n, _)| (*n).to_owned()).collect();
    assert_eq!(closest_name("blast_of_wnd", &names), Some("blast_of_wind"));
    assert_eq!(closest_name("dir/balistic.toml", &names), Some("ballistic"));
    assert_eq!(closest_name("something_else_entirely", &names), None);
}

#[test]
fn the_stop_time_cap_is_the_one_stated() {
    assert_eq!(format!("(0, {MAX_TIME_S_LIMIT:e}]"), "(0, 1e6]");
    let rule = |t| StopRule {
        max_time_s: t,
        stop_at_touchdown: true,
    };
    assert!(rule(MAX_TIME_S_LIMIT).validate().is_ok());
    assert!(rule(MAX_TIME_S_LIMIT * 1.000_001).validate().is_err());
}

#[test]
fn line_columns() {
    let s = "a\nbc\n§x";
    assert_eq!(line_column(s, 0), (1, 1));
    assert_eq!(line_column(s, 3), (2, 2));
    assert_eq!(line_column(s, s.len() - 1), (3, 2));
    assert_eq!(line_column(s, 1000), (3, 3));
}

/// A minimal scenario with `landing` as its `[fsw.guidance.landing]` table and `extra`
/// after it.
fn with_landing(landing: &str, extra: &str) -> Result<LoadedScenario, ScenarioError> {
    let source = format!(
        "[scenario]\nname = \"t\"\ndescription = \"landing target\"\n\n[fsw.guidance.landing]\n{landing}\n{extra}"
    );
    parse(&source, ScenarioOrigin::File(PathBuf::from("t.toml")))
}

#[test]
fn a_target_by_latitude_longitude_becomes_north_east_of_the_release_point() {
    // Release at (10°, 20°) on Titan (R = 2575 km): 0.1° North is R·0.1° = 4494.2 m, 0.2°
    // East is R·cos 10°·0.2° = 8851.9 m.
    let [n, e] = lat_lon_to_north_east_m(10.0, 20.0, 10.1, 20.2, 2_575_000.0);
    assert!((n - 4_494.222_823_885).abs() < 1e-6, "{n}");
    assert!((e - 8_851.890_961_454).abs() < 1e-6, "{e}");
    let (lat, lon) = north_east_to_lat_lon_deg(10.0, 20.0, [n, e], 2_575_000.0);
    assert!((lat - 10.1).abs() < 1e-12 && (lon - 20.2).abs() < 1e-12, "{lat} {lon}");
    // Across the antimeridian: 179.9° → −179.9° is 0.2° East, at −30°.
    let [_, e] = lat_lon_to_north_east_m(-30.0, 179.9, -30.0, -179.9, 2_575_000.0);
    assert!((e - 7_784.222_271_505).abs() < 1e-6, "{e}");

    let sc = with_landing(
        "target_latitude_deg = 0.95\ntarget_longitude_deg = -0.1",
        "[initial]\nlatitude_deg = 1.0\n\n[plant.environment]\nplanet_radius_m = 2000000.0",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let l = &sc.scenario.fsw.guidance.landing;
    // With the scenario's own release point and planet radius: −0.05° and −0.1°.
    assert!(
        (f64::from(l.target_north_m) + 1_745.329_25).abs() < 1e-3,
        "{}",
        l.target_north_m
    );
    assert!(
        (f64::from(l.target_east_m) + 3_490.126_86).abs() < 1e-3,
        "{}",
        l.target_east_m
    );
    assert_eq!(
        (l.target_latitude_deg, l.target_longitude_deg),
        (Some(0.95), Some(-0.1))
    );
    // North/East alone stay as given.
    let sc = with_landing("target_north_m = 100.0\ntarget_east_m = -5.0", "").unwrap();
    let l = &sc.scenario.fsw.guidance.landing;
    assert_eq!((l.target_north_m, l.target_east_m), (100.0, -5.0));
}

#[test]
fn a_target_given_twice_or_by_half_a_position_is_refused() {
    let both = with_landing(
        "target_north_m = 20000.0\ntarget_latitude_deg = 0.1\ntarget_longitude_deg = 0.2",
        "",
    )
    .unwrap_err()
    .to_string();
    assert!(
        both.starts_with("t.toml:6:1: fsw.guidance.landing.target_north_m = 20000 is invalid"),
        "{both}"
    );
    assert!(both.contains("not both"), "{both}");
    let lat_only = with_landing("target_latitude_deg = 0.1", "").unwrap_err().to_string();
    assert!(
        lat_only.starts_with("t.toml:6:1: fsw.guidance.landing.target_latitude_deg = 0.1 is invalid"),
        "{lat_only}"
    );
    assert!(
        lat_only.contains("given together with `fsw.guidance.landing.target_longitude_deg`"),
        "{lat_only}"
    );
    let lon_only = with_landing("target_east_m = 0.0\ntarget_longitude_deg = 3.0", "")
        .unwrap_err()
        .to_string();
    assert!(
        lon_only.starts_with("t.toml:7:1: fsw.guidance.landing.target_longitude_deg = 3 is invalid"),
        "{lon_only}"
    );
    // 30° from the release point is 1.35e6 m on Titan: beyond the fsw's ±1e6 m.
    let far = with_landing("target_latitude_deg = 30.0\ntarget_longitude_deg = 0.0", "")
        .unwrap_err()
        .to_string();
    assert!(far.contains("within 1000000 m North and East"), "{far}");
    assert!(far.contains("1348267 m North"), "{far}");
    // Out of the latitude range: the fsw's own rule.
    let bad = with_landing("target_latitude_deg = 95.0\ntarget_longitude_deg = 0.0", "")
        .unwrap_err()
        .to_string();
    assert!(bad.contains("target_latitude_deg = 95 is out of range"), "{bad}");
}

/// A minimal scenario with `faults` after it.
fn with_faults(faults: &str) -> Result<LoadedScenario, ScenarioError> {
    let source = format!("[scenario]\nname = \"t\"\ndescription = \"faults\"\n\n{faults}");
    parse(&source, ScenarioOrigin::File(PathBuf::from("t.toml")))
}

#[test]
fn fault_tables_are_read_and_each_mistake_is_placed_and_explained() {
    let sc = with_faults(
        "[[fault]]\ncomponent = \"motor_left\"\nkind = \"weak\"\nfactor = 0.5\nstart_s = 3000.0\n\n[[fault]]\ncomponent = \"nav_fix\"\nkind = \"off\"\nstart_s = 10.0\nduration_s = 5.0\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let f = &sc.scenario.fault;
    assert_eq!(f.len(), 2);
    assert_eq!(
        (f[0].component, f[0].kind, f[0].factor, f[0].duration_s),
        (
            plant::faults::FaultComponent::MotorLeft,
            plant::faults::FaultKind::Weak,
            Some(0.5),
            None
        )
    );
    // A kind the component cannot have, at its line.
    let e = with_faults("[[fault]]\ncomponent = \"gyro\"\nkind = \"slack\"\nstart_s = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("t.toml:7:8: fault #1 (`kind`): a gyro cannot fail as \"slack\""),
        "{e}"
    );
    assert!(e.contains("help: use one of \"off\", \"stuck\""), "{e}");
    // A parameter out of range, in the second table.
    let e = with_faults(
        "[[fault]]\ncomponent = \"gyro\"\nkind = \"off\"\nstart_s = 1.0\n[[fault]]\ncomponent = \"nav_fix\"\nkind = \"intermittent\"\nprobability = 2.0\nstart_s = 1.0\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("t.toml:12:15: fault #2 (`probability`): probability = 2 is out of range"),
        "{e}"
    );
    // A missing parameter, placed at its table.
    let e = with_faults("[[fault]]\ncomponent = \"air_data\"\nkind = \"bias\"\nstart_s = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("fault #1 (`value`): \"bias\" needs `value`"), "{e}");
    assert!(e.starts_with("t.toml:5:1:"), "{e}");
    // A bus or fsw fault is checked, then refused: not flown yet.
    let e = with_faults("[[fault]]\ncomponent = \"fsw\"\nkind = \"reset\"\nstart_s = 10.0\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("t.toml:6:13: fault #1 (`component`): faults of the fsw are not flown"),
        "{e}"
    );
    let e = with_faults("[[fault]]\ncomponent = \"fsw\"\nkind = \"reset\"\nstart_s = 10.0\nduration_s = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("(`duration_s`): a reset happens at start_s"), "{e}");
    // A typo in a component or a key is a schema error naming what is allowed.
    let e = with_faults("[[fault]]\ncomponent = \"motor_lft\"\nkind = \"stuck\"\nstart_s = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("motor_left"), "{e}");
    let e = with_faults("[[fault]]\ncomponent = \"motor_left\"\nkind = \"stuck\"\nstart = 1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("start_s"), "{e}");
}
