//! Processor in the loop: the fsw firmware under QEMU flying the plant (`sil run --pil`).
//!
//! The tests that fly need `qemu-system-arm` and the firmware (`make fsw-firmware`); they
//! are `#[ignore]`d in a plain `cargo test` and run by `make pil-test` (CI), where a
//! missing QEMU or firmware fails them. `SIL_PIL_FIRMWARE` overrides the firmware path.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use sil::log::{self, LogItem};
use sil::review::{self, ReplayOptions};
use sil::run::{run, RunOptions};
use sil::scenario;

fn sil_bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sil"))
}

fn firmware() -> PathBuf {
    let path = std::env::var_os("SIL_PIL_FIRMWARE").map_or_else(
        || {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join(sil::pil::DEFAULT_FIRMWARE)
        },
        PathBuf::from,
    );
    assert!(
        path.is_file(),
        "no firmware at {}: build it with `make fsw-firmware`",
        path.display()
    );
    path
}

/// (topic, time, sequence, bytes) of every message of a log, in order, and its metadata.
type Messages = Vec<(String, u64, u32, Vec<u8>)>;

fn read(
    path: &Path,
) -> (
    Messages,
    std::collections::BTreeMap<String, std::collections::BTreeMap<String, String>>,
) {
    let (mut msgs, mut meta) = (Vec::new(), std::collections::BTreeMap::new());
    let end = log::stream_log(path, |item| {
        match item {
            LogItem::Message(m) => msgs.push((m.topic.to_owned(), m.log_time_ns, m.sequence, m.data.to_vec())),
            LogItem::Metadata(name, map) => {
                meta.insert(name.to_owned(), map.clone());
            }
        }
        ControlFlow::Continue(())
    })
    .unwrap();
    assert!(end.damage.is_none(), "{}: {:?}", path.display(), end.damage);
    (msgs, meta)
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn the_firmware_flies_blast_of_wind_frame_for_frame_as_the_sil() {
    // 600 s: the blast starts at 200 s, the wind prediction refits at 300 s
    // (`SIL_PIL_TEST_MAX_TIME_S=20000` flies the whole descent, `SIL_PIL_TEST_SCENARIO`
    // another scenario).
    let name = std::env::var("SIL_PIL_TEST_SCENARIO").unwrap_or_else(|_| "blast_of_wind".to_owned());
    let max_time_s: f64 = std::env::var("SIL_PIL_TEST_MAX_TIME_S").map_or(600.0, |v| v.parse().unwrap());
    pil_flies_as_the_sil(&name, max_time_s);
}

/// Issue 20: a whole `landing_site` descent (homing, pattern, final, touchdown: ≈ 6750 s,
/// 4.5 min under QEMU) in PIL and SIL, every message identical.
#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn the_firmware_flies_a_whole_landing_site_descent_frame_for_frame_as_the_sil() {
    pil_flies_as_the_sil("landing_site", 20_000.0);
}

/// Issue 21: a whole `landing_site_camera` descent (the biased fix, the camera's
/// observations, the fix-bias filter and the pointing law on the reaction wheels) in PIL
/// and SIL, every message identical.
#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn the_firmware_flies_a_whole_landing_site_camera_descent_frame_for_frame_as_the_sil() {
    pil_flies_as_the_sil("landing_site_camera", 20_000.0);
}

/// Fly `name` for `max_time_s` (or to touchdown) in SIL and in PIL: the same summary, every
/// message of both logs identical, and `sil replay` of the PIL log identical.
fn pil_flies_as_the_sil(name: &str, max_time_s: f64) {
    let dir = tempfile::tempdir().unwrap();
    let mut sc = scenario::load(name).unwrap();
    sc.scenario.stop.max_time_s = max_time_s;
    let (sil_log, pil_log) = (dir.path().join("sil.mcap"), dir.path().join("pil.mcap"));
    let sil_out = run(
        &sc,
        &RunOptions {
            out: Some(sil_log.clone()),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let pil_out = run(
        &sc,
        &RunOptions {
            out: Some(pil_log.clone()),
            pil: Some(sil::pil::PilOptions {
                firmware: firmware(),
                ..sil::pil::PilOptions::default()
            }),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let report = pil_out.pil_report.clone().unwrap();
    let ticks = (max_time_s * 100.0).min(pil_out.final_truth.time_s * 100.0 + 1.0) as u64;
    // The firmware counts its steps: the fsw ticks and, in the fast attitude loop, the
    // attitude sub-ticks.
    let steps = if sc.scenario.fsw.attitude.fast_loop {
        ticks * u64::from(interfaces::rates::ATTITUDE_SUBTICKS_PER_TICK)
    } else {
        ticks
    };
    assert!(
        report.contains(&format!("{steps} ticks, 0 frames rejected")),
        "{report}"
    );
    // The same summary, number for number.
    let strip = |s: &sil::summary::Summary| sil::summary::Summary {
        wall_time_s: 0.0,
        ..s.clone()
    };
    assert_eq!(strip(&sil_out.summary), strip(&pil_out.summary));
    // Every message of both logs, bus frames of both directions and truth, identical.
    let (sil_msgs, sil_meta) = read(&sil_log);
    let (pil_msgs, pil_meta) = read(&pil_log);
    let fsw_frames = pil_msgs.iter().filter(|m| m.0.starts_with("/fsw/")).count();
    assert!(fsw_frames as u64 >= ticks * 3, "{fsw_frames}");
    assert_eq!(sil_msgs.len(), pil_msgs.len());
    for (i, (a, b)) in sil_msgs.iter().zip(&pil_msgs).enumerate() {
        assert!(
            a == b,
            "message {i} differs: SIL {} t = {} ns, PIL {} t = {} ns",
            a.0,
            a.1,
            b.0,
            b.1
        );
    }
    assert_eq!(sil_meta["sil"]["mode"], "SIL");
    assert_eq!(pil_meta["sil"]["mode"], "PIL");
    let pil = &pil_meta["pil"];
    assert!(pil["qemu_version"].contains("QEMU"), "{pil:?}");
    assert_eq!(pil["firmware_crc32"].len(), 8);
    assert!(pil["qemu_command"].contains("mps2-an386"));
    // `sil replay` of the PIL log on the host fsw: the equivalence check, through the CLI.
    let replay = review::replay(&pil_log, &ReplayOptions::default()).unwrap();
    assert!(replay.identical(), "{:?}", replay.first_divergence);
    assert_eq!(replay.frames_compared as usize, fsw_frames);
    let cli = sil_bin().arg("replay").arg(&pil_log).output().unwrap();
    let text = String::from_utf8_lossy(&cli.stdout);
    assert_eq!(cli.status.code(), Some(0), "{text}");
    assert!(text.contains("verdict: IDENTICAL"), "{text}");
    assert!(text.contains("recorded processor in the loop"), "{text}");
}

/// The pid of `parent`'s QEMU child running the firmware, once it is running (within 20 s).
/// sil first runs `qemu-system-arm --version` (recorded in the log's metadata), a child of
/// the same name that exits at once: that one is skipped, since killing or waiting for it
/// tests nothing (and the kill of a probe already gone made this test flaky).
fn qemu_child_of(parent: u32) -> u32 {
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        for entry in std::fs::read_dir("/proc").unwrap().flatten() {
            let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
                continue;
            };
            // pid (comm) state ppid ...
            let Some((comm, rest)) = stat.split_once(") ") else {
                continue;
            };
            let ppid: u32 = rest.split(' ').nth(1).and_then(|p| p.parse().ok()).unwrap_or(0);
            if ppid == parent && comm.contains("qemu-system") && runs_firmware(pid) {
                return pid;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("no QEMU child of {parent} appeared within 20 s");
}

/// `pid`'s command line is that of the emulation (`-kernel FIRMWARE`), not the version probe.
fn runs_firmware(pid: u32) -> bool {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .is_ok_and(|cmdline| cmdline.split(|&b| b == 0).any(|arg| arg == b"-kernel"))
}

/// `pid` has exited (no process, or a zombie) within 10 s.
fn gone(pid: u32) -> bool {
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
            Err(_) => return true,
            Ok(stat) if stat.split_once(") ").is_some_and(|(_, r)| r.starts_with('Z')) => return true,
            Ok(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    }
    false
}

/// `sil run --pil` of blast_of_wind recording to `log`, its QEMU's pid once QEMU is up, and
/// `settle` later (well into the flight, long before its end).
fn start_pil_run_and_wait(log: &Path, settle: Duration) -> (Child, u32) {
    let child = start_pil_run(log);
    let qemu = qemu_child_of(child.id());
    std::thread::sleep(settle);
    (child, qemu)
}

fn start_pil_run(log: &Path) -> Child {
    sil_bin()
        .args(["run", "--quiet", "--scenario", "blast_of_wind", "--pil", "--firmware"])
        .arg(firmware())
        .arg("--out")
        .arg(log)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill").args([sig, &pid.to_string()]).status().unwrap();
    assert!(ok.success());
}

fn stderr_of(child: Child) -> (Option<i32>, String) {
    let out = child.wait_with_output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn killing_sil_leaves_no_qemu_behind() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, qemu) = start_pil_run_and_wait(&dir.path().join("k.mcap"), Duration::from_millis(500));
    child.kill().unwrap(); // SIGKILL: sil can clean nothing up
    child.wait().unwrap();
    assert!(gone(qemu), "QEMU {qemu} still runs after sil was killed");
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn ctrl_c_ends_the_flight_stops_qemu_and_finishes_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("c.mcap");
    let (child, qemu) = start_pil_run_and_wait(&log_path, Duration::from_secs(1));
    signal(child.id(), "-INT");
    let (code, err) = stderr_of(child);
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("interrupted by SIGINT (Ctrl-C) at t = "), "{err}");
    assert!(gone(qemu), "QEMU {qemu} still runs after Ctrl-C");
    // A complete log (summary written) of the flight so far.
    let (msgs, meta) = read(&log_path);
    assert!(msgs.iter().any(|m| m.0 == "/plant/end"));
    assert_eq!(meta["summary"]["touched_down"], "false");
}

/// As `timeout`, Slurm or Kubernetes end a job: SIGTERM to sil (QEMU, in its own process
/// group, gets nothing). The run ends after its tick, the link stops QEMU, the log is
/// finished (indexed: the `mcap` crate reads it too) with the summary so far, exit 143.
#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn sigterm_ends_the_flight_stops_qemu_and_finishes_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("t.mcap");
    let summary_path = dir.path().join("t.json");
    let child = sil_bin()
        .args(["run", "--quiet", "--scenario", "blast_of_wind", "--pil", "--firmware"])
        .arg(firmware())
        .arg("--out")
        .arg(&log_path)
        .arg("--summary")
        .arg(&summary_path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let qemu = qemu_child_of(child.id());
    std::thread::sleep(Duration::from_secs(1));
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: kill(2) of our own child, not yet reaped.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGTERM) }, 0);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{err}");
    assert!(err.contains("terminated by SIGTERM at t = "), "{err}");
    assert!(gone(qemu), "QEMU {qemu} still runs after SIGTERM");
    // The summary so far, printed and written.
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(std::fs::read(&summary_path).unwrap(), out.stdout);
    assert_eq!(summary["touched_down"], false);
    let flown_s = summary["sim_time_s"].as_f64().unwrap();
    // A complete log of the flight so far: sil's reader (no damage) …
    let (msgs, meta) = read(&log_path);
    assert!(msgs.iter().any(|m| m.0 == "/plant/end"));
    assert_eq!(meta["summary"]["touched_down"], "false");
    assert_eq!(meta["sil"]["mode"], "PIL");
    let last_tick = msgs.iter().filter(|m| m.0 == "/plant/tick").map(|m| m.1).max().unwrap();
    assert!(
        (last_tick as f64 * 1e-9 - flown_s).abs() < 0.011,
        "{last_tick} ns vs {flown_s} s"
    );
    // … and the mcap crate's indexed reading.
    let bytes = std::fs::read(&log_path).unwrap();
    let mcap_summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    assert!(!mcap_summary.chunk_indexes.is_empty());
    let stats = mcap_summary.stats.as_ref().expect("a statistics record");
    let mut streamed = 0u64;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        m.unwrap();
        streamed += 1;
    }
    assert_eq!(streamed, stats.message_count);
    let mut indexed = 0u64;
    for index in &mcap_summary.chunk_indexes {
        indexed += mcap_summary
            .stream_chunk(&bytes, index)
            .unwrap()
            .map(|m| m.map(|_| 1))
            .sum::<Result<u64, _>>()
            .unwrap();
    }
    assert_eq!(indexed, stats.message_count);
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn a_firmware_that_dies_mid_flight_is_a_clear_error_and_the_log_keeps_the_flight() {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("d.mcap");
    let (child, qemu) = start_pil_run_and_wait(&log_path, Duration::from_secs(1));
    // As a crashed emulator or a firmware gone silent.
    let killed = Command::new("kill")
        .args(["-KILL", &qemu.to_string()])
        .status()
        .unwrap();
    if !killed.success() {
        let (code, err) = stderr_of(child);
        panic!("QEMU (pid {qemu}) was gone before the kill; sil exited with {code:?}:\n{err}");
    }
    let (code, err) = stderr_of(child);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("error: the PIL firmware exited") && err.contains("at t = "),
        "{err}"
    );
    assert!(err.contains("holds the flight up to the failure"), "{err}");
    let (msgs, meta) = read(&log_path);
    assert!(meta["run_error"]["reason"].contains("PIL firmware"), "{meta:?}");
    let ticks = msgs.iter().filter(|m| m.0 == "/plant/tick").count();
    let replies = msgs.iter().filter(|m| m.0 == "/fsw/actuator").count();
    assert!(ticks > 100, "{ticks} ticks recorded");
    // Every recorded tick but the one that got no answer has its command.
    assert_eq!(replies + 1, ticks);
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn a_firmware_panic_is_a_clear_error_and_the_log_keeps_the_flight() {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("p.mcap");
    let sc = scenario::load("blast_of_wind").unwrap();
    let err = run(
        &sc,
        &RunOptions {
            out: Some(log_path.clone()),
            pil: Some(sil::pil::PilOptions {
                firmware: firmware(),
                inject_panic_after_ticks: Some(1234),
                ..sil::pil::PilOptions::default()
            }),
            ..RunOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    // The tick that got no answer is the 1235th, at t = 12.34 s.
    assert!(
        err.contains("the PIL firmware exited") && err.contains("at t = 12.340 s"),
        "{err}"
    );
    assert!(
        err.contains("fsw-firmware: panic") && err.contains("after 1234 ticks"),
        "{err}"
    );
    let (msgs, meta) = read(&log_path);
    assert!(meta["run_error"]["reason"].contains("panic"), "{meta:?}");
    let count = |t: &str| msgs.iter().filter(|m| m.0 == t).count();
    assert_eq!((count("/plant/tick"), count("/fsw/actuator")), (1235, 1234));
}

#[test]
#[ignore = "needs qemu-system-arm and the firmware (make fsw-firmware); make pil-test runs it"]
fn a_file_that_is_no_firmware_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    // Not an ELF at all: refused before QEMU starts.
    let junk = dir.path().join("junk.elf");
    std::fs::write(&junk, b"not an ELF").unwrap();
    let out = sil_bin()
        .args(["run", "--quiet", "--scenario", "ballistic", "--pil", "--firmware"])
        .arg(&junk)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("is not a 32-bit ARM ELF executable"), "{err}");
    // (A firmware that starts and then stops: `a_firmware_panic_is_a_clear_error_and_the_log_keeps_the_flight`.)
}

#[test]
fn a_missing_firmware_or_qemu_is_a_clear_error_before_any_log_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("never.mcap");
    // `sil run --pil --firmware FIRMWARE [extra] --out LOG`: it must fail with exit 1
    // before writing the log; returns its stderr.
    let refused = |firmware: &Path, extra: &[&str]| {
        let out = sil_bin()
            .args(["run", "--quiet", "--scenario", "ballistic", "--pil", "--firmware"])
            .arg(firmware)
            .args(extra)
            .arg("--out")
            .arg(&log_path)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(!log_path.exists());
        err
    };
    let err = refused(&dir.path().join("no-such.elf"), &[]);
    assert!(
        err.contains("no-such.elf cannot be read") && err.contains("make fsw-firmware"),
        "{err}"
    );
    // A file that is no ARM ELF (this host's `sil` binary): refused at once, not after
    // QEMU's start-up timeout.
    let err = refused(Path::new(env!("CARGO_BIN_EXE_sil")), &[]);
    assert!(err.contains("is not a 32-bit ARM ELF executable"), "{err}");
    // An ARM ELF header as firmware, a QEMU that is not there.
    let fake_elf = dir.path().join("fake.elf");
    let mut header = vec![0u8; 52];
    header[..6].copy_from_slice(&[0x7f, b'E', b'L', b'F', 1, 1]);
    header[18] = 40; // e_machine = EM_ARM
    std::fs::write(&fake_elf, header).unwrap();
    let err = refused(&fake_elf, &["--qemu", "/nonexistent/qemu-system-arm"]);
    assert!(
        err.contains("cannot start QEMU `/nonexistent/qemu-system-arm`")
            && err.contains("apt-get install qemu-system-arm"),
        "{err}"
    );
    // --firmware belongs to --pil.
    let out = sil_bin()
        .args(["run", "--scenario", "ballistic", "--firmware", "x.elf"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--pil"));
}
