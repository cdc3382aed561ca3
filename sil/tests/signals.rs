//! SIGTERM and SIGHUP end `sil run`, `sil monte-carlo` and `sil replay` as Ctrl-C does:
//! after the current tick (step), with the log finished and the summary so far, exit
//! status 128 + the signal's number; a campaign says which runs it did not fly and the
//! same command flies them later (the PIL case: tests/pil.rs).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

fn sil() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sil"))
}

/// Send `sig` to `child` (libc::kill).
fn send(child: &Child, sig: i32) {
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: kill(2) with a valid signal number; the pid is our own child, not reaped.
    let rc = unsafe { libc::kill(pid, sig) };
    assert_eq!(rc, 0, "kill({pid}, {sig}): {}", std::io::Error::last_os_error());
}

/// Wait until `path` exists and has grown past its first size seen (the writer has
/// written a chunk: the work is well under way), at most 60 s.
fn wait_until_growing(path: &Path, child: &mut Child) {
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut first = None;
    while Instant::now() < deadline {
        assert!(
            child.try_wait().unwrap().is_none(),
            "sil ended before the signal: {}",
            path.display()
        );
        if let Ok(m) = std::fs::metadata(path) {
            match first {
                None => first = Some(m.len()),
                Some(l) if m.len() > l => return,
                Some(_) => {}
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("{} did not appear and grow within 60 s", path.display());
}

/// What a finished log holds, read twice: by sil's reader and by the `mcap` crate
/// (summary section, chunk indexes, a full message stream).
struct Finished {
    /// Messages handed over by sil's reader (bus blocks expanded).
    sil_messages: u64,
    /// \[s\] largest log time of the plant's ticks.
    last_tick_s: f64,
    /// \[s\] largest log time of any message (sil's reader).
    last_message_s: f64,
    /// Metadata records by name.
    metadata: std::collections::BTreeMap<String, std::collections::BTreeMap<String, String>>,
}

fn check_finished(path: &Path) -> Finished {
    // sil's reader: to the end magic without damage.
    let mut f = Finished {
        sil_messages: 0,
        last_tick_s: 0.0,
        last_message_s: 0.0,
        metadata: std::collections::BTreeMap::new(),
    };
    let end = sil::log::stream_log(path, |item| {
        match item {
            sil::log::LogItem::Message(m) => {
                f.sil_messages += 1;
                let t = m.log_time_ns as f64 * 1e-9;
                f.last_message_s = f.last_message_s.max(t);
                if m.topic == "/plant/tick" {
                    f.last_tick_s = f.last_tick_s.max(t);
                }
            }
            sil::log::LogItem::Metadata(name, map) => {
                f.metadata.insert(name.to_owned(), map.clone());
            }
        }
        ControlFlow::Continue(())
    })
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(end.damage.is_none(), "{}: {:?}", path.display(), end.damage);
    assert!(f.sil_messages > 0, "{}: no message", path.display());
    // The mcap crate: the summary section with its chunk indexes and statistics …
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap_or_else(|e| panic!("{}: mcap summary: {e}", path.display()))
        .unwrap_or_else(|| panic!("{}: no summary section", path.display()));
    assert!(!summary.chunk_indexes.is_empty(), "{}: no chunk index", path.display());
    let stats = summary.stats.as_ref().expect("a statistics record");
    assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
    // … every chunk read through its index …
    let mut indexed = 0u64;
    for index in &summary.chunk_indexes {
        for m in summary.stream_chunk(&bytes, index).unwrap() {
            m.unwrap_or_else(|e| panic!("{}: chunk at {}: {e}", path.display(), index.chunk_start_offset));
            indexed += 1;
        }
    }
    // … and a full stream of the data section, without an error.
    let mut streamed = 0u64;
    let mut last_ns = 0u64;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap_or_else(|e| panic!("{}: mcap message {streamed}: {e}", path.display()));
        streamed += 1;
        last_ns = last_ns.max(m.log_time);
    }
    assert_eq!(streamed, stats.message_count, "{}", path.display());
    assert_eq!(indexed, stats.message_count, "{}", path.display());
    assert_eq!(last_ns, stats.message_end_time, "{}", path.display());
    // A `/bus` record holds a block of ticks and carries the time of its first one.
    let mcap_last_s = last_ns as f64 * 1e-9;
    assert!(
        mcap_last_s <= f.last_message_s + 1e-9 && mcap_last_s > f.last_message_s - 1.0,
        "{}: mcap's last message at {last_ns} ns, sil's at {} s",
        path.display(),
        f.last_message_s
    );
    f
}

/// `sil run` of blast_of_wind_nav (a whole descent takes ≈ 10 s) sent `sig` once its log
/// grows: exit status, stderr, the summary printed and written, the log finished.
fn interrupted_run(sig: i32, code: i32, message: &str) {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    let summary_file = dir.path().join("flight.json");
    let mut child = sil()
        .args(["run", "--quiet", "--scenario", "blast_of_wind_nav", "--out"])
        .arg(&log)
        .arg("--summary")
        .arg(&summary_file)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_until_growing(&log, &mut child);
    send(&child, sig);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert!(err.contains(message), "{err}");
    assert!(err.contains("the summary and the log cover the flight so far"), "{err}");
    // The summary of the flight so far, on stdout and in --summary, the same bytes.
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(std::fs::read(&summary_file).unwrap(), out.stdout);
    assert_eq!(summary["touched_down"], false);
    let flown_s = summary["sim_time_s"].as_f64().unwrap();
    assert!(flown_s > 1.0 && flown_s < 6000.0, "{flown_s}");
    // The time of the message names the tick the flight ended after.
    let at: f64 = err
        .split(message)
        .nth(1)
        .and_then(|rest| rest.split(" s:").next())
        .and_then(|t| t.trim().parse().ok())
        .unwrap_or_else(|| panic!("no time after `{message}`: {err}"));
    assert!((at - flown_s).abs() < 0.006, "{at} vs {flown_s}");
    // The log: finished with the summary so far, readable by both readers, ending at the
    // last tick flown.
    let f = check_finished(&log);
    assert_eq!(f.metadata["summary"]["touched_down"], "false");
    let logged_s: f64 = f.metadata["summary"]["sim_time_s"].parse().unwrap();
    assert!((logged_s - flown_s).abs() < 1e-6, "{logged_s} vs {flown_s}");
    assert!(
        (f.last_tick_s - flown_s).abs() < 0.011,
        "last tick {} s vs {flown_s} s",
        f.last_tick_s
    );
    assert!(
        f.last_message_s - flown_s < 0.011 && f.last_message_s >= f.last_tick_s,
        "last message {} s vs {flown_s} s",
        f.last_message_s
    );
}

#[test]
fn sigterm_ends_a_run_after_the_current_tick_finishes_the_log_and_exits_143() {
    interrupted_run(libc::SIGTERM, 143, "terminated by SIGTERM at t = ");
}

#[test]
fn sighup_ends_a_run_after_the_current_tick_finishes_the_log_and_exits_129() {
    interrupted_run(libc::SIGHUP, 129, "hung up by SIGHUP at t = ");
}

/// The built-in `ballistic`, 1500 s long (≈ 1 s of flight per run), its payload mass
/// dispersed.
fn campaign_scenario(dir: &Path) -> PathBuf {
    let src = sil::scenario::builtins()
        .iter()
        .find(|(n, _)| *n == "ballistic")
        .unwrap()
        .1;
    assert!(src.contains("max_time_s = 20000.0"));
    let src = src.replace("max_time_s = 20000.0", "max_time_s = 1500.0")
        + "\n[[dispersion]]\nkey = \"plant.geometry.payload_mass_kg\"\ndistribution = \"normal\"\nsigma_pct = 5.0\ntruncate_sigma = 3.0\n";
    let path = dir.join("ballistic_1500.toml");
    std::fs::write(&path, src).unwrap();
    path
}

const RUNS: u64 = 6;

fn campaign(scenario: &Path, out: &Path) -> Command {
    let mut c = sil();
    c.args([
        "monte-carlo",
        "--quiet",
        "--jobs",
        "2",
        "--runs",
        &RUNS.to_string(),
        "--scenario",
    ])
    .arg(scenario)
    .arg("--out")
    .arg(out);
    c
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn record(dir: &Path, i: u64) -> PathBuf {
    dir.join("runs").join(format!("run_{i:05}.json"))
}

#[test]
fn sigterm_stops_a_campaign_which_names_the_runs_not_flown_and_the_same_command_flies_only_those() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = campaign_scenario(dir.path());
    // The reference: the campaign uninterrupted.
    let whole = dir.path().join("whole");
    ok(&campaign(&scenario, &whole).output().unwrap());
    // The same campaign, SIGTERM once its first run is recorded.
    let cut = dir.path().join("cut");
    let mut child = campaign(&scenario, &cut)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while !(0..RUNS).any(|i| record(&cut, i).exists()) {
        assert!(Instant::now() < deadline, "no run recorded within 60 s");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the campaign ended before the signal"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    send(&child, libc::SIGTERM);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(143), "{err}");
    assert!(err.contains("terminated by SIGTERM: "), "{err}");
    assert!(err.contains("no aggregate was written"), "{err}");
    assert!(err.contains("run the same command again"), "{err}");
    // The runs recorded are complete; the others have no file at all, are named on stderr
    // and in interrupted.json.
    let flown: Vec<u64> = (0..RUNS).filter(|&i| record(&cut, i).exists()).collect();
    let missing: Vec<u64> = (0..RUNS).filter(|&i| !record(&cut, i).exists()).collect();
    assert!(!flown.is_empty() && !missing.is_empty(), "flown {flown:?}: {err}");
    assert!(!cut.join("aggregate.json").exists() && !cut.join("curves.csv").exists());
    for &i in &flown {
        assert_eq!(
            std::fs::read(record(&cut, i)).unwrap(),
            std::fs::read(record(&whole, i)).unwrap(),
            "run {i}"
        );
    }
    for &i in &missing {
        assert!(err.contains(&format!("{i:05}")), "run {i} not named: {err}");
        for ext in ["series.csv", "mcap"] {
            assert!(!cut.join("runs").join(format!("run_{i:05}.{ext}")).exists());
        }
    }
    assert!(err.contains(&format!("{} not flown", missing.len())), "{err}");
    let note: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cut.join("interrupted.json")).unwrap()).unwrap();
    let not_flown: Vec<u64> = note["not_flown"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(not_flown, missing);
    assert_eq!(note["runs_flown"], flown.len());
    // With 2 jobs, runs were in flight when the signal came: cut short, not recorded.
    let in_flight = note["interrupted_in_flight"].as_array().unwrap();
    assert!(!in_flight.is_empty() && in_flight.len() <= 2, "{note}");
    assert!(err.contains("cut short in flight"), "{err}");
    // The same command again: the runs recorded are kept as they are (not flown again),
    // the others flown; the aggregate is that of the uninterrupted campaign, byte for byte.
    let mtimes: Vec<SystemTime> = flown
        .iter()
        .map(|&i| std::fs::metadata(record(&cut, i)).unwrap().modified().unwrap())
        .collect();
    std::thread::sleep(Duration::from_millis(20));
    ok(&campaign(&scenario, &cut).output().unwrap());
    for (&i, t) in flown.iter().zip(&mtimes) {
        assert_eq!(
            std::fs::metadata(record(&cut, i)).unwrap().modified().unwrap(),
            *t,
            "run {i} was flown again"
        );
    }
    for &i in &missing {
        assert_eq!(
            std::fs::read(record(&cut, i)).unwrap(),
            std::fs::read(record(&whole, i)).unwrap(),
            "run {i}"
        );
    }
    assert!(!cut.join("interrupted.json").exists());
    for file in ["aggregate.json", "curves.csv"] {
        assert_eq!(
            std::fs::read(cut.join(file)).unwrap(),
            std::fs::read(whole.join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn sigterm_ends_a_what_if_replay_after_the_current_step_with_its_log_finished() {
    let dir = tempfile::tempdir().unwrap();
    // A whole descent of blast_of_wind_nav recorded (its what-if replay takes ≈ 10 s).
    let log = dir.path().join("flight.mcap");
    let run = sil()
        .args(["run", "--quiet", "--scenario", "blast_of_wind_nav", "--out"])
        .arg(&log)
        .output()
        .unwrap();
    ok(&run);
    let what_if = dir.path().join("what_if.mcap");
    let mut child = sil()
        .arg("replay")
        .arg(&log)
        .args(["--set", "fsw.guidance.yaw_rate_bandwidth_radps=50", "--json", "--out"])
        .arg(&what_if)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_until_growing(&what_if, &mut child);
    send(&child, libc::SIGTERM);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{err}");
    assert!(
        err.contains("terminated by SIGTERM at t = ")
            && err.contains("the replay and the what-if log cover the flight so far"),
        "{err}"
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let at_s = report["interrupted_at_s"].as_f64().expect("interrupted_at_s");
    assert!(report["damage"].is_null(), "{report}");
    let flown_s = sil::log::read_log(&log).unwrap().metadata["summary"]["sim_time_s"]
        .parse::<f64>()
        .unwrap();
    assert!(at_s > 1.0 && at_s < flown_s - 100.0, "{at_s} of {flown_s} s");
    // The what-if log: finished, readable by both readers, its recorded and replayed
    // frames up to the last step replayed and none after it.
    let f = check_finished(&what_if);
    assert!(f.metadata.contains_key("what_if"));
    assert!((f.last_tick_s - at_s).abs() < 1e-6, "{} vs {at_s}", f.last_tick_s);
    assert!(f.last_message_s - at_s < 0.011, "{} vs {at_s}", f.last_message_s);
    let contents = sil::log::read_log(&what_if).unwrap();
    let count = |topic: &str| contents.messages.iter().filter(|m| m.topic == topic).count();
    assert!(count("/replay/fsw/actuator") > 100);
    assert_eq!(count("/fsw/actuator"), count("/replay/fsw/actuator"));
    assert_eq!(count("/fsw/actuator"), count("/plant/tick"));
    assert_eq!(
        report["frames_compared"].as_u64().unwrap() as usize,
        contents
            .messages
            .iter()
            .filter(|m| m.topic.starts_with("/fsw/"))
            .count()
    );
}

#[test]
fn signals_back_to_back_are_one_request_and_end_the_run_gracefully() {
    // `timeout` signals its child and then the child's process group: two signals within
    // microseconds. They are one request (signals::REPEAT_WINDOW_NS), not "a second
    // signal: exit at once", so the log is finished.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    let mut child = sil()
        .args(["run", "--quiet", "--scenario", "blast_of_wind_nav", "--out"])
        .arg(&log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_until_growing(&log, &mut child);
    send(&child, libc::SIGTERM);
    send(&child, libc::SIGTERM);
    send(&child, libc::SIGHUP);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code();
    // Both pending at once, the kernel hands SIGHUP, the lower number, over first.
    assert!(code == Some(129) || code == Some(143), "{code:?}: {err}");
    assert!(err.contains("the flight so far"), "{err}");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the summary is printed");
    assert_eq!(summary["scenario"], "blast_of_wind_nav");
    let end = sil::log::stream_log(&log, |_| std::ops::ControlFlow::Continue(())).unwrap();
    assert!(end.damage.is_none(), "the log is finished: {:?}", end.damage);
}
