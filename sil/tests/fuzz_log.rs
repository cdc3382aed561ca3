//! Bounded-time fuzzing of the log reader ([`sil::log::stream_log`]), `make fuzz-log`:
//! for `FUZZ_SECONDS` (default 60), mutations of one small real log (12 s of
//! blast_of_wind) drawn from a seeded ChaCha8 stream:
//!
//! - `bytes`: random bytes (alone, after the MCAP magic, or after a real prefix of the log);
//! - `cut`: the log cut at a random length;
//! - `flip`: 1–8 random bytes of the log XORed with a random non-zero mask;
//! - `splice`: 1–64 random bytes inserted at a random place of the log;
//! - `dup` (only when asked for: `FUZZ_CLASSES=dup`): a slice of the log itself inserted at a
//!   record boundary (well-formed records, out of place).
//!
//! After each, the reader must not panic, and the messages it handed over (topic, time,
//! sequence, bytes) must be an exact prefix of the intact log's: damage stops reading, it
//! never yields altered, extra or reordered messages. A cut log must also report damage.
//!
//! Reproducible: case K of seed S is drawn from its own stream, so `FUZZ_SEED=S FUZZ_CASE=K`
//! re-runs that case alone; every failing file is written to
//! `target/tmp/fuzz_log/seed-S-case-K.mcap`. Other settings: `FUZZ_CLASSES=cut,flip`
//! (default `bytes,cut,flip,splice`).

mod common;
use common::{fly, shortened};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sil::log::{self, LogItem};

/// (topic, time, sequence, bytes) of one message.
type Message = (String, u64, u32, Vec<u8>);

/// What the reader made of a file: the messages handed over (also when it then returned
/// an error), and its verdict.
struct Outcome {
    messages: Vec<Message>,
    /// `Ok(damage)`, or the error's text.
    result: Result<Option<log::Damage>, String>,
}

/// Read `path` with `stream_log`; `Err` when it panicked.
fn read(path: &Path) -> Result<Outcome, String> {
    let mut messages = Vec::new();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        log::stream_log(path, |item| {
            if let LogItem::Message(m) = item {
                messages.push((m.topic.to_owned(), m.log_time_ns, m.sequence, m.data.to_vec()));
            }
            ControlFlow::Continue(())
        })
    }));
    match r {
        Err(panic) => Err(panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".to_owned())),
        Ok(r) => Ok(Outcome {
            messages,
            result: r.map(|end| end.damage).map_err(|e| e.to_string()),
        }),
    }
}

/// The top-level records of an intact log: (offset, opcode).
fn records(bytes: &[u8]) -> Vec<(usize, u8)> {
    let mut out = Vec::new();
    let mut pos = 8usize;
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().expect("8 bytes")) as usize;
        out.push((pos, op));
        if op == 0x02 {
            break; // footer
        }
        pos += 9 + len;
    }
    out
}

struct Rng(ChaCha8Rng);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.0.next_u64() % n as u64) as usize
        }
    }
    fn byte(&mut self) -> u8 {
        self.0.next_u32() as u8
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        let mut v = vec![0u8; n];
        self.0.fill_bytes(&mut v);
        v
    }
}

/// The intact log and where its records start.
struct Original {
    bytes: Vec<u8>,
    messages: Vec<Message>,
    /// Offsets of the top-level records (and the end of the file).
    boundaries: Vec<usize>,
}

impl Original {
    /// A position in `0..=len`: uniform, or (half the time) near a record boundary, where
    /// the opcodes, lengths and headers that steer the reader are.
    fn position(&self, rng: &mut Rng, len: usize) -> usize {
        if rng.below(2) == 0 || self.boundaries.is_empty() {
            rng.below(len + 1)
        } else {
            let b = self.boundaries[rng.below(self.boundaries.len())];
            (b + rng.below(48)).saturating_sub(8).min(len)
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    Bytes,
    Cut,
    Flip,
    Splice,
    Dup,
}

impl Class {
    fn name(self) -> &'static str {
        match self {
            Class::Bytes => "bytes",
            Class::Cut => "cut",
            Class::Flip => "flip",
            Class::Splice => "splice",
            Class::Dup => "dup",
        }
    }
    fn parse(s: &str) -> Option<Class> {
        [Class::Bytes, Class::Cut, Class::Flip, Class::Splice, Class::Dup]
            .into_iter()
            .find(|c| c.name() == s.trim())
    }
}

/// Case `case` of `class`: the mutated file and a description that reproduces it.
fn mutate(orig: &Original, class: Class, rng: &mut Rng) -> (Vec<u8>, String) {
    let b = &orig.bytes;
    match class {
        Class::Bytes => {
            let n = rng.below(4096);
            match rng.below(3) {
                0 => (rng.bytes(n), format!("{n} random bytes")),
                1 => {
                    let mut v = mcap::MAGIC.to_vec();
                    v.extend(rng.bytes(n));
                    (v, format!("the MCAP magic, then {n} random bytes"))
                }
                _ => {
                    let keep = orig.position(rng, b.len());
                    let mut v = b[..keep].to_vec();
                    v.extend(rng.bytes(n));
                    (v, format!("the log's first {keep} bytes, then {n} random bytes"))
                }
            }
        }
        Class::Cut => {
            let len = orig.position(rng, b.len());
            (b[..len].to_vec(), format!("cut at {len} of {} bytes", b.len()))
        }
        Class::Flip => {
            let mut v = b.clone();
            let n = 1 + rng.below(8);
            let mut d = String::from("xor");
            for _ in 0..n {
                let at = orig.position(rng, b.len() - 1);
                let mask = rng.byte().max(1);
                v[at] ^= mask;
                let _ = write!(d, " [{at}]^=0x{mask:02x}");
            }
            (v, d)
        }
        Class::Splice => {
            let mut v = b.clone();
            let at = orig.position(rng, b.len());
            let n = 1 + rng.below(64);
            let garbage = rng.bytes(n);
            let hex: String = garbage.iter().map(|x| format!("{x:02x}")).collect();
            v.splice(at..at, garbage);
            (v, format!("{n} bytes {hex} inserted at {at}"))
        }
        Class::Dup => {
            let mut v = b.clone();
            let from = orig.boundaries[rng.below(orig.boundaries.len())];
            let later: Vec<usize> = orig.boundaries.iter().copied().filter(|&x| x > from).collect();
            let to = if later.is_empty() {
                b.len()
            } else {
                later[rng.below(later.len())]
            };
            let at = orig.boundaries[rng.below(orig.boundaries.len())];
            let copy = b[from..to].to_vec();
            v.splice(at..at, copy);
            (v, format!("bytes {from}..{to} (whole records) inserted again at {at}"))
        }
    }
}

/// Why an outcome breaks the reader's promise (`None`: it keeps it).
fn violation(orig: &Original, class: Class, mutated: &[u8], out: &Result<Outcome, String>) -> Option<String> {
    let out = match out {
        Err(panic) => return Some(format!("the reader panicked: {panic}")),
        Ok(o) => o,
    };
    let n = out.messages.len();
    if n > orig.messages.len() {
        return Some(format!(
            "{n} messages handed over, the intact log has {}",
            orig.messages.len()
        ));
    }
    if let Some(i) = (0..n).find(|&i| out.messages[i] != orig.messages[i]) {
        let (t, time, seq, data) = &out.messages[i];
        let (t0, time0, seq0, data0) = &orig.messages[i];
        return Some(format!(
            "message {i} of {n} differs from the intact log's: got ({t}, t = {time} ns, seq {seq}, {} bytes), the log has ({t0}, t = {time0} ns, seq {seq0}, {} bytes){}",
            data.len(),
            data0.len(),
            if t == t0 && time == time0 && seq == seq0 { " (same header, other bytes)" } else { "" }
        ));
    }
    if class == Class::Cut && mutated.len() < orig.bytes.len() {
        if let Ok(None) = &out.result {
            return Some(format!(
                "a log cut at {} of {} bytes read as intact ({n} messages)",
                mutated.len(),
                orig.bytes.len()
            ));
        }
    }
    None
}

fn env_u64(name: &str, default: u64) -> u64 {
    match std::env::var(name) {
        Ok(v) => v
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("{name}={v}: give a whole number")),
        Err(_) => default,
    }
}

/// The stream of case `case` of seed `seed` (SplitMix64 of both: cases are independent).
fn case_rng(seed: u64, case: u64) -> Rng {
    let mut z = seed ^ case.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    Rng(ChaCha8Rng::seed_from_u64(z))
}

#[derive(Default)]
struct Tally {
    cases: u64,
    errors: u64,
    damaged: u64,
    intact: u64,
    /// Intact by the reader's word but fewer messages than the log has.
    intact_short: u64,
    failures: u64,
}

#[test]
#[ignore = "bounded-time fuzzing: make fuzz-log FUZZ_SECONDS=60"]
fn fuzzed_logs_never_panic_and_read_an_exact_prefix() {
    let seconds = env_u64("FUZZ_SECONDS", 60);
    let seed = env_u64("FUZZ_SEED", 0);
    let only_case = std::env::var("FUZZ_CASE").ok().map(|_| env_u64("FUZZ_CASE", 0));
    let classes: Vec<Class> = std::env::var("FUZZ_CLASSES")
        .unwrap_or_else(|_| "bytes,cut,flip,splice".to_owned())
        .split(',')
        .map(|s| {
            Class::parse(s)
                .unwrap_or_else(|| panic!("FUZZ_CLASSES: unknown class `{s}` (bytes, cut, flip, splice, dup)"))
        })
        .collect();

    let dir = tempfile::tempdir().expect("temp dir");
    let log_path = dir.path().join("small.mcap");
    fly(&shortened("blast_of_wind", 12.0), 0, &log_path);
    let bytes = std::fs::read(&log_path).expect("read the log");
    let intact = read(&log_path).expect("the intact log reads without a panic");
    assert!(
        matches!(intact.result, Ok(None)),
        "the intact log reads with damage: {:?}",
        intact.result.as_ref().map(|d| d.as_ref().map(ToString::to_string))
    );
    let mut boundaries: Vec<usize> = records(&bytes).into_iter().map(|(p, _)| p).collect();
    boundaries.push(bytes.len());
    let orig = Original {
        bytes,
        messages: intact.messages,
        boundaries,
    };
    println!(
        "fuzz_log: seed {seed}, {seconds} s, classes {}; the intact log: {} bytes, {} records, {} messages",
        classes.iter().map(|c| c.name()).collect::<Vec<_>>().join(","),
        orig.bytes.len(),
        orig.boundaries.len() - 1,
        orig.messages.len()
    );

    let failures_dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz_log");
    let path = dir.path().join("mutated.mcap");
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let mut tally: BTreeMap<Class, Tally> = BTreeMap::new();
    let mut reports: Vec<String> = Vec::new();
    let mut case = only_case.unwrap_or(0);
    loop {
        if only_case.is_none() && Instant::now() >= deadline {
            break;
        }
        let class = classes[(case % classes.len() as u64) as usize];
        let mut rng = case_rng(seed, case);
        let (mutated, description) = mutate(&orig, class, &mut rng);
        std::fs::write(&path, &mutated).expect("write the mutated log");
        let out = read(&path);
        let t = tally.entry(class).or_default();
        t.cases += 1;
        if let Ok(o) = &out {
            match &o.result {
                Err(_) => t.errors += 1,
                Ok(Some(_)) => t.damaged += 1,
                Ok(None) => {
                    t.intact += 1;
                    if o.messages.len() < orig.messages.len() {
                        t.intact_short += 1;
                    }
                }
            }
        }
        if let Some(why) = violation(&orig, class, &mutated, &out) {
            t.failures += 1;
            // Every failure is listed (one line each, up to 100); the first few of each
            // class are described in full, and their files kept.
            if t.failures > 3 {
                if reports.len() < 100 {
                    let line = format!(
                        "FAIL [{}] FUZZ_SEED={seed} FUZZ_CASE={case}: {description}",
                        class.name()
                    );
                    println!("{line}");
                    reports.push(line);
                }
            } else {
                let _ = std::fs::create_dir_all(&failures_dir);
                let file = failures_dir.join(format!("seed-{seed}-case-{case}.mcap"));
                let _ = std::fs::write(&file, &mutated);
                let verdict = match &out {
                    Ok(Outcome {
                        result: Ok(Some(d)), ..
                    }) => format!("reader: damage: {d}"),
                    Ok(Outcome { result: Ok(None), .. }) => "reader: intact".to_owned(),
                    Ok(Outcome { result: Err(e), .. }) => format!("reader: error: {e}"),
                    Err(_) => "reader: panicked".to_owned(),
                };
                let report = format!(
                    "FAIL [{}] FUZZ_SEED={seed} FUZZ_CASE={case}: {description}\n    {why}\n    {verdict}\n    file: {}",
                    class.name(),
                    file.display()
                );
                println!("{report}");
                reports.push(report);
            }
        }
        if only_case.is_some() {
            break;
        }
        case += 1;
    }

    let total: u64 = tally.values().map(|t| t.cases).sum();
    println!("fuzz_log: {total} cases tried (seed {seed}):");
    for (class, t) in &tally {
        println!(
            "  {:<7} {:>8} cases: {:>8} not MCAP / unreadable, {:>8} damage reported, {:>8} read as intact ({} of them short of the log's messages), {} failures",
            class.name(),
            t.cases,
            t.errors,
            t.damaged,
            t.intact,
            t.intact_short,
            t.failures
        );
    }
    let failures: u64 = tally.values().map(|t| t.failures).sum();
    assert!(
        failures == 0,
        "{failures} of {total} fuzz cases broke the reader's promise (no panic, an exact prefix):\n{}",
        reports.join("\n")
    );
}
