//! The thesis' 500-run Monte Carlo campaigns of §13.1.3 (wind estimation in drift and gust
//! wind), asserted on their aggregates. They take ≈ 18–20 min each on 2 cores, so they are
//! `#[ignore]`d in `make test`; run them with `make test-campaigns` (or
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

/// Fly `name` as a [`runs`]-run campaign (base seed 0, as the README's figures) in `dir` on
/// every core; returns (aggregate.json, curves.csv text).
fn campaign(name: &str, dir: &Path) -> (serde_json::Value, String) {
    let jobs = std::thread::available_parallelism().map_or(2, std::num::NonZero::get);
    let agg = system_tests::campaign(&builtin(name), 0, runs(), jobs, dir, true);
    (agg, std::fs::read_to_string(dir.join("curves.csv")).unwrap())
}

/// Share of the per-second samples where the mean error curve lies below the mean
/// predicted error 13.14.
fn share_below_prediction(curves: &str) -> f64 {
    let mut lines = curves.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    let (err, pred) = (col("wind_error_mps_mean"), col("wind_error_predicted_mps_mean"));
    let (mut below, mut n) = (0u32, 0u32);
    for line in lines {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
        if f[err].is_finite() && f[pred].is_finite() {
            n += 1;
            below += u32::from(f[err] < f[pred]);
        }
    }
    assert!(n > 5000, "{n} curve samples");
    f64::from(below) / f64::from(n)
}

/// §13.1.3: mean error 0.3–0.6 m/s and below the predicted error 13.14 (on average and
/// along the curve), largest error of any run < 2.5 m/s (thesis 1.6–1.8).
fn check_wind_campaign(name: &str) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let (agg, curves) = campaign(name, dir.path());
    let mean = stat(&agg, "wind_error_mean_mps", "mean");
    let predicted = stat(&agg, "wind_error_predicted_mean_mps", "mean");
    let largest = stat(&agg, "wind_error_max_mps", "max");
    let below = share_below_prediction(&curves);
    eprintln!("{name}: mean {mean:.3} m/s, predicted {predicted:.3} m/s, largest {largest:.2} m/s, curve below the prediction {:.1} % of the time", below * 100.0);
    assert!((0.3..=0.6).contains(&mean), "{name}: mean error {mean}");
    assert!(mean < predicted, "{name}: mean {mean} ≥ predicted {predicted}");
    assert!(
        below >= 0.95,
        "{name}: the mean curve is below the prediction {below} of the time"
    );
    assert!(largest < 2.5, "{name}: largest error {largest}");
    agg
}

#[test]
#[ignore = "500 runs, ≈ 20 min on 2 cores: make test-campaigns"]
fn wind_estimation_in_drift_wind_over_500_runs_matches_13_1_3_1() {
    let agg = check_wind_campaign("wind_estimation_drift");
    // The navigation filter is consistent over the campaign too.
    let inside = stat(&agg, "nav_nees_inside_95_fraction", "mean");
    assert!(inside >= 0.9, "NEES inside its 95 % band {inside}");
}

#[test]
#[ignore = "500 runs, ≈ 18 min on 2 cores: make test-campaigns"]
fn wind_estimation_in_gust_wind_over_500_runs_matches_13_1_3_2() {
    check_wind_campaign("wind_estimation_gust");
}
