//! Injected faults end to end (issue 22, docs/faults.md): a flight with `[[fault]]`
//! tables records each start and end on `/faults/injected` (valid against its schema),
//! its samples and pulleys show the faults where they are active, the summary from the log
//! is the run's, and the log replays bit for bit.

mod common;
use common::fly;
use std::ops::ControlFlow;

use interfaces::BusMessage;
use sil::log::{self, LogItem};
use sil::review::{self, ReplayOptions};
use sil::scenario::{self, ScenarioOrigin};

/// `landing_site` for 80 s with four faults early on.
fn faulty() -> scenario::LoadedScenario {
    let base = scenario::load("landing_site").expect("builtin");
    let source = format!(
        "{}\n{}",
        base.source.replace("max_time_s = 20000.0", "max_time_s = 80.0"),
        r#"
[[fault]]
component = "nav_fix"
kind = "off"
start_s = 10.0
duration_s = 10.0

[[fault]]
component = "motor_left"
kind = "stuck"
start_s = 30.0
duration_s = 30.0

[[fault]]
component = "air_data"
kind = "bias"
value = 2.0
start_s = 40.0

[[fault]]
component = "gyro"
kind = "noise"
factor = 5.0
start_s = 200.0
"#
    );
    scenario::parse(&source, ScenarioOrigin::File("faulty.toml".into())).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn faults_are_flown_recorded_and_replayed() {
    let dir = tempfile::tempdir().unwrap();
    let sc = faulty();
    let path = dir.path().join("f.mcap");
    let out = fly(&sc, 2, &path);
    // The gyro's noise starts after the end: three faults injected.
    assert_eq!(out.summary.faults_injected, 3);

    let mut events = Vec::new();
    let mut fixes = Vec::new();
    let mut pulley_left = Vec::new();
    let mut validator = None;
    log::stream_log(&path, |item| {
        if let LogItem::Message(m) = item {
            if m.topic == log::FAULTS_TOPIC {
                let v: serde_json::Value = serde_json::from_slice(m.data).unwrap();
                events.push((
                    v["index"].as_u64().unwrap(),
                    v["event"].as_str().unwrap().to_owned(),
                    m.log_time_ns,
                ));
                if validator.is_none() {
                    validator = Some(v);
                }
            } else if m.bus_topic().is_some() {
                match log::decode_bus(m.data).unwrap() {
                    BusMessage::NavFix(f) => fixes.push(f.header.time_us),
                    BusMessage::Motor(t) => pulley_left.push((t.header.time_us, t.pulley_angle_rad[0])),
                    _ => {}
                }
            }
        }
        ControlFlow::Continue(())
    })
    .unwrap();
    let s = |t: f64| (t * 1e9).round() as u64;
    assert_eq!(
        events,
        vec![
            (0, "start".to_owned(), s(10.0)),
            (0, "end".to_owned(), s(20.0)),
            (1, "start".to_owned(), s(30.0)),
            (2, "start".to_owned(), s(40.0)),
            (1, "end".to_owned(), s(60.0)),
        ]
    );
    // No fix in [10, 20) s; the 10 Hz fix elsewhere.
    assert!(!fixes.iter().any(|t| (10_000_000..20_000_000).contains(t)));
    assert_eq!(fixes.len(), 800 - 100);
    // The left pulley holds its angle over [30, 60) s, and turns again after.
    let held: Vec<f32> = pulley_left
        .iter()
        .filter(|(t, _)| (30_000_000..60_000_000).contains(t))
        .map(|(_, a)| *a)
        .collect();
    assert!(
        held.len() > 1000 && held.iter().all(|a| *a == held[0]),
        "{}",
        held.len()
    );

    // The channel's schema, from the file, accepts its records and rejects a wrong one.
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let channel = summary
        .channels
        .values()
        .find(|c| c.topic == log::FAULTS_TOPIC)
        .unwrap();
    let schema = channel.schema.as_ref().unwrap();
    assert_eq!(
        (schema.name.as_str(), schema.encoding.as_str()),
        ("sil.FaultEvent", "jsonschema")
    );
    let v = jsonschema::validator_for(&serde_json::from_slice(&schema.data).unwrap()).unwrap();
    let record = validator.unwrap();
    assert!(v.is_valid(&record), "{record}");
    let mut wrong = record.clone();
    wrong["component"] = serde_json::json!("rudder");
    assert!(!v.is_valid(&wrong));

    // The summary from the log alone is the run's; the log replays bit for bit.
    let from_log = review::summary_from_log(&path).unwrap();
    assert!(from_log.damage.is_none());
    assert_eq!(from_log.summary.faults_injected, 3);
    let mut printed = out.summary.clone();
    printed.wall_time_s = 0.0;
    assert_eq!(
        serde_json::to_string(&from_log.summary).unwrap(),
        serde_json::to_string(&printed).unwrap()
    );
    let report = review::replay(&path, &ReplayOptions::default()).unwrap();
    assert!(report.identical(), "{report:?}");

    // Same scenario, same seed: the same log, byte for byte; its CSV export carries the
    // faults once.
    let again = dir.path().join("g.mcap");
    fly(&sc, 2, &again);
    assert_eq!(std::fs::read(&again).unwrap(), bytes);
    let csv_dir = dir.path().join("csv");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_sil"))
        .args(["export", "--csv"])
        .arg(&csv_dir)
        .arg(&path)
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let text = std::fs::read_to_string(csv_dir.join("faults_injected.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time_s,component,event,index,kind,parameter"));
    assert_eq!(lines.next(), Some("10,nav_fix,start,0,off,0.0"));
}

#[test]
fn a_flight_without_faults_has_no_fault_channel() {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = scenario::load("landing_site").unwrap();
    sc.scenario.stop.max_time_s = 5.0;
    let path = dir.path().join("n.mcap");
    let out = fly(&sc, 0, &path);
    assert_eq!(out.summary.faults_injected, 0);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.channels.values().all(|c| c.topic != log::FAULTS_TOPIC));
}
