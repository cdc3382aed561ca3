//! The `sil` binary: exit status and messages on good and bad input.

use std::process::Command;

fn sil() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sil"))
}

#[test]
fn scenarios_lists_ballistic_with_its_description() {
    let out = sil().arg("scenarios").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("ballistic "))
        .expect("ballistic listed");
    assert!(line.contains("40 km"), "{line}");
}

#[test]
fn bad_scenario_file_fails_with_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("typo.toml");
    std::fs::write(
        &path,
        "[scenario]\nname = \"typo\"\ndescription = \"d\"\n\n[plant.geometry]\nspann_m = 3.0\n",
    )
    .unwrap();
    let out = sil()
        .args(["run", "--scenario"])
        .arg(&path)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("typo.toml:6:1"), "{err}");
    assert!(err.contains("spann_m"), "{err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn out_of_range_value_fails_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("range.toml");
    std::fs::write(
        &path,
        "[scenario]\nname = \"r\"\ndescription = \"d\"\n[initial]\naltitude_m = -5.0\n",
    )
    .unwrap();
    let out = sil().args(["run", "--scenario"]).arg(&path).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("range.toml:5:"), "{err}");
    assert!(err.contains("initial.altitude_m"), "{err}");
}

#[test]
fn unknown_scenario_name_lists_the_builtins() {
    let out = sil().args(["run", "--scenario", "balistic"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("ballistic"), "{err}");
}

#[test]
fn wrong_cli_argument_is_a_usage_error() {
    let out = sil()
        .args(["run", "--scenario", "ballistic", "--seed", "minus-one"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--seed"), "{err}");
}

#[test]
fn truncated_log_is_reported_not_panicked_on() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("short.mcap");
    let scenario = dir.path().join("short.toml");
    std::fs::write(
        &scenario,
        "[scenario]\nname = \"short\"\ndescription = \"d\"\n[plant.sensors]\nperfect_sensors = true\n[stop]\nmax_time_s = 30.0\n",
    )
    .unwrap();
    let run = sil()
        .args(["run", "--quiet", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&log)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let bytes = std::fs::read(&log).unwrap();
    std::fs::write(&log, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let out = sil().arg("inspect").arg(&log).output().unwrap();
    // What precedes the cut is listed; the damage is an error (exit 1) saying where.
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("truncated"), "{text}");
    assert!(text.contains("/plant/tick"), "{text}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("short.mcap") && err.contains("reading stopped at byte"),
        "{err}"
    );
    // A file that is not MCAP at all: clear error, exit 1.
    std::fs::write(&log, b"not an mcap file").unwrap();
    let out = sil().arg("inspect").arg(&log).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8(out.stderr).unwrap().contains("short.mcap"));
}

#[test]
fn ctrl_c_ends_a_run_after_the_current_tick_and_finishes_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("interrupted.mcap");
    let child = sil()
        .args(["run", "--quiet", "--scenario", "blast_of_wind_nav", "--out"])
        .arg(&log)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The log exists once the handler is installed and the flight starts; then half a
    // second into the flight (a whole descent takes ≈ 10 s), long before its end.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while !log.exists() && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted by SIGINT (Ctrl-C) at t = "), "{err}");
    // The summary of the flight so far is printed and recorded; the log reads to its end.
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["touched_down"], false);
    let flown_s = summary["sim_time_s"].as_f64().unwrap();
    assert!(flown_s > 10.0 && flown_s < 6000.0, "{flown_s}");
    let contents = sil::log::read_log(&log).unwrap();
    assert!(contents.damage.is_none(), "{:?}", contents.damage);
    assert_eq!(contents.metadata["summary"]["touched_down"], "false");
    let last_tick = contents
        .messages
        .iter()
        .filter(|m| m.topic == "/plant/tick")
        .map(|m| m.log_time_ns)
        .max()
        .unwrap();
    assert!(
        (last_tick as f64 * 1e-9 - flown_s).abs() < 0.011,
        "{last_tick} ns vs {flown_s} s"
    );
}
