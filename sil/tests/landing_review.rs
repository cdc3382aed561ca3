//! The review half of guidance mode `landing_site`: the landing keys of the run summary
//! (the whole built-in flight, ≈ 20 s), the same keys from the log, the landing figure,
//! and a small campaign of a low release (its aggregate, merged shards, the touchdown
//! scatter). No landing-accuracy bounds: those belong to the law's own tests.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use sil::monte_carlo::{merge, run_campaign, CampaignOptions, Shard};
use sil::plot::{plot_campaign, plot_log};
use sil::review::summary_from_log;
use sil::scenario::{self, LoadedScenario, ScenarioOrigin};
use sil::summary::Summary;

/// The whole built-in `landing_site` flight, flown once, with its log.
fn flight() -> &'static (tempfile::TempDir, PathBuf, Summary) {
    static FLIGHT: OnceLock<(tempfile::TempDir, PathBuf, Summary)> = OnceLock::new();
    FLIGHT.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("landing_site.mcap");
        let sc = scenario::load("landing_site").unwrap();
        let out = common::fly(&sc, 0, &log);
        (dir, log, out.summary)
    })
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn landing_site_summary_keys_are_present_and_consistent() {
    let (_, _, s) = flight();
    let l = &s.landing;
    assert!(s.touched_down);
    let sc = scenario::load("landing_site").unwrap();
    let p = &sc.scenario.fsw.guidance.landing;
    // The target of the telemetry is the scenario's.
    assert_eq!(l.target_north_m, Some(f64::from(p.target_north_m)));
    assert_eq!(l.target_east_m, Some(f64::from(p.target_east_m)));
    let (mn, me) = (l.miss_north_m.unwrap(), l.miss_east_m.unwrap());
    assert_eq!(mn, s.touchdown_north_m.unwrap() - l.target_north_m.unwrap());
    assert_eq!(me, s.touchdown_east_m.unwrap() - l.target_east_m.unwrap());
    let d = l.miss_distance_m.unwrap();
    assert_eq!(d, mn.hypot(me));
    // The along/cross split is a rotation: it keeps the length.
    let (a, c) = (l.miss_along_track_m.unwrap(), l.miss_cross_track_m.unwrap());
    assert!(close(a.hypot(c), d, 1e-6 * d.max(1.0)), "{a} {c} {d}");
    // Not retargeted: the aim point is the target, the miss from it the miss.
    assert_eq!(l.retargeted, Some(false));
    assert_eq!(l.retarget_reason.as_deref(), Some("None"));
    assert_eq!((l.aim_north_m, l.aim_east_m), (l.target_north_m, l.target_east_m));
    assert_eq!(l.miss_from_aim_m, Some(d));
    // Every phase flown, in order, homing from the start, final before touchdown.
    let [h, e, f] = l.phase_start_times_s.unwrap();
    let (h, e, f) = (h.unwrap(), e.unwrap(), f.unwrap());
    assert!(h < 1.0, "{h}");
    assert!(h < e && e < f && f < s.descent_time_s.unwrap(), "{h} {e} {f}");
    let angle = l.final_approach_wind_angle_deg.unwrap();
    assert!((0.0..=180.0).contains(&angle), "{angle}");
    assert_eq!(l.touchdown_ground_speed_mps, s.touchdown_vh_mps);
    let pred = l.predicted_touchdown_error_at_1km_m.unwrap();
    assert!(pred.is_finite() && pred >= 0.0, "{pred}");
    // In the summary JSON as flat keys.
    let json = serde_json::to_value(s).unwrap();
    assert_eq!(json["miss_distance_m"], d);
    assert_eq!(json["retarget_reason"], "None");
    assert_eq!(json["phase_start_times_s"].as_array().unwrap().len(), 3);
}

#[test]
fn the_landing_keys_from_the_log_are_the_run_summary() {
    let (_, log, s) = flight();
    let from_log = summary_from_log(log).unwrap().summary;
    assert_eq!(from_log.landing, s.landing);
    let entries = from_log.log_entries();
    let get = |k: &str| entries.iter().find(|(key, _)| key == k).map(|(_, v)| v.clone());
    assert_eq!(get("retargeted").as_deref(), Some("false"));
    assert_eq!(get("retarget_reason").as_deref(), Some("\"None\""));
}

#[test]
fn the_landing_figure_is_drawn_for_a_landing_site_log() {
    let (dir, log, _) = flight();
    let out = dir.path().join("figures");
    let report = plot_log(log, &out).unwrap_or_else(|e| panic!("{e}"));
    let fig = report
        .figure("landing_ground_track")
        .unwrap_or_else(|| panic!("skipped: {:?}", report.skip_reason("landing_ground_track")));
    for f in &fig.files {
        let bytes = std::fs::read(f).unwrap();
        assert!(bytes.len() > 1000, "{}", f.display());
    }
    assert!(out.join("landing_ground_track.png").is_file());
    assert!(out.join("landing_ground_track.svg").is_file());
    assert!(fig.caption.contains("predicted touchdowns"), "{}", fig.caption);
    assert!(fig.caption.contains("miss"), "{}", fig.caption);
}

#[test]
fn a_flight_in_another_mode_has_null_landing_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::fly(&common::shortened("ballistic", 30.0), 0, &dir.path().join("b.mcap"));
    let json = serde_json::to_value(&out.summary).unwrap();
    for k in [
        "target_north_m",
        "target_east_m",
        "miss_distance_m",
        "miss_north_m",
        "miss_east_m",
        "miss_along_track_m",
        "miss_cross_track_m",
        "retargeted",
        "retarget_reason",
        "aim_north_m",
        "aim_east_m",
        "miss_from_aim_m",
        "phase_start_times_s",
        "final_approach_wind_angle_deg",
        "touchdown_ground_speed_mps",
        "predicted_touchdown_error_at_1km_m",
    ] {
        assert!(
            json.get(k).is_some_and(serde_json::Value::is_null),
            "{k}: {:?}",
            json.get(k)
        );
    }
}

/// `landing_site` released at 2500 m, 1.7 km from a target (≈ 680 s of flight, 2 s).
fn low_landing() -> LoadedScenario {
    let src = scenario::builtins()
        .iter()
        .find(|(n, _)| *n == "landing_site")
        .unwrap()
        .1;
    let mut out = src.to_owned();
    for (from, to) in [
        ("altitude_m = 40000.0", "altitude_m = 2500.0"),
        ("target_north_m = 20000.0", "target_north_m = 1500.0"),
        ("target_east_m = -15000.0", "target_east_m = -800.0"),
    ] {
        assert!(out.contains(from), "landing_site.toml no longer has `{from}`");
        out = out.replacen(from, to, 1);
    }
    scenario::parse(&out, ScenarioOrigin::File(PathBuf::from("landing_low.toml"))).unwrap()
}

fn campaign(sc: &LoadedScenario, out: &Path, shard: Shard) {
    let report = run_campaign(
        sc,
        &CampaignOptions {
            base_seed: 5,
            first_run: 0,
            runs: 4,
            shard,
            jobs: 2,
            out: out.to_path_buf(),
            progress: false,
            force: false,
            record_logs: false,
            worker_nice: 0,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(report.failed().is_empty());
}

#[test]
fn a_landing_campaign_aggregates_its_misses_and_merges_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let sc = low_landing();
    let all = dir.path().join("all");
    campaign(&sc, &all, Shard::ALL);
    let read = |p: PathBuf| std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let agg: serde_json::Value = serde_json::from_str(&read(all.join("aggregate.json"))).unwrap();
    // The figures from the run records, recomputed here.
    let mut misses: Vec<(f64, bool)> = (0..4)
        .map(|i| {
            let r: serde_json::Value = serde_json::from_str(&read(all.join(format!("runs/run_{i:05}.json")))).unwrap();
            let s = &r["summary"];
            (
                s["miss_distance_m"].as_f64().unwrap(),
                s["retargeted"].as_bool().unwrap(),
            )
        })
        .collect();
    misses.sort_by(|a, b| a.0.total_cmp(&b.0));
    let d: Vec<f64> = misses.iter().map(|m| m.0).collect();
    assert_eq!(agg["runs_with_miss"], 4);
    // The low release reaches its target: no run retargeted, the statistics are over all.
    assert!(misses.iter().all(|m| !m.1), "{misses:?}");
    assert!(agg["retargeted_miss_from_aim_max_m"].is_null());
    // Four values: the median halfway between the middle two, the 90th percentile at
    // rank 2.7, the 95th at 2.85.
    assert!(close(agg["miss_cep50_m"].as_f64().unwrap(), 0.5 * (d[1] + d[2]), 1e-9));
    assert!(close(
        agg["miss_cep90_m"].as_f64().unwrap(),
        d[2] + 0.7 * (d[3] - d[2]),
        1e-9
    ));
    assert!(close(
        agg["miss_p95_m"].as_f64().unwrap(),
        d[2] + 0.85 * (d[3] - d[2]),
        1e-9
    ));
    assert_eq!(agg["miss_max_m"].as_f64().unwrap(), d[3]);
    assert_eq!(
        agg["runs_within_1km"].as_u64().unwrap(),
        d.iter().filter(|&&x| x <= 1000.0).count() as u64
    );
    assert_eq!(
        agg["runs_retargeted"].as_u64().unwrap(),
        misses.iter().filter(|m| m.1).count() as u64
    );
    assert_eq!(agg["summary"]["miss_distance_m"]["count"], 4);

    // Two shards merged: the same aggregate, byte for byte.
    let (s0, s1, merged) = (dir.path().join("s0"), dir.path().join("s1"), dir.path().join("merged"));
    campaign(&sc, &s0, Shard { index: 0, count: 2 });
    campaign(&sc, &s1, Shard { index: 1, count: 2 });
    merge(&[s1, s0], &merged, false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(read(all.join("aggregate.json")), read(merged.join("aggregate.json")));

    // The touchdown scatter about the target, with the aggregate's circles.
    let figs = dir.path().join("figures");
    let plots = plot_campaign(&merged, &figs).unwrap_or_else(|e| panic!("{e}"));
    let fig = plots
        .figure("touchdown_scatter")
        .unwrap_or_else(|| panic!("skipped: {:?}", plots.skip_reason("touchdown_scatter")));
    let cep50 = format!("CEP50 {:.1} m", agg["miss_cep50_m"].as_f64().unwrap());
    let svg = read(figs.join("touchdown_scatter.svg"));
    assert!(svg.contains(&cep50), "no `{cep50}` in the figure");
    assert!(fig.caption.contains("4 of 4 runs"), "{}", fig.caption);
    assert!(figs.join("touchdown_scatter.png").is_file());
}
