//! What a log keeps when `sil run` dies without finishing it: SIGKILL at random instants
//! of a `blast_of_wind` flight, a disk that fills mid-flight, and a chunk the writer never
//! ended. Every time the log reads, by `sil summary`, `sil replay` and the reader, as an
//! exact prefix of the same flight's intact log, to within `log::CRASH_LOSS_BOUND_S` of
//! the instant the process died.

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::ops::ControlFlow;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::Command;

use sil::log::{self, LogItem, CRASH_LOSS_BOUND_S};
use sil::run::SIGKILL_AT_TICK_ENV;

/// \[s\] Flight flown by the reference and the killed runs.
const FLIGHT_S: f64 = 800.0;
const SCENARIO: &str = "blast_of_wind";

fn sil_bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sil"))
}

fn run_cmd(out: &Path) -> Command {
    let mut c = sil_bin();
    c.args(["run", "--scenario", SCENARIO, "--quiet", "--max-time-s"])
        .arg(FLIGHT_S.to_string())
        .arg("--out")
        .arg(out)
        .env_remove(SIGKILL_AT_TICK_ENV);
    c
}

/// (log time \[ns\], hash of topic, time, sequence and bytes) of every message, in the
/// order the reader hands them over, and how reading ended.
fn digest(path: &Path) -> (Vec<(u64, u64)>, Option<log::Damage>) {
    let mut out = Vec::new();
    let end = log::stream_log(path, |item| {
        if let LogItem::Message(m) = item {
            let mut h = DefaultHasher::new();
            (m.topic, m.log_time_ns, m.sequence, m.data).hash(&mut h);
            out.push((m.log_time_ns, h.finish()));
        }
        ControlFlow::Continue(())
    })
    .expect("the log opens");
    (out, end.damage)
}

/// The intact log of the flight, flown once per test process.
fn reference() -> &'static (PathBuf, Vec<(u64, u64)>) {
    static REF: std::sync::OnceLock<(PathBuf, Vec<(u64, u64)>)> = std::sync::OnceLock::new();
    REF.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep();
        let path = dir.join("reference.mcap");
        let out = run_cmd(&path).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let (msgs, damage) = digest(&path);
        assert!(damage.is_none(), "{damage:?}");
        (path, msgs)
    })
}

/// A log of the same flight that ended early: what it holds is an exact prefix of the
/// intact log, reaching at least `reached_s`; `sil summary` and `sil replay` read it (and
/// say it is incomplete), the replay identical on every frame it reads. Returns the time
/// of its last message \[s\].
fn check_crashed_log(path: &Path, reached_s: f64, what: &str) -> f64 {
    let (_, full) = reference();
    let (msgs, damage) = digest(path);
    let damage = damage.unwrap_or_else(|| panic!("{what}: an unfinished log reads as intact"));
    assert!(msgs.len() < full.len(), "{what}: more messages than the intact log");
    assert!(
        msgs[..] == full[..msgs.len()],
        "{what}: not an exact prefix of the intact log (first difference at message {})",
        msgs.iter().zip(full).position(|(a, b)| a != b).unwrap_or(msgs.len())
    );
    let last_s = msgs.last().map_or(0.0, |m| m.0 as f64 * 1e-9);
    assert!(
        last_s >= reached_s - CRASH_LOSS_BOUND_S,
        "{what}: the log reaches t = {last_s} s, more than {CRASH_LOSS_BOUND_S} s before {reached_s} s ({damage})"
    );

    let out = sil_bin().arg("summary").arg(path).arg("--json").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{what}: sil summary: {stderr}");
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    if reached_s <= CRASH_LOSS_BOUND_S && out.stdout.is_empty() {
        // Killed before the first chunk ended: nothing of the flight to summarise.
        assert!(stderr.contains("no truth sample was recorded"), "{what}: {stderr}");
        return last_s;
    }
    assert!(stderr.contains("incomplete"), "{what}: {stderr}");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("summary JSON");
    assert_eq!(summary["scenario"], SCENARIO, "{what}");

    let out = sil_bin().arg("replay").arg(path).arg("--json").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("replay JSON");
    assert!(
        report["first_divergence"].is_null(),
        "{what}: replay diverges: {report}"
    );
    let compared = report["frames_compared"].as_u64().unwrap();
    let ticks = ((last_s - 0.01) * 100.0).floor().max(0.0) as u64;
    // The fsw answers every tick with its command, payload torque and telemetry.
    assert!(
        compared >= 3 * ticks,
        "{what}: {compared} frames compared, {ticks} ticks read"
    );
    assert!(report["damage"].is_string(), "{what}: {stderr}");
    last_s
}

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[test]
fn sigkill_at_twenty_random_instants_loses_at_most_the_stated_bound() {
    let dir = tempfile::tempdir().unwrap();
    let mut state = 0x5eed_u64;
    let mut losses = Vec::new();
    for i in 0..20 {
        let tick = 1 + splitmix64(&mut state) % ((FLIGHT_S * 100.0) as u64 - 1);
        let kill_s = tick as f64 / 100.0;
        let path = dir.path().join(format!("killed_{i}.mcap"));
        let status = run_cmd(&path)
            .env(SIGKILL_AT_TICK_ENV, tick.to_string())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap();
        assert_eq!(status.signal(), Some(9), "run {i}: killed at tick {tick}: {status:?}");
        let what = format!("SIGKILL at t = {kill_s} s");
        let last_s = check_crashed_log(&path, kill_s, &what);
        losses.push(kill_s - last_s);
    }
    let worst = losses.iter().copied().fold(0.0, f64::max);
    let mean = losses.iter().sum::<f64>() / losses.len() as f64;
    eprintln!(
        "flight lost at SIGKILL over 20 kills: mean {mean:.2} s, worst {worst:.2} s (bound {CRASH_LOSS_BOUND_S} s)"
    );
}

#[test]
fn an_unknown_tick_number_for_the_kill_is_refused_before_any_file_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.mcap");
    let out = run_cmd(&path).env(SIGKILL_AT_TICK_ENV, "soon").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(SIGKILL_AT_TICK_ENV) && stderr.contains("soon"),
        "{stderr}"
    );
    assert!(!path.exists());
}

/// `sil run` onto a 3 MiB tmpfs (in a mount namespace of its own, `unshare -rm`: no
/// privilege needed), which fills at t ≈ 340 s of `blast_of_wind`.
#[test]
fn a_disk_that_fills_mid_flight_says_disk_full_and_keeps_the_flight_up_to_it() {
    let dir = tempfile::tempdir().unwrap();
    let mnt = dir.path().join("small_disk");
    std::fs::create_dir(&mnt).unwrap();
    let kept = dir.path().join("kept.mcap");
    let stderr_file = dir.path().join("stderr.txt");
    let script = format!(
        "mount -t tmpfs -o size=3m tmpfs '{mnt}' || exit 99; \
         '{sil}' run --scenario {SCENARIO} --quiet --max-time-s {FLIGHT_S} --out '{mnt}/x.mcap' \
            > /dev/null 2> '{err}'; rc=$?; cp '{mnt}/x.mcap' '{kept}'; exit $rc",
        mnt = mnt.display(),
        sil = env!("CARGO_BIN_EXE_sil"),
        err = stderr_file.display(),
        kept = kept.display(),
    );
    let status = Command::new("unshare")
        .args(["-rm", "sh", "-c", &script])
        .env_remove(SIGKILL_AT_TICK_ENV)
        .status()
        .expect("unshare (util-linux) runs");
    assert_ne!(status.code(), Some(99), "could not mount a tmpfs in a mount namespace");
    let stderr = std::fs::read_to_string(&stderr_file).unwrap();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("disk full"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    // "recording the flight failed at t = 340.00 s: …"
    let failed_s: f64 = stderr
        .split("failed at t = ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no failure time in: {stderr}"));
    assert!(
        failed_s > 10.0 && failed_s < FLIGHT_S - 100.0,
        "the disk filled at t = {failed_s} s"
    );
    let last_s = check_crashed_log(&kept, failed_s, "disk full");
    eprintln!("disk full at t = {failed_s} s; the log holds the flight to t = {last_s} s");
}

/// A chunk the writer never ended (its header still the placeholder of all ones) that
/// the file cuts inside its compressed data: the reader reads every complete record of
/// it, says "unfinished chunk", and what it reads is still an exact prefix.
#[test]
fn an_unfinished_chunk_yields_its_complete_records() {
    let (ref_path, full) = reference();
    let bytes = std::fs::read(ref_path).unwrap();
    // Walk the top-level records to the 20th chunk.
    let le64 = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
    let mut pos = 8usize;
    let mut chunks = 0;
    let (start, len) = loop {
        let (op, len) = (bytes[pos], le64(pos + 1) as usize);
        if op == 0x06 {
            chunks += 1;
            if chunks == 20 {
                break (pos, len);
            }
        }
        pos += 9 + len;
    };
    // Chunk body: start, end time (8 + 8), uncompressed size (8), CRC (4), compression
    // (4 + n), compressed size (8), data.
    let name_len = u32::from_le_bytes(bytes[start + 9 + 28..start + 9 + 32].try_into().unwrap()) as usize;
    let data_start = start + 9 + 32 + name_len + 8;
    let data_len = start + 9 + len - data_start;
    let mut unfinished = bytes[..data_start + data_len * 3 / 4].to_vec();
    unfinished[start + 1..start + 9].copy_from_slice(&[0xff; 8]);
    unfinished[start + 9..start + 9 + 16].copy_from_slice(&[0; 16]);
    unfinished[start + 9 + 16..start + 9 + 28].copy_from_slice(&[0xff; 12]);
    unfinished[data_start - 8..data_start].copy_from_slice(&[0xff; 8]);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("unfinished.mcap");
    std::fs::write(&path, &unfinished).unwrap();
    let (msgs, damage) = digest(&path);
    let damage = damage.expect("incomplete");
    assert!(
        damage.reason.contains("unfinished chunk (the writer stopped)"),
        "{damage}"
    );
    assert_eq!(damage.offset, unfinished.len() as u64, "{damage}");
    assert!(msgs[..] == full[..msgs.len()], "an exact prefix");
    // The same file cut at the chunk's start: the unfinished chunk gave more.
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..start]).unwrap();
    let (before, _) = digest(&cut);
    assert!(
        msgs.len() > before.len(),
        "{} messages, {} without the chunk",
        msgs.len(),
        before.len()
    );
}
