//! Reviewing logs: bit-exact replay of every built-in scenario, what-if replays, the
//! summary from the log alone, every channel decodable and valid against its schema,
//! damaged logs read up to the damage, and a bounded fuzz run of the log reader.

mod common;
use common::{fly, shortened};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::Command;

use proptest::prelude::*;
use sil::log::{self, LogItem};
use sil::review::{self, ReplayOptions};
use sil::run::{run, RunOptions};
use sil::scenario;

fn sil_bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sil"))
}

/// (topic, time, sequence, bytes) of one message.
type Message = (String, u64, u32, Vec<u8>);

/// (topic, time, sequence, bytes) of every message, in file order.
fn messages(path: &Path) -> (Vec<Message>, Option<log::Damage>) {
    let mut out = Vec::new();
    let end = log::stream_log(path, |item| {
        if let LogItem::Message(m) = item {
            out.push((m.topic.to_owned(), m.log_time_ns, m.sequence, m.data.to_vec()));
        }
        ControlFlow::Continue(())
    })
    .expect("readable");
    (out, end.damage)
}

#[test]
fn every_builtin_scenario_replays_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let names: Vec<String> = scenario::builtin_list().into_iter().map(|(n, _)| n).collect();
    assert!(names.len() >= 20, "{names:?}");
    for name in &names {
        // 400 s covers every law's start (heading steps at 300 s, the blast at 200 s,
        // the spiral at 300 s) and every estimator's first updates.
        let sc = shortened(name, 400.0);
        let path = dir.path().join(format!("{name}.mcap"));
        let out = fly(&sc, 3, &path);
        let report = review::replay(&path, &ReplayOptions::default()).expect("replay");
        assert!(
            report.first_divergence.is_none(),
            "{name}: {:?}",
            report.first_divergence
        );
        assert!(report.identical(), "{name}: {report:?}");
        assert_eq!(report.frames_compared, out.summary.frames_from_fsw, "{name}");
        assert_eq!(report.frames_identical, report.frames_compared, "{name}");
        assert_eq!(report.frames_fed, out.summary.frames_to_fsw, "{name}");
        // The summary from the log alone is the run's, field for field.
        let from_log = review::summary_from_log(&path).expect("summary");
        assert!(from_log.damage.is_none(), "{name}");
        let mut printed = out.summary.clone();
        printed.wall_time_s = 0.0;
        assert_eq!(
            serde_json::to_string(&from_log.summary).unwrap(),
            serde_json::to_string(&printed).unwrap(),
            "{name}"
        );
        std::fs::remove_file(&path).unwrap();
    }
}

#[test]
fn the_fast_attitude_loop_trades_a_gyro_sample_for_a_torque_at_200_hz() {
    use interfaces::rates::{ATTITUDE_FAST_DT_US, FSW_DT_US};
    let dir = tempfile::tempdir().unwrap();
    let sc = shortened("gust_attitude", 5.0);
    assert!(sc.scenario.fsw.attitude.fast_loop);
    let inline = dir.path().join("inline.mcap");
    let out = fly(&sc, 2, &inline);
    let (msgs, damage) = messages(&inline);
    assert!(damage.is_none());
    let times = |topic: &str| -> Vec<u64> { msgs.iter().filter(|m| m.0 == topic).map(|m| m.1 / 1000).collect() };
    // 500 fsw ticks: gyro, tick boundary and torque on every 5 ms, the rest every 10 ms.
    let every = |step_us: u64, n: u64| (0..n).map(|k| k * step_us).collect::<Vec<_>>();
    assert_eq!(times("/plant/gyro"), every(ATTITUDE_FAST_DT_US, 1000));
    assert_eq!(times("/plant/tick"), every(ATTITUDE_FAST_DT_US, 1000));
    assert_eq!(times("/fsw/payload_torque"), every(ATTITUDE_FAST_DT_US, 1000));
    assert_eq!(times("/fsw/actuator"), every(FSW_DT_US, 500));
    assert_eq!(times("/plant/attitude"), every(FSW_DT_US, 500));
    assert_eq!(
        out.summary.frames_from_fsw,
        msgs.iter().filter(|m| m.0.starts_with("/fsw/")).count() as u64
    );
    // Two threads joined by channels give the same bytes as one thread.
    let threaded = dir.path().join("threaded.mcap");
    run(
        &sc,
        &RunOptions {
            seed: 2,
            out: Some(threaded.clone()),
            progress: false,
            single_thread: false,
            pil: None,
            stop: None,
        },
    )
    .expect("run");
    assert_eq!(std::fs::read(&inline).unwrap(), std::fs::read(&threaded).unwrap());
    // A scenario without it has no sub-ticks.
    let plain = dir.path().join("plain.mcap");
    fly(&shortened("gust_uncontrolled", 1.0), 2, &plain);
    let (msgs, _) = messages(&plain);
    assert!(msgs
        .iter()
        .filter(|m| m.0.starts_with("/plant/") || m.0.starts_with("/fsw/"))
        .all(|m| (m.1 / 1000) % FSW_DT_US == 0));
}

#[test]
fn a_whole_descent_with_sensor_noise_logs_under_150_mb() {
    // The largest log of the built-in scenarios: Table 13.1 sensor noise, gusts and the
    // navigation filter (noisy f32 samples compress least), every reviewer channel.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("nav.mcap");
    let out = fly(&scenario::load("blast_of_wind_nav").unwrap(), 0, &log);
    assert!(out.summary.touched_down && out.summary.descent_time_s.is_some_and(|t| t > 6000.0));
    let size = std::fs::metadata(&log).unwrap().len();
    assert!(size < 150_000_000, "log of {size} bytes");
    // Every bus message of the descent comes back: three to five fsw frames a tick.
    let mut fsw_messages = 0u64;
    let end = log::stream_log(&log, |item| {
        if let LogItem::Message(m) = item {
            fsw_messages += u64::from(m.bus_topic().is_some_and(|t| t.from_fsw()));
        }
        ControlFlow::Continue(())
    })
    .unwrap();
    assert!(end.damage.is_none());
    assert_eq!(fsw_messages, out.summary.frames_from_fsw);
}

#[test]
fn full_blast_of_wind_through_the_cli_replays_and_summarises_identically() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("blast.mcap");
    let summary_path = dir.path().join("blast.json");
    let run = sil_bin()
        .args(["run", "--quiet", "--scenario", "blast_of_wind", "--out"])
        .arg(&log)
        .arg("--summary")
        .arg(&summary_path)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    // A whole descent with every reviewer channel stays under 150 MB.
    let size = std::fs::metadata(&log).unwrap().len();
    assert!(size < 150_000_000, "log of {size} bytes");
    let replay = sil_bin().arg("replay").arg(&log).output().unwrap();
    let text = String::from_utf8_lossy(&replay.stdout);
    assert_eq!(
        replay.status.code(),
        Some(0),
        "{text}{}",
        String::from_utf8_lossy(&replay.stderr)
    );
    assert!(text.contains("verdict: IDENTICAL"), "{text}");
    let summary = sil_bin().args(["summary", "--json"]).arg(&log).output().unwrap();
    assert!(summary.status.success(), "{}", String::from_utf8_lossy(&summary.stderr));
    let mut printed: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary_path).unwrap()).unwrap();
    let from_log: serde_json::Value = serde_json::from_slice(&summary.stdout).unwrap();
    printed["wall_time_s"] = serde_json::json!(0.0);
    assert_eq!(from_log, printed);
    assert_eq!(from_log["touched_down"], true);
}

#[test]
fn what_if_with_half_the_yaw_rate_bandwidth_diverges_at_the_heading_step() {
    let dir = tempfile::tempdir().unwrap();
    let sc = shortened("s_maneuver", 420.0);
    let path = dir.path().join("s.mcap");
    fly(&sc, 0, &path);
    let omega_r = sc.scenario.fsw.guidance.yaw_rate_bandwidth_radps;
    let out = dir.path().join("what_if.mcap");
    let options = ReplayOptions {
        sets: vec![format!("fsw.guidance.yaw_rate_bandwidth_radps={}", omega_r / 2.0)],
        config: None,
        out: Some(out.clone()),
    };
    let report = review::replay(&path, &options).expect("what-if");
    // Until the heading command steps to 180° at 300 s, ψ_cmd = ψ = 0 and r = 0 exactly:
    // the NDI inner loop's output does not depend on ω_r. The first tick of the step is
    // the first that differs, and its first differing field is δa desired (10.14), which
    // scales with ω_r; the commanded δa is saturated at δ_max in both.
    let d = report.first_divergence.as_ref().expect("diverges");
    assert_eq!(d.time_s, 300.0, "{d}");
    assert_eq!(d.topic, "/fsw/telemetry", "{d}");
    assert_eq!(d.field, "telemetry.delta_a_desired_m", "{d}");
    let recorded: f64 = d.recorded.parse().unwrap();
    let replayed: f64 = d.replayed.parse().unwrap();
    assert!((recorded / replayed - 2.0).abs() < 1e-5, "{d}");
    assert!(
        report.changes[0].contains("yaw_rate_bandwidth_radps"),
        "{:?}",
        report.changes
    );
    assert!(report
        .signal_diffs
        .iter()
        .any(|s| s.signal == "/fsw/actuator.delta_a_m" && s.max_abs_diff > 1e-3));
    // Frames before the step are identical: 300 s of 3 (or 5) fsw frames per tick.
    assert!(report.frames_identical >= 300 * 100 * 3, "{}", report.frames_identical);
    // The what-if log holds both, side by side.
    let (msgs, damage) = messages(&out);
    assert!(damage.is_none());
    let count = |topic: &str| msgs.iter().filter(|m| m.0 == topic).count();
    assert_eq!(count("/fsw/telemetry"), count("/replay/fsw/telemetry"));
    assert!(count("/replay/fsw/actuator") > 40_000);
    // A plain replay of the same log is identical; a plant key is refused.
    assert!(review::replay(&path, &ReplayOptions::default()).unwrap().identical());
    let err = review::replay(
        &path,
        &ReplayOptions {
            sets: vec!["plant.geometry.payload_mass_kg=210".into()],
            ..ReplayOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("not a flight-software parameter"), "{err}");
    let err = review::replay(
        &path,
        &ReplayOptions {
            sets: vec!["fsw.guidance.yaw_rate_bandwith_radps=5".into()],
            ..ReplayOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("has no key `yaw_rate_bandwith_radps`") && err.contains("yaw_rate_bandwidth_radps"),
        "{err}"
    );
}

#[test]
fn a_what_if_config_file_changes_the_same_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let sc = shortened("s_maneuver", 305.0);
    let path = dir.path().join("s.mcap");
    fly(&sc, 0, &path);
    let config = dir.path().join("gains.toml");
    std::fs::write(&config, "[fsw.guidance]\nyaw_rate_bandwidth_radps = 5.0\n").unwrap();
    let out = sil_bin()
        .arg("replay")
        .arg(&path)
        .arg("--config")
        .arg(&config)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        text.contains("verdict: DIVERGED") && text.contains("telemetry.delta_a_desired_m"),
        "{text}"
    );
    assert!(text.contains("t = 300.000 s"), "{text}");
}

#[test]
fn every_channel_decodes_with_the_mcap_reader_and_json_matches_its_schema() {
    let dir = tempfile::tempdir().unwrap();
    let sc = shortened("blast_of_wind_nav", 300.0);
    let path = dir.path().join("b.mcap");
    fly(&sc, 1, &path);
    let bytes = std::fs::read(&path).unwrap();
    let mut validators: BTreeMap<u16, jsonschema::Validator> = BTreeMap::new();
    let mut per_topic: BTreeMap<String, u64> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.expect("the mcap crate reads every message");
        *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
        match m.channel.message_encoding.as_str() {
            "sil-bus-block" => {
                assert_eq!(m.channel.topic, "/bus");
                assert_eq!(m.channel.schema.as_ref().unwrap().name, "sil::bus_block");
                let records = sil::bus_block::split_block(&m.data).expect("a bus block splits");
                assert_eq!(records[0].time_ns, m.log_time);
                for r in records {
                    let msg = log::decode_bus(&r.body).expect("postcard body decodes");
                    assert_eq!(msg.topic(), r.topic);
                    assert_eq!(msg.header().seq, r.seq);
                    assert_eq!(msg.header().time_us * 1000, r.time_ns);
                    *per_topic.entry(r.topic.name().to_owned()).or_default() += 1;
                }
            }
            "json" => {
                let schema = m.channel.schema.as_ref().expect("every JSON channel has a schema");
                assert_eq!(schema.encoding, "jsonschema");
                let validator = validators.entry(m.channel.id).or_insert_with(|| {
                    let s: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
                    jsonschema::validator_for(&s).unwrap()
                });
                let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
                let errors: Vec<String> = validator.iter_errors(&v).map(|e| e.to_string()).collect();
                assert!(errors.is_empty(), "{} at {}: {errors:?}", m.channel.topic, m.log_time);
            }
            other => panic!("unexpected encoding {other} on {}", m.channel.topic),
        }
    }
    for topic in [
        "/plant/truth",
        "/plant/end",
        "/foxglove/location",
        "/foxglove/tf",
        "/json/fsw/telemetry",
        "/json/fsw/actuator",
        "/json/fsw/nav",
        "/json/fsw/atmosphere",
        "/json/fsw/payload_torque",
        "/json/plant/gyro",
        "/json/plant/attitude",
        "/json/plant/nav_fix",
        "/json/plant/air_data",
        "/json/plant/motor",
        "/json/plant/tick",
        "/fsw/actuator",
        "/plant/gyro",
    ] {
        assert!(per_topic.get(topic).copied().unwrap_or(0) > 0, "{topic}: {per_topic:?}");
    }
    // Rates: truth and tf at 10 Hz, the JSON mirrors at 5 Hz, the location at 1 Hz.
    assert_eq!(per_topic["/plant/truth"], 3000);
    assert_eq!(per_topic["/foxglove/tf"], 3000);
    assert_eq!(per_topic["/json/fsw/telemetry"], 1500);
    // What the fsw saw, mirrored at the same rate: the 10 Hz fix and the 50 Hz air data
    // alike.
    assert_eq!(per_topic["/json/plant/nav_fix"], 1500);
    assert_eq!(per_topic["/json/plant/air_data"], 1500);
    assert_eq!(per_topic["/foxglove/location"], 300);
    assert_eq!(per_topic["/fsw/telemetry"], 30_000);
    // Schemas reject a message of the wrong shape (the validation can fail).
    let telemetry_schema = mcap::Summary::read(&bytes)
        .unwrap()
        .unwrap()
        .channels
        .values()
        .find(|c| c.topic == "/json/fsw/telemetry")
        .and_then(|c| c.schema.clone())
        .unwrap();
    let s: serde_json::Value = serde_json::from_slice(&telemetry_schema.data).unwrap();
    let v = jsonschema::validator_for(&s).unwrap();
    assert!(!v.is_valid(&serde_json::json!({"mode": "Init"})));
}

/// A flight whose log has several chunks, for the damage tests.
fn multi_chunk_log(dir: &Path) -> PathBuf {
    let sc = shortened("blast_of_wind", 600.0);
    let path = dir.join("full.mcap");
    fly(&sc, 0, &path);
    path
}

#[test]
fn a_log_cut_at_half_its_bytes_yields_what_precedes_and_fails_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let full = multi_chunk_log(dir.path());
    let bytes = std::fs::read(&full).unwrap();
    let (all, damage) = messages(&full);
    assert!(damage.is_none());
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let (some, damage) = messages(&cut);
    let damage = damage.expect("the cut is reported");
    assert!(damage.reason.contains("ends inside"), "{damage}");
    assert!(damage.offset <= bytes.len() as u64 / 2);
    // Every message before the cut, exactly; roughly half of them.
    assert!(
        some.len() > all.len() / 3 && some.len() < all.len(),
        "{} of {}",
        some.len(),
        all.len()
    );
    assert_eq!(&all[..some.len()], &some[..]);
    // The commands say where and why, and exit 1.
    for args in [
        vec!["summary"],
        vec!["replay"],
        vec!["inspect"],
        vec!["export", "--csv"],
        vec!["plot", "--out"],
    ] {
        let mut c = sil_bin();
        c.args(&args);
        if args[0] == "export" {
            c.arg(dir.path().join("csv"));
        }
        if args[0] == "plot" {
            c.arg(dir.path().join("plots"));
        }
        let out = c.arg(&cut).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("cut.mcap") && err.contains("reading stopped at byte"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // The replay of what there is finds no divergence.
    let report = review::replay(&cut, &ReplayOptions::default()).unwrap();
    assert!(report.first_divergence.is_none() && report.frames_compared > 10_000);
    assert!(!report.identical(), "an incomplete log is not a verdict of identity");
    // The CSV export of the cut log holds the messages before the cut.
    let csv = std::fs::read_to_string(dir.path().join("csv").join("plant_truth.csv")).unwrap();
    let truth_rows = some.iter().filter(|m| m.0 == "/plant/truth").count();
    assert_eq!(csv.lines().count(), truth_rows + 1);
}

#[test]
fn a_flipped_byte_stops_reading_at_its_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let full = multi_chunk_log(dir.path());
    let mut bytes = std::fs::read(&full).unwrap();
    let (all, _) = messages(&full);
    let at = bytes.len() * 2 / 3;
    bytes[at] ^= 0x10;
    let bad = dir.path().join("flipped.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let (some, damage) = messages(&bad);
    let damage = damage.expect("the damage is reported");
    assert!(damage.offset <= at as u64, "{damage}");
    assert!(!some.is_empty() && some.len() < all.len());
    assert_eq!(&all[..some.len()], &some[..], "only intact messages, in order");
    let out = sil_bin().arg("summary").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn replay_refuses_a_log_of_another_schema_or_fsw_version() {
    let dir = tempfile::tempdir().unwrap();
    let meta_for = |schema: u32, fsw: &str| {
        let mut m = log::LogMetadata::new("ballistic", &scenario::load("ballistic").unwrap().source, 0);
        m.schema_version = schema;
        for (c, v) in &mut m.crate_versions {
            if c == "fsw" {
                *v = fsw.to_owned();
            }
        }
        m
    };
    for (schema, fsw, what) in [
        (
            interfaces::SCHEMA_VERSION + 1,
            env!("CARGO_PKG_VERSION"),
            "message schema",
        ),
        (interfaces::SCHEMA_VERSION, "0.0.1", "fsw version"),
    ] {
        let path = dir.path().join("old.mcap");
        let w = log::LogWriter::create(&path, &meta_for(schema, fsw)).unwrap();
        w.finish().unwrap();
        let out = sil_bin().arg("replay").arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("cannot replay a log of") && err.contains(what), "{err}");
    }
    // Not a SIL log at all.
    let path = dir.path().join("plain.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&path).unwrap())).unwrap();
        w.finish().unwrap();
    }
    let out = sil_bin().arg("replay").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a SIL log"));
}

/// A small log of a real flight, written once per test process.
fn small_log() -> &'static (Vec<u8>, Vec<Message>) {
    static LOG: std::sync::OnceLock<(Vec<u8>, Vec<Message>)> = std::sync::OnceLock::new();
    LOG.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("small.mcap");
        fly(&shortened("blast_of_wind", 12.0), 0, &path);
        let bytes = std::fs::read(&path).unwrap();
        let (msgs, damage) = messages(&path);
        assert!(damage.is_none());
        (bytes, msgs)
    })
}

fn read_mutated(bytes: &[u8], name: &str) -> Result<(Vec<Message>, Option<log::Damage>), String> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    let mut out = Vec::new();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        log::stream_log(&path, |item| {
            if let LogItem::Message(m) = item {
                out.push((m.topic.to_owned(), m.log_time_ns, m.sequence, m.data.to_vec()));
            }
            ControlFlow::Continue(())
        })
    }))
    .map_err(|_| "the reader panicked".to_owned())?;
    match r {
        Ok(end) => Ok((out, end.damage)),
        Err(e) => Err(e.to_string()),
    }
}

proptest! {
    // Bounded fuzz run of the log reader (part of `make test`): random cuts, byte flips
    // and garbage splices of a real log never panic; a cut yields an exact prefix.
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn fuzz_cut_logs_read_a_prefix(frac in 0.0f64..1.0) {
        let (bytes, all) = small_log();
        let len = ((bytes.len() as f64) * frac) as usize;
        match read_mutated(&bytes[..len], "cut.mcap") {
            Ok((some, damage)) => {
                prop_assert!(damage.is_some() || len == bytes.len());
                prop_assert_eq!(&all[..some.len()], &some[..]);
            }
            Err(e) => prop_assert!(len < 64 && !e.contains("panicked"), "{}", e),
        }
    }

    #[test]
    fn fuzz_flipped_and_spliced_logs_never_panic(
        flips in proptest::collection::vec((0.0f64..1.0, 1u8..=255), 1..8),
        splice in proptest::option::of((0.0f64..1.0, proptest::collection::vec(any::<u8>(), 1..64))),
    ) {
        let (bytes, all) = small_log();
        let mut b = bytes.clone();
        for (at, mask) in flips {
            let i = ((b.len() as f64) * at) as usize % b.len();
            b[i] ^= mask;
        }
        if let Some((at, garbage)) = splice {
            let i = ((b.len() as f64) * at) as usize;
            b.splice(i..i, garbage);
        }
        match read_mutated(&b, "mutated.mcap") {
            Ok((some, _)) => prop_assert!(some.len() <= all.len() + 1),
            Err(e) => prop_assert!(!e.contains("panicked"), "{}", e),
        }
    }
}

#[test]
fn the_foxglove_layout_plots_fields_that_a_log_has() {
    let dir = tempfile::tempdir().unwrap();
    // topic → every field path of its first message (`a.b[2]`), of a flight with the
    // navigation filter and of one in guidance mode landing_site (/fsw/landing).
    let mut fields: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (name, seconds) in [("blast_of_wind_nav", 20.0), ("landing_site", 5.0)] {
        let path = dir.path().join(format!("{name}.mcap"));
        fly(&shortened(name, seconds), 0, &path);
        let (msgs, _) = messages(&path);
        for (topic, _, _, data) in &msgs {
            if fields.contains_key(topic) || !topic.starts_with('/') {
                continue;
            }
            let value = match log::decode_bus(data) {
                Ok(m)
                    if !topic.starts_with("/json")
                        && !topic.starts_with("/foxglove")
                        && topic != "/plant/truth"
                        && topic != "/plant/end" =>
                {
                    review::bus_json(&m)
                }
                _ => serde_json::from_slice(data).unwrap(),
            };
            fields.insert(
                topic.clone(),
                review::flatten_json(&value).into_iter().map(|(k, _)| k).collect(),
            );
        }
    }
    assert!(fields.contains_key("/json/fsw/landing"), "{:?}", fields.keys());
    let layout: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tools/foxglove/titan_review_layout.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let mut checked = 0;
    for (id, config) in layout["configById"].as_object().unwrap() {
        if !id.starts_with("Plot!") && !id.starts_with("StateTransitions!") {
            continue;
        }
        for p in config["paths"].as_array().unwrap() {
            let path = p["value"].as_str().unwrap();
            // `/topic.field[i].@modifier` → topic, field.
            let path = path.split(".@").next().unwrap();
            let (topic, field) = path.split_once('.').unwrap();
            let have = fields.get(topic).unwrap_or_else(|| panic!("{id}: no channel {topic}"));
            assert!(
                have.iter().any(|f| f == field),
                "{id}: {topic} has no field {field}: {have:?}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 46, "{checked}");
    assert_eq!(
        layout["configById"]["map!titanmap"]["followTopic"],
        "/foxglove/location"
    );
    assert!(fields.contains_key("/foxglove/tf"));
}

#[test]
fn a_message_index_whose_opcode_reads_as_a_message_is_damage() {
    // Found by `make fuzz-log`: bit 1 of a message index's opcode (0x07) makes it a
    // message record (0x05) outside any chunk, whose body parses as a message of the
    // index's channel. The writer keeps every message in a chunk: such a record is damage,
    // and what was read before it is an exact prefix.
    let (bytes, intact) = small_log();
    let mut pos = 8usize;
    let mut first_index_after_chunk = None;
    let mut seen_chunk = false;
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        if op == 0x06 {
            seen_chunk = true;
        } else if op == 0x07 && seen_chunk {
            first_index_after_chunk = Some(pos);
            break;
        }
        pos += 9 + len;
    }
    let at = first_index_after_chunk.expect("the log has message indexes after its first chunk");
    let mut b = bytes.clone();
    b[at] ^= 0x02;
    let (msgs, damage) = read_mutated(&b, "index_as_message.mcap").unwrap();
    let damage = damage.expect("the stray message record is reported");
    assert!(damage.reason.contains("outside any chunk"), "{}", damage.reason);
    assert_eq!(damage.offset, at as u64);
    assert!(msgs.len() < intact.len());
    assert_eq!(msgs[..], intact[..msgs.len()], "an exact prefix");
}

#[test]
fn a_changed_byte_in_the_stored_scenario_is_damage_not_a_divergence() {
    // The scenario lives in a metadata record, outside the chunks and their CRCs; the
    // data section's CRC (MCAP DataEnd) covers it.
    let (bytes, _) = small_log();
    let needle = b"lateral_velocity_gain = 1e-2";
    let at = bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .expect("the stored scenario holds the PD gain");
    let mut b = bytes.clone();
    b[at + needle.len() - 4] = b'3'; // 1e-2 → 3e-2
    let (_, damage) = read_mutated(&b, "scenario_edited.mcap").unwrap();
    let damage = damage.expect("a changed scenario byte is reported");
    assert!(damage.reason.contains("data section's CRC-32"), "{}", damage.reason);
    // The intact log reads without damage.
    assert!(read_mutated(bytes, "intact.mcap").unwrap().1.is_none());
}

#[test]
fn an_output_that_would_overwrite_an_input_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("flight.mcap");
    let (bytes, _) = small_log();
    std::fs::write(&log_path, bytes).unwrap();
    // Run `sil` with `args`; (exit status, stderr).
    let sil = |args: &[&std::ffi::OsStr]| {
        let out = sil_bin().args(args).output().unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let run_1s = ["run", "--quiet", "--scenario", "ballistic", "--max-time-s", "1"].map(std::ffi::OsStr::new);
    // What-if into the replayed log itself (spelled another way).
    let same = dir.path().join(".").join("flight.mcap");
    let set = ["--set", "fsw.guidance.lateral_velocity_gain=0.02", "--out"].map(std::ffi::OsStr::new);
    let (code, err) = sil(&[
        &[std::ffi::OsStr::new("replay"), log_path.as_os_str()],
        &set[..],
        &[same.as_os_str()],
    ]
    .concat());
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("is the same file as the log"), "{err}");
    assert_eq!(std::fs::read(&log_path).unwrap(), *bytes, "the log is intact");
    // --summary onto --out, and --out onto a directory: refused before the flight.
    let x = dir.path().join("x.mcap");
    let flags = ["--out", "--summary"].map(std::ffi::OsStr::new);
    let (code, err) = sil(&[&run_1s[..], &[flags[0], x.as_os_str(), flags[1], x.as_os_str()]].concat());
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("--summary") && err.contains("same file as --out"), "{err}");
    assert!(!x.exists());
    let (code, err) = sil(&[&run_1s[..], &[flags[0], dir.path().as_os_str()]].concat());
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("that is a directory"), "{err}");
    // A summary into a directory that does not exist yet: created.
    let deep = dir.path().join("new/dir/s.json");
    let (code, err) = sil(&[&run_1s[..], &[flags[1], deep.as_os_str()]].concat());
    assert_eq!(code, Some(0), "{err}");
    assert!(deep.exists());
}
