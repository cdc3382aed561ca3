//! Thesis ch. 12–13 through the full SIL: payload attitude in gusts (§12.4–12.6), wind
//! estimation and its predicted error (§13.1.3), wind forward prediction (§13.1.4), the
//! density EKF (§13.2.2), and the consistency of the navigation filter over a campaign.
//!
//! The thesis' campaigns have 500 runs of a whole descent; these tests fly small
//! campaigns (a few to 50 whole descents) so that `make test` stays affordable;
//! `make test-campaigns` (tests/campaigns.rs) flies and asserts the full ones.

use std::path::Path;

use sil::series::{Channel, Series, TurnErrorRatios};
use system_tests::{builtin, fly, stat};

/// `aggregate.json` of a campaign of `runs` runs of `sc` (base seed 2026, 2 jobs) in `dir`.
fn campaign(sc: &sil::scenario::LoadedScenario, runs: u64, dir: &Path) -> serde_json::Value {
    system_tests::campaign(sc, 2026, runs, 2, dir, false)
}

/// Mean of one series channel over [t0, t1).
fn mean_over(series: &Series, channel: Channel, t0: f64, t1: f64) -> f64 {
    series
        .mean_over(channel, t0, t1)
        .unwrap_or_else(|| panic!("no samples in [{t0}, {t1})"))
}

#[test]
fn wind_estimate_in_drift_and_gust_wind_matches_13_1_3() {
    let dir = tempfile::tempdir().unwrap();
    for (name, runs) in [("wind_estimation_drift", 4), ("wind_estimation_gust", 4)] {
        let agg = campaign(&builtin(name), runs, &dir.path().join(name));
        // Thesis: the average error stays between 0.35 and 0.55 m/s and below the
        // predicted error 13.15 (the mean |e| is below the RMS that 13.14 predicts).
        let mean = stat(&agg, "wind_error_mean_mps", "mean");
        let predicted = stat(&agg, "wind_error_predicted_mean_mps", "mean");
        assert!((0.3..=0.6).contains(&mean), "{name}: mean wind error {mean} m/s");
        assert!(mean < predicted, "{name}: mean error {mean} ≥ predicted {predicted}");
        // Thesis: largest error 1.8 m/s (drift) and 1.6 m/s (gust) over 500 runs, early in
        // the descent where the airspeed is highest.
        let max = stat(&agg, "wind_error_max_mps", "max");
        assert!(max < 2.5, "{name}: largest wind error {max} m/s");
        assert!(max > 1.0, "{name}: a largest error of {max} m/s is implausibly small");
        assert_eq!(stat(&agg, "touched_down", "mean"), 1.0);
    }
}

/// Series of `sc` flown with each of `seeds`, one thread per seed at a time on two
/// threads, each flight in one thread (the same bytes as the threaded run).
fn fly_seeds(sc: &sil::scenario::LoadedScenario, seeds: &[u64]) -> Vec<Series> {
    let fly_inline = |seed: u64| {
        sil::run::run(
            sc,
            &sil::run::RunOptions {
                seed,
                single_thread: true,
                ..sil::run::RunOptions::default()
            },
        )
        .unwrap_or_else(|e| panic!("{e}"))
        .series
    };
    seeds
        .chunks(2)
        .flat_map(|pair| {
            std::thread::scope(|scope| {
                let handles: Vec<_> = pair.iter().map(|&seed| scope.spawn(move || fly_inline(seed))).collect();
                handles.into_iter().map(|h| h.join().unwrap()).collect::<Vec<_>>()
            })
        })
        .collect()
}

/// (real, predicted) error of `turning` during [t0, t1) and after its turn (2000–3000 s,
/// against `straight` at the same altitude: the turning flight is lower at any given time
/// after the turn), each relative to `straight` flown with the same seed and wind, and
/// averaged over `seeds` (the sensor noise moves one run's real error over a 200 s window
/// by a few per cent).
fn turn_error_ratios(
    straight: &sil::scenario::LoadedScenario,
    turning: &sil::scenario::LoadedScenario,
    (t0, t1): (f64, f64),
    seeds: &[u64],
) -> ((f64, f64), (f64, f64)) {
    let straight = fly_seeds(straight, seeds);
    let turning = fly_seeds(turning, seeds);
    let mut pairs = Vec::new();
    for (straight, turning) in straight.iter().zip(&turning) {
        // The same seed and wind: before the turn both flights are the same.
        let before = (
            mean_over(straight, Channel::WindErrorPredictedMps, 100.0, 490.0),
            mean_over(turning, Channel::WindErrorPredictedMps, 100.0, 490.0),
        );
        assert!((before.0 - before.1).abs() < 1e-9, "{before:?}");
        pairs.push(
            sil::series::turn_error_ratios(straight, turning, (t0, t1), (2000.0, 3000.0))
                .expect("samples in both windows"),
        );
    }
    let r = TurnErrorRatios::mean(&pairs).expect("at least one seed");
    ((r.during_real, r.during_predicted), (r.after_real, r.after_predicted))
}

/// [`turn_error_ratios`] of the 9-DOF turn (`wind_estimation_maneuver`, 500–700 s, six
/// seeds, flown to 3100 s) against the straight `wind_estimation_drift`.
fn maneuver_error_ratios(lever_arm_compensation: bool) -> ((f64, f64), (f64, f64)) {
    let with = |name: &str| {
        let mut sc = builtin(name);
        sc.scenario.fsw.wind_estimation.lever_arm_compensation = lever_arm_compensation;
        sc.scenario.stop.max_time_s = 3100.0;
        sc
    };
    turn_error_ratios(
        &with("wind_estimation_drift"),
        &with("wind_estimation_maneuver"),
        (500.0, 700.0),
        &[1, 2, 3, 4, 5, 6],
    )
}

#[test]
fn point_mass_maneuver_raises_both_errors_and_they_recover() {
    // The thesis' own set-up of §13.1.3.3: the point mass 3.9 with the 50° bank of 13.32
    // from 500 s to 1500 s, against the same point mass flying straight. In the bank it
    // descends faster at a higher airspeed (measured: V_a +13 %, γ_a −25° → −37°), so
    // the predicted error 13.14 rises, and the real error with it; both recover after
    // the turn (same altitude, same error).
    let turning = builtin("wind_estimation_maneuver_point_mass");
    assert_eq!(turning.scenario.plant.point_mass.bank_profile.len(), 2);
    let mut straight = turning.clone();
    straight.scenario.plant.point_mass.bank_profile.clear();
    let ((real, pred), (real_after, pred_after)) = turn_error_ratios(&straight, &turning, (500.0, 700.0), &[3]);
    assert!(pred > 1.04, "predicted error ratio at the start of the turn {pred}");
    assert!(real > 1.03, "real error ratio at the start of the turn {real}");
    assert!(
        (pred_after - 1.0).abs() < 0.02,
        "predicted error ratio after the turn {pred_after}"
    );
    assert!(
        (real_after - 1.0).abs() < 0.05,
        "real error ratio after the turn {real_after}"
    );
}

#[test]
fn nine_dof_maneuver_raises_both_errors_and_they_recover() {
    // The 9-DOF translation of 13.32: a banked turn just below the spiral dive (δa =
    // 0.07 m: bank 30°, V_a +8 %, γ_a −30° → −37° over 500–700 s). As for the thesis' point mass, 13.14
    // (which knows only V_a and γ_a) rises, the real error with it, and both recover.
    // Measured over these six seeds: 13.14 ×1.031, real ×1.015 (×1.022 with the lever
    // arm C → P left uncompensated, as the thesis' 13.22–13.24), after the turn 1.000 and
    // 1.000; over 100 runs (tests/campaigns.rs) the real error's rise is ×1.025.
    let ((real, pred), (real_after, pred_after)) = maneuver_error_ratios(true);
    assert!(pred > 1.02, "predicted error ratio at the start of the turn {pred}");
    assert!(real > 1.01, "real error ratio at the start of the turn {real}");
    assert!(
        (pred_after - 1.0).abs() < 0.02,
        "predicted error ratio after the turn {pred_after}"
    );
    assert!(
        (real_after - 1.0).abs() < 0.05,
        "real error ratio after the turn {real_after}"
    );
    // The thesis' estimator, without the lever-arm term: P moves about C in the turn
    // (|ω × r_CP| ≈ 0.05 rad/s · 1.3 m), so its real error rises more; 13.14 does not
    // depend on the term.
    let ((real_u, pred_u), (real_after_u, _)) = maneuver_error_ratios(false);
    assert!(real_u > real, "uncompensated {real_u} against compensated {real}");
    assert!(
        (real_after_u - 1.0).abs() < 0.05,
        "uncompensated: after the turn {real_after_u}"
    );
    assert!(
        (pred_u - pred).abs() < 1e-3,
        "the prediction does not depend on it: {pred_u} {pred}"
    );
}

#[test]
fn forward_prediction_after_the_first_update_is_within_25_percent() {
    let out = fly(&builtin("wind_prediction"), 5, None);
    let pct = out
        .summary
        .wind_prediction_error_max_pct
        .expect("the profile was fitted");
    assert!(pct <= 25.0, "largest forward-prediction error {pct} %");
    // No prediction before the first update time (300 s), one after it.
    let before = mean_over(&out.series, Channel::AltitudeM, 0.0, 1.0);
    assert!(before > 39_000.0);
    assert!(out
        .series
        .rows
        .iter()
        .filter(|r| r.time_s < 300.0)
        .all(|r| r.get(Channel::WindPredictionErrorPct).is_nan()));
    assert!(out
        .series
        .rows
        .iter()
        .filter(|r| r.time_s > 301.0 && r.time_s < 6000.0)
        .all(|r| r.get(Channel::WindPredictionErrorPct).is_finite()));
}

#[test]
fn forward_prediction_over_the_thesis_box_of_profiles_is_within_25_percent() {
    // §13.1.4 averages over a grid of (a1, a2, a3); here 12 runs each draw one profile from
    // the same box (the scenario's dispersions). Every run, not only the mean, stays
    // within the bar after the first update.
    let dir = tempfile::tempdir().unwrap();
    let agg = campaign(&builtin("wind_prediction_dispersed"), 12, dir.path());
    let worst = stat(&agg, "wind_prediction_error_max_pct", "max");
    assert!(worst <= 25.0, "largest forward-prediction error of any run {worst} %");
    // The profiles did differ: the runs' records carry the drawn coefficients.
    let mut a2 = Vec::new();
    for k in 0..12 {
        let text = std::fs::read_to_string(dir.path().join(format!("runs/run_{k:05}.json"))).unwrap();
        let r: serde_json::Value = serde_json::from_str(&text).unwrap();
        let drawn = r["dispersed"].as_array().expect("dispersed values");
        let v = drawn.iter().find(|d| d["key"] == "plant.drift_wind.a2_km").unwrap()["value"]
            .as_f64()
            .unwrap();
        assert!((20.0..=38.0).contains(&v));
        a2.push(v);
    }
    let spread = a2.iter().cloned().fold(f64::MIN, f64::max) - a2.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 6.0, "a2 spread {spread} km");
}

#[test]
fn density_ekf_meets_13_2_2() {
    let s = fly(&builtin("density_estimation"), 5, None).summary;
    let early = s.density_error_early_pct.unwrap();
    let last = s.density_error_final_pct.unwrap();
    assert!(early <= 25.0, "density error over 100–1000 s {early} %");
    assert!(last <= 10.0, "density error over the last 1000 s {last} %");
}

#[test]
fn navigation_filter_is_consistent_over_a_50_run_campaign() {
    // 50 whole descents of the noisy-sensor S maneuver: the release transient, the straight
    // glide, both 180° turns (300 s and 2000 s) and the flight to the ground.
    let dir = tempfile::tempdir().unwrap();
    let agg = campaign(&builtin("s_maneuver_nav"), 50, dir.path());
    let inside = stat(&agg, "nav_nees_inside_95_fraction", "mean");
    let worst = stat(&agg, "nav_nees_inside_95_fraction", "min");
    assert!(
        inside >= 0.9,
        "mean share of NEES samples inside the 95 % bounds {inside}"
    );
    assert!(worst >= 0.8, "worst run {worst}");
    let nees = stat(&agg, "nav_nees_mean", "mean");
    assert!((4.0..=8.0).contains(&nees), "mean NEES {nees} (6 states)");
}

#[test]
fn payload_attitude_in_gusts_follows_chapter_12() {
    let fly_s = |name: &str| fly(&builtin(name), 1, None).summary;
    let none = fly_s("gust_uncontrolled");
    let wheels = fly_s("gust_reaction_wheels");
    let ideal = fly_s("gust_attitude");
    let deg = |mrad: f64| mrad * 1e-3_f64.to_degrees();
    // §12.4, no control: pointing excursions of the order of 10° (issue: 3–25°), with
    // the thesis' B3 as printed (payload gravity moment M_gB of 9.51/12.57, which the
    // ch. 12 scenarios turn on; docs/payload-attitude.md): 12–15° for seeds 0 and 1.
    // Payload swing rates of tens of °/s: the swing mode (≈ 4.4 rad/s with M_gB, damping
    // ratio ≈ 0.02) is excited by the vertical gusts.
    let alpha = none.camera_alpha_x_max_mrad.max(none.camera_alpha_y_max_mrad);
    assert!(
        (3.0..=25.0).contains(&deg(alpha)),
        "uncontrolled pointing {} deg",
        deg(alpha)
    );
    assert!(none.control_torque_max_nm == 0.0);
    let rate = deg(none.payload_rate_max_mradps);
    assert!((5.0..=45.0).contains(&rate), "uncontrolled payload rate {rate} deg/s");
    // §12.5, reaction wheels: the milliradian requirement is not met, worse than without
    // control (the thesis' negative result), torque at the wheels' 0.4 N·m.
    let alpha_rw = wheels.camera_alpha_x_max_mrad.max(wheels.camera_alpha_y_max_mrad);
    assert!(alpha_rw > 100.0 * 2.5, "reaction-wheel pointing {alpha_rw} mrad");
    assert!((wheels.control_torque_max_nm - 0.4).abs() < 1e-6);
    // §12.6, ideal torque after the first 20 s, the law in the 200 Hz attitude loop:
    // |α| ≤ 2.5 mrad (thesis 2.27), payload rate ≤ 3 mrad/s on every plant step (thesis
    // 2.62; the summary holds the peak between its 10 Hz truth records), peak torque
    // ≤ 36 N·m (thesis 30).
    assert!(
        ideal.camera_alpha_x_max_mrad <= 2.5,
        "{}",
        ideal.camera_alpha_x_max_mrad
    );
    assert!(
        ideal.camera_alpha_y_max_mrad <= 2.5,
        "{}",
        ideal.camera_alpha_y_max_mrad
    );
    assert!(ideal.control_torque_max_nm <= 36.0, "{}", ideal.control_torque_max_nm);
    assert!(ideal.control_torque_max_nm > 10.0, "{}", ideal.control_torque_max_nm);
    assert!(
        ideal.payload_rate_max_mradps <= 3.0,
        "{}",
        ideal.payload_rate_max_mradps
    );
}
