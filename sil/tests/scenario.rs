//! Scenario loading: the built-ins, and the errors for bad files (file, line, column, key).

use std::path::PathBuf;

use plant::{InitialState, PlantParams};
use sil::scenario::{self, FswSection, ScenarioError, ScenarioErrorKind, ScenarioOrigin, StopRule};

const HEAD: &str = "[scenario]\nname = \"t\"\ndescription = \"test\"\n";

/// Write `text` to a temporary `.toml` file; returns the directory guard and the path.
fn file(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("case.toml");
    std::fs::write(&path, text).expect("write");
    (dir, path)
}

/// Load `text` from a file and return the error and its text.
fn load_err(text: &str) -> (ScenarioError, String, PathBuf) {
    let (dir, path) = file(text);
    let err = scenario::load(path.to_str().expect("utf-8 path")).expect_err("must fail");
    let msg = err.to_string();
    drop(dir);
    (err, msg, path)
}

#[test]
fn ballistic_has_the_thesis_values() {
    let loaded = scenario::load("ballistic").expect("ballistic loads");
    assert_eq!(loaded.origin, ScenarioOrigin::Builtin("ballistic"));
    assert_eq!(
        loaded.source,
        scenario::builtins().iter().find(|(n, _)| *n == "ballistic").unwrap().1
    );
    assert!(loaded.source.contains("altitude_m = 40000.0"));
    let s = &loaded.scenario;
    assert_eq!(s.meta.name, "ballistic");
    assert_eq!(
        s.meta.description,
        "Unactuated descent from 40 km, no wind (thesis §9.2, Fig. 9.2–9.11)"
    );
    assert_eq!(s.meta.thesis_reference.as_deref(), Some("§9.2"));

    assert_eq!(s.initial, InitialState::default());
    assert_eq!(s.initial.altitude_m, 40_000.0);
    assert_eq!(s.initial.velocity_ned_mps, [10.0, 0.0, 3.0]);
    assert_eq!(s.initial.canopy_euler_deg, [0.0; 3]);
    assert_eq!(s.initial.payload_rates_dps, [0.0; 3]);

    let mut plant = PlantParams::default();
    plant.sensors.perfect_sensors = true;
    plant.drift_wind.enabled = false;
    plant.gust_wind.enabled = false;
    assert_eq!(s.plant, plant);
    assert!(s.plant.sensors.perfect_sensors);
    assert_eq!(s.plant.geometry.span_m, 3.07);

    // Defaults except the pass-through navigation of the thesis' perfect-sensor set-up.
    let mut fsw = FswSection::default();
    fsw.nav.mode = fsw::nav::NavMode::PassThrough;
    assert_eq!(s.fsw, fsw);
    assert_eq!(s.fsw.nav_fix_timeout_s, 0.5);

    assert_eq!(
        s.stop,
        StopRule {
            max_time_s: 20_000.0,
            stop_at_touchdown: true
        }
    );
}

#[test]
fn every_builtin_parses_validates_and_is_named_after_its_file() {
    let builtins = scenario::builtins();
    assert!(builtins.iter().any(|(n, _)| *n == "ballistic"));
    let mut names: Vec<&str> = builtins.iter().map(|(n, _)| *n).collect();
    names.sort_unstable();
    assert_eq!(
        names,
        builtins.iter().map(|(n, _)| *n).collect::<Vec<_>>(),
        "sorted by name"
    );
    for (name, source) in builtins {
        let loaded = scenario::load(name).unwrap_or_else(|e| panic!("built-in {name}: {e}"));
        assert_eq!(loaded.scenario.meta.name, *name);
        assert_eq!(loaded.source, *source);
        loaded.scenario.validate().expect("validates");
        let on_disk = std::fs::read_to_string(format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR")))
            .expect("built-in file exists");
        assert_eq!(on_disk, *source);
        // The firmware takes the fsw configuration as postcard (no skipped fields, a
        // 4096-byte buffer): it must be sendable and come back the same.
        sil::pil::config_preamble(&loaded.scenario.fsw, None).unwrap_or_else(|e| panic!("built-in {name}: {e}"));
        let body = postcard::to_allocvec(&loaded.scenario.fsw).expect("encodes");
        assert!(
            body.len() <= sil::pil::FIRMWARE_CONFIG_MAX_LEN,
            "built-in {name}: {} bytes",
            body.len()
        );
        let back: FswSection = postcard::from_bytes(&body).unwrap_or_else(|e| panic!("built-in {name}: {e}"));
        assert_eq!(back, loaded.scenario.fsw, "built-in {name}");
    }
    let list = scenario::builtin_list();
    assert_eq!(list.len(), builtins.len());
    assert!(list.windows(2).all(|w| w[0].0 < w[1].0));
    assert!(list.contains(&(
        "ballistic".to_owned(),
        "Unactuated descent from 40 km, no wind (thesis §9.2, Fig. 9.2–9.11)".to_owned()
    )));
}

#[test]
fn a_file_scenario_loads_with_defaults_and_its_source() {
    let text = format!("{HEAD}[plant.geometry]\nspan_m = 4.5\n[stop]\nmax_time_s = 100.0\n");
    let (_dir, path) = file(&text);
    let loaded = scenario::load(path.to_str().unwrap()).expect("loads");
    assert_eq!(loaded.origin, ScenarioOrigin::File(path.clone()));
    assert_eq!(loaded.source, text);
    assert_eq!(loaded.scenario.plant.geometry.span_m, 4.5);
    assert_eq!(loaded.scenario.plant.geometry.chord_m, 1.02);
    assert_eq!(loaded.scenario.initial, InitialState::default());
    assert_eq!(
        loaded.scenario.stop,
        StopRule {
            max_time_s: 100.0,
            stop_at_touchdown: true
        }
    );
    assert_eq!(loaded.scenario.meta.thesis_reference, None);
}

#[test]
fn unknown_key_names_file_line_column_and_key() {
    // Line 5: `spann_m`, column 1.
    let text = format!("{HEAD}[plant.geometry]\nspann_m = 3.0\n");
    let (err, msg, path) = load_err(&text);
    assert_eq!(err.position, Some((5, 1)));
    assert!(msg.starts_with(&format!("{}:5:1: ", path.display())), "{msg}");
    assert!(msg.contains("spann_m"), "{msg}");
    assert!(msg.contains("`span_m`"), "lists the expected keys: {msg}");
    assert!(msg.contains("plant.geometry.spann_m"), "{msg}");
    assert!(msg.contains("help:"), "{msg}");
    assert!(matches!(err.kind, ScenarioErrorKind::Schema { .. }));

    // Unknown table, at the top level.
    let (err, msg, _) = load_err(&format!("{HEAD}\n[plnat]\nx = 1\n"));
    assert_eq!(err.position, Some((5, 2)), "{msg}");
    assert!(msg.contains("plnat"), "{msg}");
}

#[test]
fn wrong_type_names_file_line_column_and_key() {
    let text = format!("{HEAD}[plant.geometry]\nchord_m = 1.0\nspan_m = \"wide\"\n");
    let (err, msg, path) = load_err(&text);
    assert_eq!(err.position, Some((6, 10)), "{msg}");
    assert!(msg.starts_with(&format!("{}:6:10: ", path.display())), "{msg}");
    assert!(msg.contains("span_m"), "{msg}");
    assert!(msg.contains("invalid type"), "{msg}");

    // Array of the wrong length.
    let (err, msg, _) = load_err(&format!("{HEAD}[initial]\nvelocity_ned_mps = [1.0, 2.0]\n"));
    assert_eq!(err.position, Some((5, 20)), "{msg}");
    assert!(
        msg.contains("initial.velocity_ned_mps") && msg.contains("length 2"),
        "{msg}"
    );
}

#[test]
fn out_of_range_value_points_at_its_key() {
    let text = format!("{HEAD}\n[plant.geometry]\nchord_m = 1.0\nspan_m = -3\n");
    let (err, msg, path) = load_err(&text);
    assert_eq!(err.position, Some((7, 1)), "{msg}");
    assert!(
        msg.starts_with(&format!(
            "{}:7:1: plant.geometry.span_m = -3 is out of range: expected (0, 100]",
            path.display()
        )),
        "{msg}"
    );
    assert!(matches!(err.kind, ScenarioErrorKind::Value { defaulted: false, .. }));

    // Wildcard key of the validator (`plant.aero.*`) made concrete.
    let (err, msg, _) = load_err(&format!("{HEAD}[plant.aero]\ncd0 = 0.3\ncm_q = 500.0\n"));
    assert_eq!(err.position, Some((6, 1)), "{msg}");
    assert!(
        msg.contains("plant.aero.cm_q = 500 is out of range: expected finite, |value| <= 100"),
        "{msg}"
    );

    // Array element: the pitch of the canopy attitude.
    let (err, msg, _) = load_err(&format!("{HEAD}[initial]\ncanopy_euler_deg = [0.0, 95.0, 0.0]\n"));
    assert_eq!(err.position, Some((5, 26)), "{msg}");
    assert!(
        msg.contains("initial.canopy_euler_deg[1] = 95 is out of range: expected (-89, 89)"),
        "{msg}"
    );

    // Inside an array of tables: the second band is higher than the first.
    let bands = "[[plant.gust_wind.bands]]\nreference_height_m = 1000.0\nsigma_mps = 0.5\nhorizontal_correlation_time_s = 10.0\nvertical_correlation_time_s = 10.0\n";
    let bands2 = bands.replace("1000.0", "2000.0");
    let (err, msg, _) = load_err(&format!("{HEAD}{bands}{bands2}"));
    assert_eq!(err.position, Some((10, 1)), "{msg}");
    assert!(
        msg.contains("plant.gust_wind.bands[1].reference_height_m = 2000 is out of range"),
        "{msg}"
    );

    // fsw and stop tables.
    let (err, msg, _) = load_err(&format!("{HEAD}[fsw]\nnav_fix_timeout_s = 0.0\n"));
    assert_eq!(err.position, Some((5, 1)), "{msg}");
    assert!(
        msg.contains("fsw.nav_fix_timeout_s = 0 is out of range: expected (0, 60]"),
        "{msg}"
    );
    let (err, msg, _) = load_err(&format!("{HEAD}[stop]\nstop_at_touchdown = false\nmax_time_s = 2e6\n"));
    assert_eq!(err.position, Some((6, 1)), "{msg}");
    assert!(
        msg.contains("stop.max_time_s = 2000000 is out of range: expected (0, 1e6]"),
        "{msg}"
    );

    // NaN is out of every range.
    let (err, msg, _) = load_err(&format!("{HEAD}[initial]\naltitude_m = nan\n"));
    assert_eq!(err.position, Some((5, 1)), "{msg}");
    assert!(msg.contains("initial.altitude_m = NaN is out of range"), "{msg}");
}

#[test]
fn out_of_range_default_points_at_its_table_and_says_so() {
    // chord_m = 0.05 makes the default thickness_m = 0.075 invalid (it must be < chord).
    let (err, msg, _) = load_err(&format!("{HEAD}\n[plant.geometry]\nchord_m = 0.05\n"));
    assert_eq!(err.position, Some((5, 1)), "{msg}");
    assert!(
        msg.contains("plant.geometry.thickness_m = 0.075 is out of range: expected (0, chord_m)"),
        "{msg}"
    );
    assert!(msg.contains("not set in this file: this is its default value"), "{msg}");
    assert!(matches!(err.kind, ScenarioErrorKind::Value { defaulted: true, .. }));
}

#[test]
fn syntax_error_names_file_line_column() {
    let (err, msg, path) = load_err(&format!("{HEAD}[plant.geometry\nspan_m = 3.0\n"));
    assert_eq!(err.position, Some((4, 16)), "{msg}");
    assert!(
        msg.starts_with(&format!("{}:4:16: TOML syntax error: ", path.display())),
        "{msg}"
    );
    assert!(matches!(err.kind, ScenarioErrorKind::Syntax { .. }));

    let (err, msg, _) = load_err(&format!("{HEAD}[plant.geometry]\nspan_m = = 3.0\n"));
    assert_eq!(err.position.map(|p| p.0), Some(5), "{msg}");
}

#[test]
fn missing_file_lists_the_builtins() {
    let err = scenario::load("/no/such/dir/scenario.toml").expect_err("must fail");
    let msg = err.to_string();
    assert!(matches!(err.kind, ScenarioErrorKind::NotFound { .. }));
    assert!(msg.contains("/no/such/dir/scenario.toml"), "{msg}");
    assert!(msg.contains("no file was found at path"), "{msg}");
    assert!(msg.contains("ballistic"), "{msg}");

    let err = scenario::load("balistic").expect_err("misspelt built-in");
    assert!(err.to_string().contains("no built-in scenario is named `balistic`"));
}

#[test]
fn missing_or_bad_scenario_table() {
    let (err, msg, _) = load_err("[plant]\n");
    assert_eq!(err.position, Some((1, 1)), "{msg}");
    assert!(msg.contains("missing field `scenario`"), "{msg}");

    let (err, msg, _) = load_err("# a comment\n[scenario]\nname = \"x\"\n");
    assert_eq!(err.position, Some((2, 1)), "{msg}");
    assert!(msg.contains("missing field `description`"), "{msg}");

    let (err, msg, _) = load_err("[scenario]\nname = \"\"\ndescription = \"d\"\n");
    assert_eq!(err.position, Some((2, 1)), "{msg}");
    assert!(
        msg.contains("scenario.name = \"\" is invalid: expected a non-empty name"),
        "{msg}"
    );

    let (err, msg, _) = load_err("[scenario]\nname = \"x\"\ndescription = \"\"\"two\nlines\"\"\"\n");
    assert_eq!(err.position, Some((3, 1)), "{msg}");
    assert!(msg.contains("scenario.description"), "{msg}");
}

#[test]
fn parse_reports_builtin_origin() {
    let err = scenario::parse("[scenario]\nname = 1\n", ScenarioOrigin::Builtin("x")).expect_err("bad");
    assert!(err.to_string().starts_with("builtin:x:2:8: "), "{err}");
}

#[test]
fn scenario_round_trips_through_toml() {
    let s = scenario::load("ballistic").unwrap().scenario;
    let text = toml::to_string(&s).expect("serializes");
    let back = scenario::parse(&text, ScenarioOrigin::Builtin("roundtrip"))
        .expect("reparses")
        .scenario;
    assert_eq!(back, s);
}

#[test]
fn an_attitude_law_for_another_actuator_than_the_plants_is_refused() {
    let text = format!(
        "{HEAD}[plant.attitude_actuator]\nkind = \"reaction_wheels\"\n\n[fsw.attitude]\nactuator = \"ideal_torque\"\n"
    );
    let (_, msg, path) = load_err(&text);
    assert!(
        msg.contains("fsw.attitude.actuator = \"ideal_torque\" is invalid")
            && msg.contains("kind = \"reaction_wheels\"")
            && msg.contains(&format!("{}:", path.display())),
        "{msg}"
    );
    // The plant may carry an actuator the law leaves off, and the matching pair loads.
    let (_dir, path) = file(&format!(
        "{HEAD}[plant.attitude_actuator]\nkind = \"reaction_wheels\"\n"
    ));
    assert!(scenario::load(path.to_str().unwrap()).is_ok());
    let (_dir, path) = file(&format!(
        "{HEAD}[plant.attitude_actuator]\nkind = \"ideal_torque\"\n\n[fsw.attitude]\nactuator = \"ideal_torque\"\n"
    ));
    assert!(scenario::load(path.to_str().unwrap()).is_ok());
}

#[test]
fn point_mass_keys_that_would_do_nothing_are_refused_at_their_line() {
    const PM: &str = "[plant]\ndynamics = \"point_mass\"\nwind_application = \"advective\"\n\n[plant.actuators]\nideal_actuators = true\n\n[fsw.wind_estimation]\nlever_arm_compensation = false\n";
    let (_dir, path) = file(&format!("{HEAD}{PM}"));
    assert!(scenario::load(path.to_str().unwrap()).is_ok());
    // Each line that contradicts the point mass is named, with the fix.
    for (from, to, key, line) in [
        (
            "wind_application = \"advective\"",
            "wind_application = \"aerodynamic\"",
            "plant.wind_application",
            6,
        ),
        (
            "ideal_actuators = true",
            "ideal_actuators = false",
            "plant.actuators.ideal_actuators",
            9,
        ),
        (
            "lever_arm_compensation = false",
            "lever_arm_compensation = true",
            "fsw.wind_estimation.lever_arm_compensation",
            12,
        ),
    ] {
        let (_, msg, path) = load_err(&format!("{HEAD}{}", PM.replace(from, to)));
        assert!(
            msg.contains(&format!("{}:{line}:", path.display()))
                && msg.contains(key)
                && msg.contains("with `[plant] dynamics = \"point_mass\"`"),
            "{msg}"
        );
    }
    let (_, msg, _) = load_err(&format!("{HEAD}{PM}\n[fsw.guidance]\nmode = \"constant_deflection\"\n"));
    assert!(
        msg.contains("fsw.guidance.mode") && msg.contains("\"ballistic\""),
        "{msg}"
    );
    // A bank history on the 9-DOF model would do nothing.
    let (_, msg, _) = load_err(&format!(
        "{HEAD}[plant.point_mass]\nbank_profile = [{{ start_time_s = 10.0, bank_deg = 20.0 }}]\n"
    ));
    assert!(
        msg.contains("plant.point_mass.bank_profile") && msg.contains("with the 9-DOF model"),
        "{msg}"
    );
    // Bank steps must increase in time and stay below 90°.
    let (_, msg, _) = load_err(&format!(
        "{HEAD}{PM}\n[plant.point_mass]\nbank_profile = [{{ start_time_s = 10.0, bank_deg = 20.0 }}, {{ start_time_s = 5.0, bank_deg = 0.0 }}]\n"
    ));
    assert!(msg.contains("start_time_s") && msg.contains("increasing"), "{msg}");
}
