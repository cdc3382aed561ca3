//! Navigating to the site without satellites (issue 21): the biased fix alone, and the
//! payload camera with the fix-bias filter (docs/camera.md). Whole descents of
//! `landing_site_biased_fix` and `landing_site_camera`, seeds 0–5, and a 20-run
//! `landing_site_dispersed_camera` campaign (the 200-run ones are in `tests/campaigns.rs`,
//! `make test-campaigns`).

use system_tests::{builtin, fly_seeds, miss};

/// The camera off, the fix's bias decides the miss: each seed lands within half the bias of
/// "the bias away" (the guidance error of `landing_site` adds to it: seeds 0–5 miss by
/// 8–300 m on the ideal fix), and the misses are 3× and more those of the ideal fix.
#[test]
fn with_the_camera_off_the_fix_bias_decides_the_miss() {
    let runs = fly_seeds("landing_site_biased_fix", &[0, 1, 2, 3, 4, 5]);
    let (mut misses, mut biases) = (0.0, 0.0);
    for s in &runs {
        let (m, b) = (miss(s), s.fix_bias_true_m);
        println!("seed {}: miss {m:.0} m, fix bias {b:.0} m", s.seed);
        assert!(b > 100.0, "seed {}: bias {b}", s.seed);
        assert!((m - b).abs() < 0.5 * b, "seed {}: miss {m} against bias {b}", s.seed);
        assert_eq!(s.camera_frames, 0);
        assert_eq!(s.fix_bias_estimated_m, None);
        misses += m;
        biases += b;
    }
    // Seeds 0–5: misses 408, 145, 1035, 707, 599, 388 m against biases 407, 161, 907, 745,
    // 605, 378 m (ideal fix: 39, 8, 300, 124, 59, 35 m).
    assert!((misses / biases - 1.0).abs() < 0.2, "{misses} / {biases}");
}

/// The camera on: in every seed 0–5 the target is in the image ≥ 90 % of the final, the
/// estimated bias within 20 m of the true one when the final begins, every false detection
/// either rejected or listed with its innovation, the bias estimate consistent, and the
/// miss back to that of the ideal fix.
#[test]
fn landing_site_camera_seeds_0_to_5_keep_the_target_in_view_and_estimate_the_bias() {
    let runs = fly_seeds("landing_site_camera", &[0, 1, 2, 3, 4, 5]);
    let mut nees = 0.0;
    for s in &runs {
        let m = miss(s);
        let in_view = s.target_in_view_final_fraction.unwrap();
        let at_final = s.fix_bias_error_at_final_m.unwrap();
        println!(
            "seed {}: miss {m:.1} m, bias {:.0} m estimated {:.0} m, error {:.1} m at final and {:.1} m at the end, NEES {:.2}, in view {:.3} of the final, updates {} accepted {} rejected, false {} injected {} rejected {:?} accepted",
            s.seed,
            s.fix_bias_true_m,
            s.fix_bias_estimated_m.unwrap(),
            at_final,
            s.fix_bias_error_m.unwrap(),
            s.fix_bias_nees_mean.unwrap(),
            in_view,
            s.camera_updates_accepted,
            s.camera_updates_rejected,
            s.false_detections_injected,
            s.false_detections_rejected,
            s.false_detections_accepted,
        );
        assert_eq!(s.landing.retargeted, Some(false), "seed {}", s.seed);
        assert!(in_view >= 0.9, "seed {}: in view {in_view}", s.seed);
        assert!(at_final < 20.0, "seed {}: bias error {at_final} m at final", s.seed);
        assert!(s.fix_bias_error_m.unwrap() < 20.0, "seed {}", s.seed);
        // Every false detection delivered is accounted for: rejected, or accepted and
        // listed with a finite innovation inside the gate (13.8).
        let accepted = &s.false_detections_accepted;
        assert!(s.false_detections_injected > 50, "seed {}", s.seed);
        assert_eq!(
            s.false_detections_rejected + accepted.len() as u32,
            s.false_detections_injected,
            "seed {}",
            s.seed
        );
        assert!(accepted.len() <= 2, "seed {}: {accepted:?}", s.seed);
        for a in accepted {
            assert!(a.nis.is_finite() && a.nis <= 13.8, "{a:?}");
            assert!(a.innovation_px.iter().all(|v| v.is_finite()), "{a:?}");
        }
        assert!(s.camera_updates_accepted > 500, "seed {}", s.seed);
        // Within 100 m of the ideal fix's miss on the same seed (landing_site: 39, 8, 300,
        // 124, 59, 35 m; here 34, 39, 371, 89, 51, 40 m).
        let ideal = [39.0, 8.0, 300.0, 124.0, 59.0, 35.0][s.seed as usize];
        assert!((m - ideal).abs() < 100.0, "seed {}: miss {m} against {ideal}", s.seed);
        nees += s.fix_bias_nees_mean.unwrap();
    }
    // Two degrees of freedom: a consistent filter averages 2 (here 2.4–3.6 a seed).
    let nees = nees / runs.len() as f64;
    assert!((1.0..5.0).contains(&nees), "mean NEES {nees}");
}

/// 20 runs of `landing_site_dispersed_camera` (the draws of `landing_site_dispersed`, base
/// seed 0, plus the bias and the camera's detections): CEP50 within 1.5× and P95 within 2×
/// of the ideal fix's 20-run campaign (`sil monte-carlo --scenario landing_site_dispersed --runs 20`:
/// CEP50 136 m, P95 209 m on these draws), and no run far from its point.
#[test]
fn a_20_run_dispersed_camera_campaign_lands_as_on_the_ideal_fix() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = std::thread::available_parallelism().map_or(2, std::num::NonZero::get);
    let agg = system_tests::campaign(
        &builtin("landing_site_dispersed_camera"),
        0,
        20,
        jobs,
        dir.path(),
        false,
    );
    let get = |k: &str| agg[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", agg[k]));
    let (n, retargeted, within) = (get("runs_with_miss"), get("runs_retargeted"), get("runs_within_1km"));
    println!(
        "20 runs: {retargeted} retargeted, {within} within 1 km; CEP50 {:.0} m, CEP90 {:.0} m, P95 {:.0} m, max {:.0} m",
        get("miss_cep50_m"),
        get("miss_cep90_m"),
        get("miss_p95_m"),
        get("miss_max_m"),
    );
    assert_eq!(n, 20.0);
    assert!(within >= n - retargeted, "{within} within 1 km");
    assert!(get("miss_cep50_m") < 1.5 * 136.0);
    assert!(get("miss_p95_m") < 2.0 * 209.0);
}
