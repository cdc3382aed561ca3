//! Outputs never overwrite inputs (issue 18): hard links, symbolic links and `..` paths
//! for every output option; scenario names that would escape out/mc; foreign --out
//! folders of campaigns; output checks before the flight; clearer messages.

use std::collections::BTreeMap;
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sil() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sil"))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        stderr(&out)
    );
    out
}

/// The command failed (exit 1, no panic) with a message holding every one of `words`
/// and a help line.
fn refused(out: &Output, words: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    for w in words {
        assert!(err.contains(w), "`{w}` in {err}");
    }
    assert!(err.contains("= help:"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// A 2 s flight with perfect sensors.
const TINY: &str =
    "[scenario]\nname = \"tiny\"\ndescription = \"d\"\n[plant.sensors]\nperfect_sensors = true\n[stop]\nmax_time_s = 2.0\n";

/// Every file under `dir` (symbolic links not followed) with its bytes: compared before
/// and after a refused command.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let t = e.file_type().unwrap();
            if t.is_dir() {
                walk(&e.path(), out);
            } else if t.is_file() {
                out.insert(e.path(), std::fs::read(e.path()).unwrap());
            } else {
                out.insert(
                    e.path(),
                    std::fs::read_link(e.path())
                        .unwrap()
                        .into_os_string()
                        .into_encoded_bytes(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, &mut out);
    out
}

/// `tiny.toml` in `dir` and its 2 s log `log.mcap`.
fn tiny_log(dir: &Path) -> (PathBuf, PathBuf) {
    let sc = dir.join("tiny.toml");
    std::fs::write(&sc, TINY).unwrap();
    let log = dir.join("log.mcap");
    ok(sil()
        .args(["run", "--quiet", "--scenario"])
        .arg(&sc)
        .arg("--out")
        .arg(&log)
        .output()
        .unwrap());
    (sc, log)
}

#[test]
fn run_refuses_outputs_that_are_the_scenario_file_by_link_or_dot_dot() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sc = d.join("scn.toml");
    std::fs::write(&sc, TINY).unwrap();
    let bytes = std::fs::read(&sc).unwrap();
    std::fs::hard_link(&sc, d.join("hard.mcap")).unwrap();
    symlink(&sc, d.join("soft.mcap")).unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    let cases: [(PathBuf, &str); 4] = [
        (d.join("hard.mcap"), "hard link"),
        (d.join("soft.mcap"), "symbolic link"),
        (d.join("sub/../scn.toml"), "spelt another way"),
        (d.join("missing/../scn.toml"), "spelt another way"),
    ];
    for flag in ["--out", "--summary"] {
        for (path, how) in &cases {
            let out = sil()
                .args(["run", "--quiet", "--scenario"])
                .arg(&sc)
                .arg(flag)
                .arg(path)
                .output()
                .unwrap();
            refused(&out, &[flag, "is the same file as --scenario", how, "destroy"]);
            assert!(out.stdout.is_empty(), "nothing flown");
            assert_eq!(std::fs::read(&sc).unwrap(), bytes, "{flag} {}", path.display());
        }
    }
    assert!(
        !d.join("missing").exists(),
        "no directory is created for a refused output"
    );
}

#[test]
fn replay_out_refuses_the_log_and_the_config_by_link_or_dot_dot() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (_, log) = tiny_log(d);
    let config = d.join("gains.toml");
    std::fs::write(&config, "[fsw.guidance]\nyaw_rate_bandwidth_radps = 5.0\n").unwrap();
    let before = snapshot(d);
    std::fs::hard_link(&log, d.join("loghard.mcap")).unwrap();
    symlink(&log, d.join("logsoft.mcap")).unwrap();
    std::fs::hard_link(&config, d.join("confhard.mcap")).unwrap();
    symlink(&config, d.join("confsoft.mcap")).unwrap();
    let cases: [(PathBuf, &str, &str); 5] = [
        (d.join("loghard.mcap"), "the log", "hard link"),
        (d.join("logsoft.mcap"), "the log", "symbolic link"),
        (d.join("new/../log.mcap"), "the log", "spelt another way"),
        (d.join("confhard.mcap"), "--config", "hard link"),
        (d.join("confsoft.mcap"), "--config", "symbolic link"),
    ];
    for (path, input, how) in &cases {
        for what_if in [&["--set", "fsw.guidance.yaw_rate_bandwidth_radps=5"][..], &["--config"]] {
            let mut cmd = sil();
            cmd.arg("replay").arg(&log).args(what_if);
            if what_if == ["--config"] {
                cmd.arg(&config);
            } else {
                cmd.arg("--config").arg(&config);
            }
            let out = cmd.arg("--out").arg(path).output().unwrap();
            refused(&out, &["--out", &format!("is the same file as {input}"), how]);
        }
    }
    let after: BTreeMap<PathBuf, Vec<u8>> = snapshot(d)
        .into_iter()
        .filter(|(p, _)| before.contains_key(p))
        .collect();
    assert_eq!(after, before, "the log and the config are intact");
    assert!(!d.join("new").exists());
}

#[test]
fn export_refuses_a_csv_file_that_is_the_log() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (_, log) = tiny_log(d);
    let bytes = std::fs::read(&log).unwrap();
    let export = |log: &Path, dir: &Path| sil().arg("export").arg(log).arg("--csv").arg(dir).output().unwrap();
    // A hard link and a symbolic link to the log at the name of a channel's CSV file.
    for (name, how) in [("hard", "hard link"), ("soft", "symbolic link")] {
        let dir = d.join(name);
        std::fs::create_dir(&dir).unwrap();
        let target = dir.join("plant_truth.csv");
        if name == "hard" {
            std::fs::hard_link(&log, &target).unwrap();
        } else {
            symlink(&log, &target).unwrap();
        }
        let out = export(&log, &dir);
        refused(&out, &["plant_truth.csv", "is the same file as the log", how]);
        assert_eq!(std::fs::read(&log).unwrap(), bytes);
    }
    // The log itself at a CSV file's name, exported into its own directory, also by `..`.
    let inside = d.join("inside");
    std::fs::create_dir(&inside).unwrap();
    let at_csv = inside.join("plant_truth.csv");
    std::fs::copy(&log, &at_csv).unwrap();
    for dir in [inside.clone(), inside.join("new/..")] {
        let out = export(&at_csv, &dir);
        refused(&out, &["plant_truth.csv", "is the same file as the log"]);
        assert_eq!(std::fs::read(&at_csv).unwrap(), bytes);
    }
    // --csv the log itself.
    let out = export(&log, &log);
    refused(&out, &["--csv", "is the same file as the log"]);
    assert_eq!(std::fs::read(&log).unwrap(), bytes);
    // A directory of its own: exported.
    ok(export(&log, &d.join("csv")));
    assert!(d.join("csv/plant_truth.csv").is_file());
}

#[test]
fn plot_refuses_figure_files_that_are_the_log_or_the_campaign_files() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (sc, log) = tiny_log(d);
    let bytes = std::fs::read(&log).unwrap();
    let plot = |args: &[&std::ffi::OsStr]| sil().arg("plot").args(args).output().unwrap();
    for (name, file, how) in [
        ("hard", "ground_track.png", "hard link"),
        ("soft", "ground_track.svg", "symbolic link"),
    ] {
        let dir = d.join(name);
        std::fs::create_dir(&dir).unwrap();
        if name == "hard" {
            std::fs::hard_link(&log, dir.join(file)).unwrap();
        } else {
            symlink(&log, dir.join(file)).unwrap();
        }
        let out = plot(&[log.as_os_str(), "--out".as_ref(), dir.as_os_str()]);
        refused(&out, &[file, "is the same file as the log", how]);
        assert_eq!(std::fs::read(&log).unwrap(), bytes);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no figure was written");
    }
    // The log at a figure's name, plotted into its own directory spelt with `..`.
    let inside = d.join("inside");
    std::fs::create_dir(&inside).unwrap();
    let at_png = inside.join("ground_track.png");
    std::fs::copy(&log, &at_png).unwrap();
    let dir = inside.join("new/..");
    let out = plot(&[at_png.as_os_str(), "--out".as_ref(), dir.as_os_str()]);
    refused(&out, &["ground_track.png", "is the same file as the log"]);
    assert_eq!(std::fs::read(&at_png).unwrap(), bytes);
    assert!(!inside.join("new").exists());

    // A campaign: its curves.csv at a figure's name.
    let campaign = d.join("mc");
    ok(sil()
        .args(["monte-carlo", "--quiet", "--runs", "2", "--scenario"])
        .arg(&sc)
        .arg("--out")
        .arg(&campaign)
        .output()
        .unwrap());
    let before = snapshot(&campaign);
    let figs = d.join("figs");
    std::fs::create_dir(&figs).unwrap();
    std::fs::hard_link(campaign.join("curves.csv"), figs.join("altitude_m.png")).unwrap();
    let out = plot(&[
        "--campaign".as_ref(),
        campaign.as_os_str(),
        "--out".as_ref(),
        figs.as_os_str(),
    ]);
    refused(
        &out,
        &[
            "altitude_m.png",
            "is the same file as the campaign's",
            "curves.csv",
            "hard link",
        ],
    );
    assert_eq!(snapshot(&campaign), before);
    assert_eq!(std::fs::read_dir(&figs).unwrap().count(), 1);
}

/// Two shards (0/2, 1/2) of a 4-run campaign of the 2 s scenario in `d/s0`, `d/s1`.
fn two_shards(d: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let sc = d.join("tiny.toml");
    std::fs::write(&sc, TINY).unwrap();
    let shard = |i: u32| {
        let out = d.join(format!("s{i}"));
        ok(sil()
            .args([
                "monte-carlo",
                "--quiet",
                "--runs",
                "4",
                "--shard",
                &format!("{i}/2"),
                "--scenario",
            ])
            .arg(&sc)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap());
        out
    };
    let (s0, s1) = (shard(0), shard(1));
    (sc, s0, s1)
}

fn merge(dirs: &[&Path], out: &Path, extra: &[&str]) -> Output {
    sil()
        .arg("mc-merge")
        .args(dirs)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn mc_merge_refuses_an_out_that_is_a_shard_or_links_into_one() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (_, s0, s1) = two_shards(d);
    let shards = [s0.as_path(), s1.as_path()];
    let before = (snapshot(&s0), snapshot(&s1));
    // The shard itself, by `..` and through a symbolic link.
    symlink(&s1, d.join("to_s1")).unwrap();
    for out in [s0.clone(), d.join("x/../s0"), d.join("to_s1")] {
        for force in [&[][..], &["--force"]] {
            let o = merge(&shards, &out, force);
            refused(&o, &["--out", "is the same directory as the shard's"]);
        }
    }
    // out/runs a symbolic link to a shard's runs/: prepare_dir would remove its files.
    let m1 = d.join("m1");
    std::fs::create_dir(&m1).unwrap();
    symlink(s0.join("runs"), m1.join("runs")).unwrap();
    refused(
        &merge(&shards, &m1, &["--force"]),
        &["m1/runs", "is the same directory as the shard's"],
    );
    // Hard links of the shards' files inside out: campaign.json, a run record.
    let m2 = d.join("m2");
    std::fs::create_dir_all(m2.join("runs")).unwrap();
    std::fs::hard_link(s0.join("campaign.json"), m2.join("campaign.json")).unwrap();
    refused(
        &merge(&shards, &m2, &["--force"]),
        &["m2/campaign.json", "is the same file as the shard's", "hard link"],
    );
    let m3 = d.join("m3");
    std::fs::create_dir_all(m3.join("runs")).unwrap();
    std::fs::hard_link(s1.join("runs/run_00001.json"), m3.join("runs/run_00001.json")).unwrap();
    for force in [&[][..], &["--force"]] {
        refused(
            &merge(&shards, &m3, force),
            &["m3/runs/run_00001.json", "is the same file as the shard's", "hard link"],
        );
    }
    assert_eq!((snapshot(&s0), snapshot(&s1)), before, "the shards are intact");
    // A new directory: merged.
    ok(merge(&shards, &d.join("merged"), &[]));
}

#[test]
fn scenario_names_that_would_escape_out_mc_are_refused_and_nothing_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cwd = d.join("cwd");
    std::fs::create_dir(&cwd).unwrap();
    let abs = d.join("abs/x");
    for (i, name) in [
        abs.display().to_string(),
        "../../x".to_owned(),
        "a/b".to_owned(),
        ".hidden".to_owned(),
    ]
    .iter()
    .enumerate()
    {
        let sc = d.join(format!("bad{i}.toml"));
        std::fs::write(
            &sc,
            format!("[scenario]\ndescription = \"d\"\nname = \"{name}\"\n[stop]\nmax_time_s = 2.0\n"),
        )
        .unwrap();
        for cmd in [&["monte-carlo", "--quiet", "--runs", "1"][..], &["run", "--quiet"]] {
            let out = sil()
                .current_dir(&cwd)
                .args(cmd)
                .arg("--scenario")
                .arg(&sc)
                .output()
                .unwrap();
            refused(&out, &[&format!("bad{i}.toml:3:"), "scenario.name", "letters, digits"]);
        }
    }
    assert_eq!(
        std::fs::read_dir(&cwd).unwrap().count(),
        0,
        "nothing written in the working directory"
    );
    assert!(!d.join("abs").exists() && !d.join("x").exists());

    // mc-merge's default out/mc/NAME from an edited campaign.json.
    let sc = d.join("tiny.toml");
    std::fs::write(&sc, TINY).unwrap();
    let campaign = d.join("c");
    ok(sil()
        .args(["monte-carlo", "--quiet", "--runs", "1", "--scenario"])
        .arg(&sc)
        .arg("--out")
        .arg(&campaign)
        .output()
        .unwrap());
    let file = campaign.join("campaign.json");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("\"scenario\": \"tiny\"", "\"scenario\": \"../../x\"");
    assert!(text.contains("../../x"));
    std::fs::write(&file, text).unwrap();
    let out = sil().current_dir(&cwd).arg("mc-merge").arg(&campaign).output().unwrap();
    refused(&out, &["campaign.json", "../../x", "--out DIR"]);
    assert_eq!(std::fs::read_dir(&cwd).unwrap().count(), 0);
    assert!(!d.join("x").exists());
}

#[test]
fn a_foreign_non_empty_folder_is_not_a_campaign_out_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (sc, s0, s1) = two_shards(d);
    let foreign = d.join("thesis");
    std::fs::create_dir_all(foreign.join("runs")).unwrap();
    std::fs::create_dir_all(foreign.join("figures")).unwrap();
    std::fs::write(foreign.join("notes.txt"), "my notes").unwrap();
    std::fs::write(foreign.join("aggregate.json"), "my own aggregate").unwrap();
    std::fs::write(foreign.join("runs/run_00000.json"), "my own run").unwrap();
    std::fs::write(foreign.join("figures/a.png"), "png").unwrap();
    let before = snapshot(&foreign);
    let mc = |out: &Path, extra: &[&str]| {
        sil()
            .args(["monte-carlo", "--quiet", "--runs", "2", "--scenario"])
            .arg(&sc)
            .arg("--out")
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    refused(
        &mc(&foreign, &[]),
        &["thesis", "not a campaign directory", "notes.txt", "--force"],
    );
    assert_eq!(snapshot(&foreign), before, "untouched");
    refused(
        &merge(&[&s0, &s1], &foreign, &[]),
        &["thesis", "not a campaign directory", "--force"],
    );
    assert_eq!(snapshot(&foreign), before, "untouched");
    // A file as --out, and a campaign.json that does not read.
    refused(&mc(&foreign.join("notes.txt"), &[]), &["notes.txt", "not a directory"]);
    let garbage = d.join("garbage");
    std::fs::create_dir(&garbage).unwrap();
    std::fs::write(garbage.join("campaign.json"), "{ not json").unwrap();
    refused(&mc(&garbage, &[]), &["campaign.json that does not read", "--force"]);
    assert_eq!(
        std::fs::read_to_string(garbage.join("campaign.json")).unwrap(),
        "{ not json"
    );
    // An empty folder, and the default layout of out/mc/NAME beside its shards: accepted.
    let empty = d.join("empty");
    std::fs::create_dir(&empty).unwrap();
    ok(mc(&empty, &[]));
    let parent = d.join("mc/tiny");
    std::fs::create_dir_all(&parent).unwrap();
    std::fs::rename(&s0, parent.join("shard-0-of-2")).unwrap();
    std::fs::rename(&s1, parent.join("shard-1-of-2")).unwrap();
    ok(merge(
        &[&parent.join("shard-0-of-2"), &parent.join("shard-1-of-2")],
        &parent,
        &[],
    ));
    assert!(parent.join("aggregate.json").is_file());
    // With --force the foreign folder is written; its other files stay.
    ok(mc(&foreign, &["--force"]));
    assert_eq!(std::fs::read_to_string(foreign.join("notes.txt")).unwrap(), "my notes");
    assert!(foreign.join("campaign.json").is_file());
}

#[test]
fn an_unwritable_summary_fails_before_the_flight() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("file.txt"), "x").unwrap();
    let ro = d.join("ro");
    std::fs::create_dir(&ro).unwrap();
    let mut perms = std::fs::metadata(&ro).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o555);
    std::fs::set_permissions(&ro, perms).unwrap();
    // Root writes into a read-only directory: that case is then not one.
    let ro_refuses = std::fs::write(ro.join("probe"), "").is_err();
    let mut cases = vec![(d.join("file.txt/s.json"), "cannot create its directory")];
    if ro_refuses {
        cases.push((ro.join("s.json"), "cannot be written"));
    }
    for (summary, words) in cases {
        let log = d.join("log.mcap");
        let started = std::time::Instant::now();
        // A whole descent of blast_of_wind, were it flown.
        let out = sil()
            .args(["run", "--quiet", "--scenario", "blast_of_wind", "--out"])
            .arg(&log)
            .arg("--summary")
            .arg(&summary)
            .output()
            .unwrap();
        refused(&out, &["--summary", words]);
        assert!(out.stdout.is_empty(), "nothing flown");
        assert!(!log.exists(), "no log left");
        assert!(
            started.elapsed() < std::time::Duration::from_secs(5),
            "{:?}",
            started.elapsed()
        );
    }
    // An existing --out is probed without being truncated before the flight.
    let existing = d.join("existing.mcap");
    std::fs::write(&existing, "old log").unwrap();
    let out = sil()
        .args(["run", "--quiet", "--scenario", "blast_of_wind", "--out"])
        .arg(&existing)
        .arg("--summary")
        .arg(d.join("file.txt/s.json"))
        .output()
        .unwrap();
    refused(&out, &["--summary"]);
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), "old log");
}

#[test]
fn a_scenario_typo_suggests_the_closest_builtin() {
    let out = sil().args(["run", "--scenario", "blast_of_wnd"]).output().unwrap();
    refused(
        &out,
        &[
            "no built-in scenario is named `blast_of_wnd`",
            "= help: did you mean `blast_of_wind`?",
        ],
    );
    let out = sil()
        .args(["monte-carlo", "--runs", "1", "--scenario", "nothing_like_any"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(!stderr(&out).contains("did you mean"), "{}", stderr(&out));
}

#[test]
fn max_time_s_beyond_the_scenario_cap_is_refused() {
    for t in ["1e300", "1000001", "inf", "0", "-5"] {
        let out = sil()
            .args(["run", "--quiet", "--scenario", "ballistic", "--max-time-s", t])
            .output()
            .unwrap();
        refused(&out, &["--max-time-s", "(0, 1e6]"]);
        assert!(out.stdout.is_empty());
    }
    let out = sil()
        .args(["run", "--quiet", "--scenario", "ballistic", "--max-time-s", "1e300"])
        .output()
        .unwrap();
    assert!(stderr(&out).contains("--max-time-s 1e300:"), "{}", stderr(&out));
}

#[test]
fn a_corrupt_run_record_names_the_file_and_the_command_that_re_flies_it() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (_, s0, s1) = two_shards(d);
    let record = s1.join("runs/run_00003.json");
    let good = std::fs::read(&record).unwrap();
    std::fs::write(&record, "garbage").unwrap();
    let merged = d.join("merged");
    let out = merge(&[&s0, &s1], &merged, &[]);
    refused(
        &out,
        &[
            "run_00003.json:1:1: not a run record",
            "--first-run 3 --runs 1",
            "delete",
        ],
    );
    assert!(!merged.exists(), "nothing merged");
    // The command of the help line repairs the shard.
    let err = stderr(&out);
    let command = err
        .split("copy its files back: `")
        .nth(1)
        .and_then(|rest| rest.split('`').next())
        .unwrap_or_else(|| panic!("no command in {err}"));
    let command = command.replacen("sil ", &format!("{} ", env!("CARGO_BIN_EXE_sil")), 1);
    ok(Command::new("sh").arg("-c").arg(&command).output().unwrap());
    assert_eq!(
        std::fs::read(&record).unwrap(),
        good,
        "the re-flown record is the original"
    );
    ok(merge(&[&s0, &s1], &merged, &[]));
    // Another run's record in its place: the same help.
    std::fs::copy(s1.join("runs/run_00001.json"), &record).unwrap();
    refused(
        &merge(&[&s0, &s1], &d.join("merged2"), &[]),
        &["holds run 1", "expected run 3", "--first-run 3 --runs 1"],
    );
}
