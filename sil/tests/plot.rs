//! `sil plot`: figures of short flown logs and of a small campaign; the marked end of the
//! ground track against the summary; skipped figures; errors for missing inputs.

use std::path::{Path, PathBuf};
use std::process::Command;

use sil::monte_carlo::{run_campaign, CampaignOptions, Shard};
use sil::plot::{plot_campaign, plot_log, PlotError, PlotReport, TrackEndKind};
use sil::review::load_flight;
use sil::run::{run, RunOptions};
use sil::scenario::{self, LoadedScenario, ScenarioOrigin};

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

fn fly(sc: &LoadedScenario, out: &Path) {
    run(
        sc,
        &RunOptions {
            seed: 0,
            out: Some(out.to_path_buf()),
            progress: false,
            single_thread: true,
            pil: None,
            stop: None,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
}

/// A built-in scenario cut to `max_time_s`.
fn builtin_cut(name: &str, max_time_s: f64) -> LoadedScenario {
    let mut sc = scenario::load(name).unwrap_or_else(|e| panic!("{e}"));
    sc.scenario.stop.max_time_s = max_time_s;
    sc
}

/// The ballistic scenario released at 300 m: touches down after about 90 s. `extra` is
/// appended to its TOML.
fn low_ballistic(extra: &str) -> LoadedScenario {
    let base = scenario::load("ballistic").unwrap_or_else(|e| panic!("{e}"));
    let from = "altitude_m = 40000.0";
    assert!(base.source.contains(from), "ballistic.toml no longer has `{from}`");
    let source = format!("{}{extra}", base.source.replacen(from, "altitude_m = 300.0", 1));
    scenario::parse(&source, ScenarioOrigin::File(PathBuf::from("ballistic_low.toml")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Every reported file exists, is non-empty and is a PNG or an SVG; each figure has one of each.
fn check_files(report: &PlotReport, out: &Path) {
    assert!(!report.figures.is_empty());
    for fig in &report.figures {
        let exts: Vec<_> = fig
            .files
            .iter()
            .map(|f| f.extension().and_then(|e| e.to_str()).unwrap_or(""))
            .collect();
        assert_eq!(exts, ["png", "svg"], "{}", fig.name);
        assert!(!fig.caption.is_empty(), "{}", fig.name);
    }
    for file in report.files() {
        assert_eq!(file.parent(), Some(out), "{}", file.display());
        let bytes = std::fs::read(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        assert!(bytes.len() > 1000, "{}: {} bytes", file.display(), bytes.len());
        match file.extension().and_then(|e| e.to_str()) {
            Some("png") => assert!(bytes.starts_with(&PNG_SIGNATURE), "{}: not a PNG", file.display()),
            Some("svg") => {
                let text = std::str::from_utf8(&bytes).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
                assert!(text.trim_start().starts_with("<svg"), "{}", file.display());
                assert!(text.trim_end().ends_with("</svg>"), "{}", file.display());
                assert!(text.contains("<text"), "{}: no text", file.display());
                assert_eq!(
                    text.matches('<').count(),
                    text.matches('>').count(),
                    "{}",
                    file.display()
                );
            }
            other => panic!("{}: unexpected extension {other:?}", file.display()),
        }
    }
}

fn names(report: &PlotReport) -> Vec<&str> {
    report.figures.iter().map(|f| f.name.as_str()).collect()
}

#[test]
fn blast_of_wind_figures_and_end_of_flight() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("blast.mcap");
    fly(&builtin_cut("blast_of_wind", 400.0), &log);
    let out = dir.path().join("figures");
    let report = plot_log(&log, &out).unwrap_or_else(|e| panic!("{e}"));
    check_files(&report, &out);
    assert_eq!(report.scenario, "blast_of_wind");
    assert!(report.damage.is_none());
    for name in [
        "ground_track",
        "trajectory_3d",
        "altitude_velocity",
        "alpha_beta",
        "delta_a",
        "line_tension",
        "supply_power",
        "camera_pointing",
    ] {
        assert!(
            report.figure(name).is_some(),
            "{name} missing: drew {:?}",
            names(&report)
        );
    }
    // Lateral track hold: no heading law, so no heading command.
    let reason = report.skip_reason("heading").expect("heading should be skipped");
    assert!(reason.contains("heading"), "{reason}");
    assert!(report.figure("heading").is_none());
    assert!(!out.join("heading.png").exists());
    // Not guidance mode landing_site: no landing figure.
    let reason = report
        .skip_reason("landing_ground_track")
        .expect("landing_ground_track should be skipped");
    assert!(reason.contains("landing_site"), "{reason}");

    // No touchdown within 400 s: the track ends at the end record's final truth.
    let data = load_flight(&log).unwrap();
    assert!(data.summary.touchdown_north_m.is_none());
    let end = report.ground_track_end.expect("ground track end");
    assert_eq!(end.kind, TrackEndKind::EndOfFlight);
    let fin = &data.end.as_ref().expect("end record").final_truth;
    let last = data.truth.last().unwrap();
    assert!((end.north_m - fin.position_ned_m[0]).abs() <= 1e-9, "{end:?}");
    assert!((end.east_m - fin.position_ned_m[1]).abs() <= 1e-9, "{end:?}");
    assert!((end.time_s - fin.time_s).abs() <= 1e-9);
    // … which is the last truth sample or within one truth interval after it.
    assert!(
        fin.time_s - last.time_s <= 0.1 + 1e-9,
        "{} vs {}",
        fin.time_s,
        last.time_s
    );
    assert!((end.north_m - last.position_ned_m[0]).abs() < 5.0);
}

#[test]
fn touchdown_point_is_the_summary_touchdown() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("ballistic.mcap");
    fly(&low_ballistic(""), &log);
    let out = dir.path().join("figures");
    let report = plot_log(&log, &out).unwrap_or_else(|e| panic!("{e}"));
    check_files(&report, &out);
    let data = load_flight(&log).unwrap();
    assert!(data.summary.touched_down, "the low ballistic descent should land");
    let end = report.ground_track_end.expect("ground track end");
    assert_eq!(end.kind, TrackEndKind::Touchdown);
    let (n, e) = (
        data.summary.touchdown_north_m.unwrap(),
        data.summary.touchdown_east_m.unwrap(),
    );
    assert!((end.north_m - n).abs() <= 1e-9, "{} vs {n}", end.north_m);
    assert!((end.east_m - e).abs() <= 1e-9, "{} vs {e}", end.east_m);
    assert!((end.time_s - data.summary.descent_time_s.unwrap()).abs() <= 1e-9);
    assert!(report.skip_reason("heading").is_some());
    assert!(report.figure("ground_track").unwrap().caption.contains("touchdown"));
}

#[test]
fn motor_figures_are_skipped_with_ideal_actuators() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("ideal.mcap");
    fly(&low_ballistic("\n[plant.actuators]\nideal_actuators = true\n"), &log);
    let out = dir.path().join("figures");
    let report = plot_log(&log, &out).unwrap_or_else(|e| panic!("{e}"));
    check_files(&report, &out);
    for name in ["line_tension", "supply_power"] {
        let reason = report
            .skip_reason(name)
            .unwrap_or_else(|| panic!("{name} should be skipped: drew {:?}", names(&report)));
        assert!(reason.contains("ideal actuators"), "{reason}");
    }
    assert!(report.figure("delta_a").is_some());
}

#[test]
fn heading_figure_with_a_heading_law() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("s.mcap");
    // The S manoeuvre's first heading step is at 300 s.
    fly(&builtin_cut("s_maneuver", 400.0), &log);
    let out = dir.path().join("figures");
    let report = plot_log(&log, &out).unwrap_or_else(|e| panic!("{e}"));
    check_files(&report, &out);
    assert!(
        report.figure("heading").is_some(),
        "heading skipped: {:?}",
        report.skip_reason("heading")
    );
}

#[test]
fn cli_plots_a_log_and_rejects_no_input() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("ballistic.mcap");
    fly(&low_ballistic(""), &log);
    let out = dir.path().join("cli");
    let o = Command::new(env!("CARGO_BIN_EXE_sil"))
        .args(["plot", log.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("ground_track"), "{stdout}");
    assert!(stdout.contains("skipped"), "{stdout}");
    assert!(stdout.contains("ground track ends at touchdown"), "{stdout}");
    assert!(out.join("ground_track.png").is_file() && out.join("ground_track.svg").is_file());

    // No font: a clear error naming what was tried and the package to install.
    let o = Command::new(env!("CARGO_BIN_EXE_sil"))
        .args(["plot", log.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .env("SIL_PLOT_FONT", dir.path().join("no_font.ttf"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no_font.ttf") && err.contains("fonts-dejavu-core"),
        "{err}"
    );

    let o = Command::new(env!("CARGO_BIN_EXE_sil"))
        .args(["plot", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--campaign") || err.contains("<LOG>"), "{err}");
}

#[test]
fn missing_log_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("no_such_flight.mcap");
    let err = plot_log(&log, &dir.path().join("out")).expect_err("a missing log must fail");
    assert!(matches!(err, PlotError::Log(_)), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("no_such_flight.mcap"), "{msg}");
    assert!(
        !dir.path().join("out").exists(),
        "no output directory for a failed read"
    );
}

#[test]
fn campaign_without_curves_errors_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let err = plot_campaign(dir.path(), &dir.path().join("out")).expect_err("no curves.csv must fail");
    assert!(matches!(err, PlotError::Campaign { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("curves.csv"), "{msg}");
    assert!(msg.contains(&dir.path().display().to_string()), "{msg}");
    assert!(msg.contains("sil monte-carlo"), "{msg}");

    let missing = dir.path().join("no_such_campaign");
    let msg = plot_campaign(&missing, &dir.path().join("out"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("no_such_campaign") && msg.contains("no such directory"),
        "{msg}"
    );

    // A damaged curves.csv: the line and column are named.
    std::fs::write(dir.path().join("curves.csv"), "time_s,runs\n0,2\n1,zwei\n").unwrap();
    let msg = plot_campaign(dir.path(), &dir.path().join("out"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("line 3") && msg.contains("`runs`") && msg.contains("zwei"),
        "{msg}"
    );
}

#[test]
fn campaign_wind_error_curves() {
    let dir = tempfile::tempdir().unwrap();
    let mc = dir.path().join("mc");
    let report = run_campaign(
        &low_ballistic(""),
        &CampaignOptions {
            base_seed: 0,
            first_run: 0,
            runs: 2,
            shard: Shard::ALL,
            jobs: 1,
            out: mc.clone(),
            progress: false,
            force: false,
            record_logs: false,
            worker_nice: sil::monte_carlo::DEFAULT_WORKER_NICE,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(report.failed().is_empty());
    let out = dir.path().join("figures");
    let plots = plot_campaign(&mc, &out).unwrap_or_else(|e| panic!("{e}"));
    check_files(&plots, &out);
    assert_eq!(plots.scenario, "ballistic");
    assert!(plots.ground_track_end.is_none());
    let wind = plots
        .figure("wind_error")
        .unwrap_or_else(|| panic!("wind_error skipped: {:?}", plots.skip_reason("wind_error")));
    assert!(wind.caption.contains("predicted"), "{}", wind.caption);
    // Ballistic runs have no miss distance: no touchdown scatter.
    let reason = plots
        .skip_reason("touchdown_scatter")
        .expect("touchdown_scatter should be skipped");
    assert!(reason.contains("miss_distance_m"), "{reason}");
    // Every other channel is either drawn or skipped with a reason.
    for c in sil::series::CHANNELS {
        if c.starts_with("wind_error") {
            continue;
        }
        assert!(
            plots.figure(c).is_some() || plots.skip_reason(c).is_some(),
            "{c} neither drawn nor skipped"
        );
    }
}
