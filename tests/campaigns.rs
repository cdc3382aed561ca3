//! The thesis' 500-run Monte Carlo campaigns of §13.1.3 (wind estimation in drift and gust
//! wind, and during the maneuver of §13.1.3.3), asserted on their aggregates and curves,
//! and the 9-DOF maneuver against its straight twin (100 runs each).
//! They take ≈ 18–20 min each on 2 cores (the maneuver's took 36 min beside other work),
//! so they are `#[ignore]`d in `make test`; run them with `make test-campaigns` (or
//! `cargo test --release -p system-tests --test campaigns -- --ignored --nocapture`).

use std::path::Path;

use system_tests::{builtin, stat};

/// Runs of each campaign: the thesis' 500, or `$SIL_CAMPAIGN_RUNS` (a quick look at the
/// machinery with fewer runs).
fn runs() -> u64 {
    std::env::var("SIL_CAMPAIGN_RUNS").ok().map_or(500, |v| {
        v.parse()
            .unwrap_or_else(|_| panic!("SIL_CAMPAIGN_RUNS={v}: give a number of runs"))
    })
}

/// Fly `name` as a [`runs`]-run campaign (base seed 0, as the figures of docs/validation.md) in `dir` on
/// every core; returns (aggregate.json, curves.csv text).
fn campaign(name: &str, dir: &Path) -> (serde_json::Value, String) {
    let jobs = std::thread::available_parallelism().map_or(2, std::num::NonZero::get);
    let agg = system_tests::campaign(&builtin(name), 0, runs(), jobs, dir, true);
    (agg, std::fs::read_to_string(dir.join("curves.csv")).unwrap())
}

/// Column `name` of curves.csv, as (time \[s\], value) rows.
fn curve(curves: &str, name: &str) -> Vec<(f64, f64)> {
    let mut lines = curves.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    let (t, c) = (col("time_s"), col(name));
    lines
        .map(|line| {
            let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
            (f[t], f[c])
        })
        .collect()
}

/// Mean of a curve over [t0, t1).
fn curve_mean(curve: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = curve
        .iter()
        .filter(|(t, v)| *t >= t0 && *t < t1 && v.is_finite())
        .map(|(_, v)| *v)
        .collect();
    assert!(!v.is_empty(), "no curve samples in [{t0}, {t1})");
    v.iter().sum::<f64>() / v.len() as f64
}

/// Share of the per-second samples where the mean error curve lies below the mean
/// predicted error 13.14.
fn share_below_prediction(curves: &str) -> f64 {
    let err = curve(curves, "wind_error_mps_mean");
    let pred = curve(curves, "wind_error_predicted_mps_mean");
    let (mut below, mut n) = (0u32, 0u32);
    for ((_, e), (_, p)) in err.iter().zip(&pred) {
        if e.is_finite() && p.is_finite() {
            n += 1;
            below += u32::from(e < p);
        }
    }
    assert!(n > 5000, "{n} curve samples");
    f64::from(below) / f64::from(n)
}

/// §13.1.3: mean error 0.3–0.6 m/s and below the predicted error 13.14 (on average and
/// along the curve), largest error of any run < 2.5 m/s (thesis 1.6–1.8).
fn check_wind_campaign(name: &str) -> (serde_json::Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let (agg, curves) = campaign(name, dir.path());
    assert_wind_campaign(name, &agg, &curves);
    (agg, curves)
}

/// The checks of [`check_wind_campaign`] on a campaign already flown.
fn assert_wind_campaign(name: &str, agg: &serde_json::Value, curves: &str) {
    let mean = stat(agg, "wind_error_mean_mps", "mean");
    let predicted = stat(agg, "wind_error_predicted_mean_mps", "mean");
    let largest = stat(agg, "wind_error_max_mps", "max");
    let below = share_below_prediction(curves);
    eprintln!("{name}: mean {mean:.3} m/s, predicted {predicted:.3} m/s, largest {largest:.2} m/s, curve below the prediction {:.1} % of the time", below * 100.0);
    assert!((0.3..=0.6).contains(&mean), "{name}: mean error {mean}");
    assert!(mean < predicted, "{name}: mean {mean} ≥ predicted {predicted}");
    assert!(
        below >= 0.95,
        "{name}: the mean curve is below the prediction {below} of the time"
    );
    assert!(largest < 2.5, "{name}: largest error {largest}");
}

#[test]
#[ignore = "500 runs, ≈ 20 min on 2 cores: make test-campaigns"]
fn wind_estimation_in_drift_wind_over_500_runs_matches_13_1_3_1() {
    let (agg, _) = check_wind_campaign("wind_estimation_drift");
    // The navigation filter is consistent over the campaign too.
    let inside = stat(&agg, "nav_nees_inside_95_fraction", "mean");
    assert!(inside >= 0.9, "NEES inside its 95 % band {inside}");
}

#[test]
#[ignore = "500 runs, ≈ 18 min on 2 cores: make test-campaigns"]
fn wind_estimation_in_gust_wind_over_500_runs_matches_13_1_3_2() {
    check_wind_campaign("wind_estimation_gust");
}

#[test]
#[ignore = "500 runs, ≈ 20 min on 2 cores: make test-campaigns"]
fn wind_estimation_during_the_maneuver_over_500_runs_rises_and_recovers_as_13_1_3_3() {
    // The thesis' set-up: the point mass 3.9 with the 50° bank of 13.32 from 500 s to
    // 1500 s (Fig. 13.9). The mean error curve and the mean predicted error 13.14 both
    // step up when the bank starts (the point mass speeds up and steepens) and back down
    // when it ends.
    let name = "wind_estimation_maneuver_point_mass";
    let dir = tempfile::tempdir().unwrap();
    let (agg, curves) = campaign(name, dir.path());
    for name in ["wind_error_mps_mean", "wind_error_predicted_mps_mean"] {
        let c = curve(&curves, name);
        let rise = curve_mean(&c, 505.0, 600.0) / curve_mean(&c, 400.0, 495.0);
        let recovery = curve_mean(&c, 1505.0, 1600.0) / curve_mean(&c, 1400.0, 1495.0);
        eprintln!("{name}: ×{rise:.3} when the bank starts, ×{recovery:.3} when it ends");
        assert!(rise > 1.03, "{name}: ×{rise} when the bank starts");
        assert!(recovery < 0.97, "{name}: ×{recovery} when the bank ends");
    }
    assert_wind_campaign(name, &agg, &curves);
}

#[test]
#[ignore = "2 × 100 runs to 3100 s, ≈ 6 min on 2 cores: make test-campaigns"]
fn nine_dof_maneuver_over_100_runs_rises_and_recovers_against_its_straight_twin() {
    // The 9-DOF translation of 13.32 (`wind_estimation_maneuver`: δa = 0.07 m, a 30°
    // banked turn) against `wind_estimation_drift`, the same flight without the
    // turn, with the same seeds. Its rise (measured over 100 runs: 13.14 ×1.031, real
    // ×1.025 over 500–700 s) is smaller than one run's noise on the real error, so it is
    // asserted on the mean curves. The flights end at 3100 s, after the last window.
    let mean_curves = |name: &str| {
        let mut sc = builtin(name);
        sc.scenario.stop.max_time_s = 3100.0;
        let dir = tempfile::tempdir().unwrap();
        let jobs = std::thread::available_parallelism().map_or(2, std::num::NonZero::get);
        let runs = runs().min(100);
        let aggregate = system_tests::campaign(&sc, 0, runs, jobs, dir.path(), true);
        assert_eq!(aggregate["runs_ok"], runs, "{name}: every run flies");
        let curves = std::fs::read_to_string(dir.path().join("curves.csv")).unwrap();
        let columns = [
            (sil::series::Channel::AltitudeM, "altitude_m_mean"),
            (sil::series::Channel::WindErrorMps, "wind_error_mps_mean"),
            (
                sil::series::Channel::WindErrorPredictedMps,
                "wind_error_predicted_mps_mean",
            ),
        ]
        .map(|(channel, column)| (channel, curve(&curves, column)));
        let rows = (0..columns[0].1.len())
            .map(|k| {
                let mut row = sil::series::SeriesRow::empty(columns[0].1[k].0);
                for (channel, c) in &columns {
                    row.set(*channel, c[k].1);
                }
                row
            })
            .collect();
        sil::series::Series { rows }
    };
    let straight = mean_curves("wind_estimation_drift");
    let turning = mean_curves("wind_estimation_maneuver");
    let r = sil::series::turn_error_ratios(&straight, &turning, (500.0, 700.0), (2000.0, 3000.0)).unwrap();
    eprintln!("{r:?}");
    assert!(r.during_predicted > 1.025, "{r:?}");
    assert!(r.during_real > 1.015, "{r:?}");
    assert!((r.after_predicted - 1.0).abs() < 0.01, "{r:?}");
    assert!((r.after_real - 1.0).abs() < 0.02, "{r:?}");
}

/// Issue 20: 200 runs of `landing_site_dispersed`. The bounds are what the law holds today,
/// with little room (session 18: 109 runs retargeted, at most 14 m from their chosen points;
/// the 91 others all within 1 km, CEP50 ≈ 76 m, CEP90 ≈ 224 m, P95 ≈ 286 m, max 345 m); the
/// P95 ≤ 300 m is the issue's, its CEP50 ≤ 75 m is open (docs/landing.md: the gusts of the
/// last 270 s; without them the law's CEP50 is 27 m).
#[test]
#[ignore = "200 whole descents, ≈ 12 min on 2 cores: make test-campaigns"]
fn landing_site_dispersed_over_200_runs_lands_within_1_km_or_retargets() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = std::thread::available_parallelism().map_or(2, std::num::NonZero::get);
    let agg = system_tests::campaign(&builtin("landing_site_dispersed"), 0, 200, jobs, dir.path(), true);
    let get = |k: &str| agg[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", agg[k]));
    eprintln!(
        "CEP50 {:.0} m, CEP90 {:.0} m, P95 {:.0} m, max {:.0} m (not retargeted); {} retargeted, at most {:.0} m from their points; {} within 1 km",
        get("miss_cep50_m"),
        get("miss_cep90_m"),
        get("miss_p95_m"),
        get("miss_max_m"),
        get("runs_retargeted"),
        agg["retargeted_miss_from_aim_max_m"].as_f64().unwrap_or(f64::NAN),
        get("runs_within_1km"),
    );
    assert_eq!(get("runs_with_miss"), 200.0);
    // Every run within 1 km of the target or retargeted (its reason in telemetry).
    assert!(get("runs_within_1km") + get("runs_retargeted") >= 200.0);
    assert!(get("miss_max_m") < 1000.0);
    assert!(get("retargeted_miss_from_aim_max_m") < 200.0);
    assert!(get("miss_max_m") < 400.0);
    assert!(get("miss_cep50_m") < 80.0);
    assert!(get("miss_cep90_m") < 250.0);
    assert!(get("miss_p95_m") <= 300.0);
}

/// 200 runs of the landing campaign `name` (base seed 0, every core), its aggregate
/// printed under `label`: a getter of the aggregate's numbers.
fn landing_campaign(name: &str, label: &str) -> impl Fn(&str) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let jobs = std::thread::available_parallelism().map_or(2, std::num::NonZero::get);
    let agg = system_tests::campaign(&builtin(name), 0, 200, jobs, dir.path(), true);
    let get = move |k: &str| agg[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", agg[k]));
    eprintln!(
        "{label}: CEP50 {:.0} m, CEP90 {:.0} m, P95 {:.0} m, max {:.0} m; {} retargeted, {} within 1 km",
        get("miss_cep50_m"),
        get("miss_cep90_m"),
        get("miss_p95_m"),
        get("miss_max_m"),
        get("runs_retargeted"),
        get("runs_within_1km"),
    );
    get
}

/// Issue 21: 200 runs of `landing_site_dispersed_biased_fix` (the draws of
/// `landing_site_dispersed` plus a 300 m 1-σ fix bias per axis, camera off): the fix bias
/// decides the miss. The radial bias of two 300 m axes has a median of 300·√(2 ln 2) =
/// 353 m; the campaign's CEP50 is of that order (session 20: 376 m, CEP90 707 m, P95
/// 828 m), where the ideal fix's is 76 m.
#[test]
#[ignore = "200 whole descents, ≈ 10 min on 2 cores: make test-campaigns"]
fn with_a_biased_fix_and_no_camera_the_dispersed_cep50_is_the_bias() {
    let get = landing_campaign("landing_site_dispersed_biased_fix", "biased fix");
    assert_eq!(get("runs_with_miss"), 200.0);
    let median_bias_m = 300.0 * (2.0 * std::f64::consts::LN_2).sqrt();
    let ratio = get("miss_cep50_m") / median_bias_m;
    assert!((0.7..1.4).contains(&ratio), "CEP50 / median bias = {ratio}");
    // Far from the ideal fix's 76 m.
    assert!(get("miss_cep50_m") > 3.0 * 76.0);
}

/// Issue 21: 200 runs of `landing_site_dispersed_camera` (the same draws, the biased fix
/// and the payload camera fused by the fix-bias filter): CEP50 within 1.5× and P95 within
/// 2× of the ideal fix's campaign (session 18: CEP50 76 m, P95 286 m; session 20 with the
/// camera: CEP50 105 m, CEP90 302 m, P95 326 m, max 788 m). Runs retargeted away from an
/// unreachable target never see it and keep their bias (up to 781 m from their points).
#[test]
#[ignore = "200 whole descents, ≈ 7 min on 2 cores: make test-campaigns"]
fn with_the_camera_the_dispersed_campaign_lands_as_on_the_ideal_fix() {
    let get = landing_campaign("landing_site_dispersed_camera", "camera");
    assert_eq!(get("runs_with_miss"), 200.0);
    assert!(get("runs_within_1km") + get("runs_retargeted") >= 200.0);
    assert!(get("miss_cep50_m") < 1.5 * 76.0);
    assert!(get("miss_p95_m") < 2.0 * 286.0);
    assert!(get("miss_max_m") < 1000.0);
}
