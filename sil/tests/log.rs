//! MCAP logs: round trip, layout, determinism, truncated and garbage files.

use std::collections::BTreeMap;
use std::path::Path;

use interfaces::{ActuatorCommand, BusMessage, GyroSample, Header, MotorTelemetry, TickSync, Topic};
use serde::Serialize;
use sil::log::{self, LogContents, LogError, LogMetadata, LogWriter, LoggedMessage};

#[derive(Serialize)]
struct Truth {
    time_s: f64,
    altitude_m: f64,
    velocity_ned_mps: [f64; 3],
}

const SOURCE: &str = "[scenario]\nname = \"ballistic\"\ndescription = \"d\"\n";

fn header(seq: u32, time_us: u64) -> Header {
    Header { seq, time_us }
}

fn body(msg: &BusMessage) -> Vec<u8> {
    postcard::to_allocvec(msg).unwrap()
}

/// Write a small run: `ticks` fsw ticks at 50 Hz, gyro + tick + actuator every tick,
/// motor telemetry and truth every 5th, one flush (chunk boundary) midway.
fn write_run(path: &Path, ticks: u32) -> Vec<LoggedMessage> {
    let meta = LogMetadata::new("ballistic", SOURCE, 42);
    let mut w = LogWriter::create(path, &meta).expect("create");
    let mut expected = Vec::new();
    let mut push = |topic: &str, t: u64, seq: u32, data: Vec<u8>| {
        expected.push(LoggedMessage {
            topic: topic.to_owned(),
            log_time_ns: t * 1000,
            sequence: seq,
            data,
        });
    };
    for k in 0..ticks {
        let t = u64::from(k) * 20_000;
        if k == ticks / 2 {
            w.flush().expect("flush");
        }
        // Written out of channel order within a tick: reading sorts by (time, channel).
        let a = body(&BusMessage::Actuator(ActuatorCommand {
            header: header(k, t),
            motor_voltage_v: [0.01 * k as f32, -0.02],
            delta_a_m: 1e-3 * (k % 5) as f32,
            delta_s_m: 0.0,
            valid: true,
        }));
        w.write_bus_body(Topic::Actuator, &a).unwrap();
        push("/fsw/actuator", t, k, a);
        let g = body(&BusMessage::Gyro(GyroSample {
            header: header(k, t),
            omega_payload_body_radps: [0.1, -0.2 * k as f32, 0.3],
            valid: true,
        }));
        w.write_bus_body(Topic::Gyro, &g).unwrap();
        push("/plant/gyro", t, k, g);
        if k % 5 == 0 {
            let n = body(&BusMessage::Motor(MotorTelemetry {
                header: header(k / 5, t),
                pulley_angle_rad: [k as f32, 1.0],
                ..MotorTelemetry::default()
            }));
            w.write_bus_body(Topic::Motor, &n).unwrap();
            push("/plant/motor", t, k / 5, n);
            let truth = Truth {
                time_s: t as f64 * 1e-6,
                altitude_m: 40_000.0 - f64::from(k),
                velocity_ned_mps: [10.0, 0.0, 3.0],
            };
            w.write_truth(t, k / 5, &truth).unwrap();
            push("/plant/truth", t, k / 5, serde_json::to_vec(&truth).unwrap());
        }
        let tick = body(&BusMessage::Tick(TickSync {
            header: header(k, t),
            tick: u64::from(k),
        }));
        w.write_bus_body(Topic::Tick, &tick).unwrap();
        push("/plant/tick", t, k, tick);
    }
    w.write_summary([("outcome", "touchdown".to_owned()), ("ticks", ticks.to_string())])
        .unwrap();
    w.finish().expect("finish");
    // Channel order is Topic::ALL then truth.
    let order = |topic: &str| {
        Topic::ALL
            .iter()
            .position(|t| t.name() == topic)
            .unwrap_or(Topic::ALL.len())
    };
    expected.sort_by_key(|m| (m.log_time_ns, order(&m.topic)));
    expected
}

#[test]
fn round_trip_messages_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let expected = write_run(&path, 20);
    let contents = log::read_log(&path).expect("read");
    assert!(!contents.truncated);
    assert_eq!(contents.messages.len(), 20 * 3 + 4 * 2);
    assert_eq!(contents.messages, expected);
    // Concrete first messages: t = 0, channel order gyro, motor, tick, actuator, truth.
    let first: Vec<(&str, u64, u32)> = contents.messages[..5]
        .iter()
        .map(|m| (m.topic.as_str(), m.log_time_ns, m.sequence))
        .collect();
    assert_eq!(
        first,
        [
            ("/plant/gyro", 0, 0),
            ("/plant/motor", 0, 0),
            ("/plant/tick", 0, 0),
            ("/fsw/actuator", 0, 0),
            ("/plant/truth", 0, 0)
        ]
    );
    let last = contents.messages.last().unwrap();
    assert_eq!(
        (last.topic.as_str(), last.log_time_ns, last.sequence),
        ("/fsw/actuator", 19 * 20_000_000, 19)
    );
    let truth: serde_json::Value = serde_json::from_slice(&contents.messages[4].data).unwrap();
    assert_eq!(truth["altitude_m"], 40_000.0);

    let sil = &contents.metadata["sil"];
    assert_eq!(sil["mode"], "SIL");
    assert_eq!(sil["scenario.name"], "ballistic");
    assert_eq!(sil["scenario.source"], SOURCE);
    assert_eq!(sil["seed"], "42");
    assert_eq!(sil["schema_version"], interfaces::SCHEMA_VERSION.to_string());
    assert_eq!(sil["git_revision"], log::GIT_REVISION);
    assert_eq!(sil["rate.FSW_RATE_HZ"], interfaces::rates::FSW_RATE_HZ.to_string());
    assert_eq!(sil["rate.FSW_DT_S"], interfaces::rates::FSW_DT_S.to_string());
    assert_eq!(sil["rate.FSW_DT_US"], interfaces::rates::FSW_DT_US.to_string());
    assert_eq!(sil["version.sil"], env!("CARGO_PKG_VERSION"));
    assert_eq!(sil["version.fsw"], env!("CARGO_PKG_VERSION"));
    let summary = &contents.metadata["summary"];
    assert_eq!(summary.len(), 2);
    assert_eq!(summary["outcome"], "touchdown");
    assert_eq!(summary["ticks"], "20");

    let meta = LogMetadata::from_map(sil).expect("complete metadata");
    let mut want = LogMetadata::new("ballistic", SOURCE, 42);
    want.rates.sort();
    want.crate_versions.sort();
    assert_eq!(meta, want);
}

#[test]
fn the_reader_hands_every_message_back_in_the_order_it_was_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_run(&path, 12);
    let mut got = Vec::new();
    let end = log::stream_log(&path, |item| {
        if let log::LogItem::Message(m) = item {
            got.push((m.topic.to_owned(), m.log_time_ns / 20_000_000));
        }
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    assert!(end.damage.is_none());
    let mut want = Vec::new();
    for k in 0..12u64 {
        // Write order: actuator, gyro, motor, truth, tick (the bus messages are stored in
        // blocks, the truth records after them: the reader puts them back in between).
        want.push(("/fsw/actuator".to_owned(), k));
        want.push(("/plant/gyro".to_owned(), k));
        if k % 5 == 0 {
            want.push(("/plant/motor".to_owned(), k));
            want.push(("/plant/truth".to_owned(), k));
        }
        want.push(("/plant/tick".to_owned(), k));
    }
    assert_eq!(got, want);
    assert_eq!(end.messages, want.len() as u64);
}

#[test]
fn layout_channels_schemas_and_encodings() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_run(&path, 3);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("has a summary");
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    assert_eq!(channels.len(), 3);
    let bus = channels[0];
    assert_eq!((bus.id, bus.topic.as_str()), (1, "/bus"));
    assert_eq!(bus.message_encoding, "sil-bus-block");
    let schema = bus.schema.as_ref().expect("schema");
    assert_eq!(schema.name, "sil::bus_block");
    assert_eq!(schema.encoding, "sil-bus-block-text");
    let text = std::str::from_utf8(&schema.data).unwrap();
    assert!(text.contains(&format!("SCHEMA_VERSION = {}", interfaces::SCHEMA_VERSION)));
    // The schema text lists every topic with its index and type.
    for (i, topic) in Topic::ALL.iter().enumerate() {
        assert!(
            text.contains(&format!("\n{i} {} {}\n", topic.name(), topic.type_name())),
            "{text}"
        );
    }
    let truth = channels[1];
    assert_eq!(
        (truth.topic.as_str(), truth.message_encoding.as_str()),
        ("/plant/truth", "json")
    );
    let schema = truth.schema.as_ref().unwrap();
    assert_eq!(schema.encoding, "jsonschema");
    let js: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
    assert_eq!(js["type"], "object");
    let end = channels[2];
    assert_eq!(
        (end.topic.as_str(), end.message_encoding.as_str()),
        ("/plant/end", "json")
    );
    // Two bus blocks (tick 0, flushed at tick 1; ticks 1–2 at the end) and one truth.
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, 3);
    assert_eq!(stats.message_end_time, 20_000_000);
    let blocks: Vec<Vec<(Topic, u64, u32)>> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/bus")
        .map(|m| {
            sil::bus_block::split_block(&m.data)
                .unwrap()
                .into_iter()
                .map(|r| (r.topic, r.time_ns, r.seq))
                .collect()
        })
        .collect();
    use Topic::{Actuator, Gyro, Motor, Tick};
    assert_eq!(
        blocks,
        [
            vec![(Actuator, 0, 0), (Gyro, 0, 0), (Motor, 0, 0), (Tick, 0, 0)],
            vec![
                (Actuator, 20_000_000, 1),
                (Gyro, 20_000_000, 1),
                (Tick, 20_000_000, 1),
                (Actuator, 40_000_000, 2),
                (Gyro, 40_000_000, 2),
                (Tick, 40_000_000, 2)
            ]
        ]
    );
    // Summary section records in id order (canonicalized by finish).
    let mut in_summary = false;
    let (mut schema_ids, mut channel_ids) = (Vec::new(), Vec::new());
    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        match record.unwrap() {
            mcap::records::Record::DataEnd(_) => in_summary = true,
            mcap::records::Record::Schema { header, .. } if in_summary => schema_ids.push(header.id),
            mcap::records::Record::Channel(c) if in_summary => channel_ids.push(c.id),
            _ => {}
        }
    }
    assert_eq!(schema_ids, (1..=3).collect::<Vec<u16>>());
    assert_eq!(channel_ids, (1..=3).collect::<Vec<u16>>());
    // The footer's summary CRC matches the reordered summary section.
    let footer = mcap::read::footer(&bytes).unwrap();
    let footer_crc_end = bytes.len() - 8 - 4;
    let crc = crc32fast::hash(&bytes[footer.summary_start as usize..footer_crc_end]);
    assert_eq!(crc, footer.summary_crc);
    assert_ne!(crc, 0);
}

#[test]
fn same_calls_give_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("a.mcap");
    write_run(&first, 30);
    let reference = std::fs::read(&first).unwrap();
    // Several runs: mcap's summary maps are HashMaps with per-instance random order.
    for i in 0..8 {
        let p = dir.path().join(format!("b{i}.mcap"));
        write_run(&p, 30);
        assert!(
            std::fs::read(&p).unwrap() == reference,
            "run {i} differs from the first"
        );
    }
    // A thread of its own (other hash keys) gives the same bytes too.
    let p = dir.path().join("thread.mcap");
    let q = p.clone();
    std::thread::spawn(move || write_run(&q, 30)).join().unwrap();
    assert!(std::fs::read(&p).unwrap() == reference);
}

#[test]
fn rates_table_lists_every_rate_constant() {
    let source = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../interfaces/src/rates.rs")).unwrap();
    let declared: Vec<&str> = source
        .lines()
        .filter_map(|l| l.trim_start().strip_prefix("pub const "))
        .filter(|l| !l.starts_with("fn "))
        .filter_map(|l| l.split(':').next())
        .map(str::trim)
        .collect();
    let table = log::rates_table();
    let names: Vec<&str> = table.iter().map(|(n, _)| n.as_str()).collect();
    assert!(!declared.is_empty());
    assert_eq!(
        names, declared,
        "rates_table must list every constant of interfaces::rates, in order"
    );
    let get = |n: &str| table.iter().find(|(k, _)| k == n).map(|(_, v)| v.as_str());
    assert_eq!(
        get("FSW_RATE_HZ"),
        Some(interfaces::rates::FSW_RATE_HZ.to_string().as_str())
    );
    assert_eq!(
        get("TRUTH_LOG_RATE_HZ"),
        Some(interfaces::rates::TRUTH_LOG_RATE_HZ.to_string().as_str())
    );
}

#[test]
fn truncated_files_read_partially_or_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let full_path = dir.path().join("full.mcap");
    let expected = write_run(&full_path, 40);
    let bytes = std::fs::read(&full_path).unwrap();
    let cut = dir.path().join("cut.mcap");
    let mut partial_reads = 0;
    let mut complete_message_reads = 0;
    let mut first_recovery: Option<(usize, Vec<LoggedMessage>)> = None;
    // Every length through the header and first records and at the end, a stride between.
    let n = bytes.len();
    let lengths: Vec<usize> = (0..n).filter(|&l| l < 512 || l + 128 > n || l % 11 == 0).collect();
    for &len in &lengths {
        std::fs::write(&cut, &bytes[..len]).unwrap();
        let result = std::panic::catch_unwind(|| log::read_log(&cut));
        let result = result.unwrap_or_else(|_| panic!("read_log panicked on a file cut at {len} bytes"));
        match result {
            Ok(LogContents {
                metadata,
                messages,
                truncated,
                ..
            }) => {
                assert!(truncated, "cut at {len} of {} not reported as truncated", bytes.len());
                for m in &messages {
                    assert!(expected.contains(m), "cut at {len}: message not in the original: {m:?}");
                }
                match metadata.get("sil") {
                    Some(sil) => assert_eq!(sil["scenario.name"], "ballistic", "cut at {len}"),
                    // Cut inside the first metadata record, which precedes every message.
                    None => assert!(messages.is_empty() && len < 2000, "cut at {len}"),
                }
                partial_reads += 1;
                if first_recovery.is_none() && !messages.is_empty() {
                    assert!(!metadata.contains_key("summary"));
                    first_recovery = Some((len, messages.clone()));
                }
                if messages.len() == expected.len() {
                    assert_eq!(messages, expected);
                    complete_message_reads += 1;
                }
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains(&cut.display().to_string()), "error names the file: {msg}");
                assert!(
                    len < 200,
                    "cut at {len}: error where a partial read was expected: {msg}"
                );
            }
        }
    }
    assert!(partial_reads > lengths.len() / 2);
    // Cut inside the summary section: every message is still there.
    assert!(complete_message_reads > 0);
    // The shortest cut that recovers messages ends after the first (flushed) chunk: it
    // holds exactly the first half of the run.
    let (len, first) = first_recovery.expect("some cut recovers messages");
    let first_half: Vec<LoggedMessage> = expected
        .iter()
        .filter(|m| m.log_time_ns < 20 * 20_000_000)
        .cloned()
        .collect();
    assert_eq!(first, first_half, "cut at {len}");
}

#[test]
fn garbage_empty_and_missing_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.mcap");
    std::fs::write(&garbage, b"this is not an mcap file at all, just some text\n").unwrap();
    let err = log::read_log(&garbage).unwrap_err();
    assert!(matches!(err, LogError::NotMcap { .. }));
    let msg = err.to_string();
    assert!(
        msg.contains(&garbage.display().to_string()) && msg.contains("not a readable MCAP log"),
        "{msg}"
    );

    // The magic, then noise.
    let mut noisy = mcap::MAGIC.to_vec();
    noisy.extend((0..500u32).map(|i| (i * 7919 % 251) as u8));
    std::fs::write(&garbage, &noisy).unwrap();
    let err = log::read_log(&garbage).unwrap_err();
    assert!(matches!(err, LogError::NotMcap { .. }), "{err}");

    let empty = dir.path().join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    let err = log::read_log(&empty).unwrap_err();
    assert!(matches!(err, LogError::Empty { .. }));
    assert!(err.to_string().contains("empty.mcap"));

    let missing = dir.path().join("missing.mcap");
    let err = log::read_log(&missing).unwrap_err();
    assert!(matches!(err, LogError::Io { .. }));
    assert!(err.to_string().contains("missing.mcap"));

    let err = LogWriter::create(&dir.path().join("no/such/dir/x.mcap"), &LogMetadata::new("x", "", 0)).unwrap_err();
    assert!(err.to_string().contains("no/such/dir/x.mcap"), "{err}");
}

#[test]
fn metadata_map_keys() {
    let meta = LogMetadata::new("s", "src", 7);
    assert_eq!(meta.mode, "SIL");
    assert_eq!(meta.schema_version, interfaces::SCHEMA_VERSION);
    assert_eq!(meta.git_revision, log::GIT_REVISION);
    assert!(!log::GIT_REVISION.is_empty());
    let names: Vec<&str> = meta.crate_versions.iter().map(|(c, _)| c.as_str()).collect();
    assert_eq!(names, ["interfaces", "fsw", "plant", "sil"]);
    let map = meta.to_map();
    assert_eq!(map.len(), 7 + meta.rates.len() + meta.crate_versions.len());
    assert_eq!(map["log_format"], log::LOG_FORMAT_VERSION.to_string());
    assert_eq!(LogMetadata::from_map(&BTreeMap::new()), None);
}
