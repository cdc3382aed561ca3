//! The wind predictor: thesis values, the bounded fit job against the fit in one go, the
//! history's compaction, update scheduling.
#![allow(clippy::unwrap_used)]

use super::*;

#[test]
fn profile_13_33_reads_thesis_values() {
    // a1 = 25, a2 = 38 km, a3 = 11 km: half speed at 38 km, 0.766 m/s at the surface.
    assert!((logistic_wind_mps(25.0, 38.0, 11.0, 38_000.0) - 12.5).abs() < 1e-5);
    assert!((logistic_wind_mps(25.0, 38.0, 11.0, 0.0) - 0.765_6).abs() < 1e-3);
    assert!(logistic_wind_mps(25.0, 38.0, 11.0, 40_000.0) > 12.5);
    assert!(logistic_wind_mps(25.0, 38.0, 0.0, 0.0).is_nan());
}

#[test]
fn defaults_are_thesis_values_and_validate() {
    let p = WindPredictorParams::default();
    assert!(p.validate().is_ok());
    assert_eq!(
        p.update_times_s.as_slice(),
        &[300.0, 650.0, 1100.0, 1650.0, 2200.0, 3000.0]
    );
    assert_eq!(p.lower(), [15.0, 20.0, 1.0]);
    assert_eq!(p.upper(), [35.0, 38.0, 11.0]);
    let bad = WindPredictorParams {
        a3_min_km: 0.0,
        ..p.clone()
    };
    assert_eq!(bad.validate().map_err(|e| e.key), Err("fsw.wind_prediction.a3_min_km"));
    let bad = WindPredictorParams {
        a1_max_mps: 10.0,
        ..p.clone()
    };
    assert_eq!(bad.validate().map_err(|e| e.key), Err("fsw.wind_prediction.a1_max_mps"));
    let mut bad = p;
    bad.update_times_s.clear();
    let _ = bad.update_times_s.push(10.0);
    let _ = bad.update_times_s.push(10.0);
    assert_eq!(
        bad.validate().map_err(|e| e.key),
        Err("fsw.wind_prediction.update_times_s")
    );
}

#[test]
fn cholesky_solves_spd_and_refuses_singular() {
    let a = [[4.0, 2.0, 0.4], [2.0, 5.0, 1.0], [0.4, 1.0, 3.0]];
    let x = [1.0f32, -2.0, 0.5];
    let b = [
        a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2],
        a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2],
        a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2],
    ];
    let s = solve_spd3(&a, &b).unwrap();
    for i in 0..3 {
        assert!((s[i] - x[i]).abs() < 1e-5);
    }
    assert!(solve_spd3(&[[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]], &b).is_none());
}

#[test]
fn history_compacts_instead_of_overflowing() {
    let mut w = WindPredictor::new(&WindPredictorParams::default()).unwrap();
    for k in 0..80_000u32 {
        let t = k as f32 * 0.1;
        assert!(w.push(40_000.0 - t, t, [1.0, 2.0]));
    }
    assert!(w.samples_stored() <= HISTORY_CAPACITY);
    assert!(w.samples_stored() > HISTORY_CAPACITY / 2);
    // 8000 s of 5 s bins = 1600 bins > 256 → bin length 5·2³ = 40 s.
    assert_eq!(w.bin_length_s(), 40.0);
    assert!(!w.push(1.0, 7000.0, [0.0, 0.0]), "time going backwards");
    assert!(!w.push(f32::NAN, 9000.0, [0.0, 0.0]));
    assert_eq!(w.rejected_count(), 2);
}

// ---- The fit spread over ticks (FitJob, step_fit) against the fit in one go ----

extern crate std;
use std::vec::Vec as StdVec;

/// Cost Σr², JᵀJ and Jᵀr of 13.33 at p = (a1, a2, a3), r = y − w(h).
fn normal_equations(p: &[f32; 3], h_km: &[f32], y: &[f32]) -> (f32, [[f32; 3]; 3], [f32; 3]) {
    let mut cost = 0.0;
    let mut jtj = [[0.0f32; 3]; 3];
    let mut jtr = [0.0f32; 3];
    let [a1, a2, a3] = *p;
    for (&h, &yi) in h_km.iter().zip(y) {
        let u = (a2 - h) / a3;
        let s = sigmoid(u);
        let ds = s * (1.0 - s);
        let r = yi - a1 * s;
        // ∂w/∂a1 = s, ∂w/∂a2 = −a1 s(1−s)/a3, ∂w/∂a3 = a1 s(1−s) u / a3.
        let j = [s, -a1 * ds / a3, a1 * ds * u / a3];
        cost += r * r;
        for i in 0..3 {
            jtr[i] += j[i] * r;
            for k in 0..3 {
                jtj[i][k] += j[i] * j[k];
            }
        }
    }
    (cost, jtj, jtr)
}

fn cost_of(p: &[f32; 3], h_km: &[f32], y: &[f32]) -> f32 {
    h_km.iter()
        .zip(y)
        .map(|(&h, &yi)| {
            let r = yi - p[0] * sigmoid((p[1] - h) / p[2]);
            r * r
        })
        .sum()
}

/// The fit in one go, straight-line code as it was before the resumable job (git
/// 7645019): the reference the job must reproduce bit for bit.
///
/// Bounded least-squares fit of 13.33 to (h_km, y): grid start, then projected LM.
/// Returns (a1, a2, a3), cost, iterations. Bounds must be valid (lo ≤ hi, a3 lo > 0).
fn fit_logistic(h_km: &[f32], y: &[f32], lo: &[f32; 3], hi: &[f32; 3], max_iter: u32) -> Option<([f32; 3], f32, u32)> {
    // Start: grid over (a2, a3), a1 = clamp(Σ y s / Σ s²).
    let mut best: Option<([f32; 3], f32)> = None;
    let step = |i: usize, k: usize| lo[k] + (hi[k] - lo[k]) * i as f32 / (GRID_POINTS - 1) as f32;
    for i2 in 0..GRID_POINTS {
        for i3 in 0..GRID_POINTS {
            let (a2, a3) = (step(i2, 1), step(i3, 2));
            let (mut sys, mut sss) = (0.0f32, 0.0f32);
            for (&h, &yi) in h_km.iter().zip(y) {
                let s = sigmoid((a2 - h) / a3);
                sys += yi * s;
                sss += s * s;
            }
            let a1 = if sss > 1e-12 { sys / sss } else { 0.5 * (lo[0] + hi[0]) };
            let p = clamp3([a1, a2, a3], lo, hi);
            let c = cost_of(&p, h_km, y);
            if c.is_finite() && best.is_none_or(|(_, bc)| c < bc) {
                best = Some((p, c));
            }
        }
    }
    let (mut p, _) = best?;
    let (mut cost, mut jtj, mut jtr) = normal_equations(&p, h_km, y);
    let mut lambda = 1e-3f32;
    let mut iterations = 0;
    for _ in 0..max_iter {
        iterations += 1;
        // Freeze parameters held at a bound by the gradient (descent direction is +Jᵀr).
        let mut a = [[0.0f32; 3]; 3];
        let mut b = [0.0f32; 3];
        for i in 0..3 {
            let frozen = (p[i] >= hi[i] && jtr[i] > 0.0) || (p[i] <= lo[i] && jtr[i] < 0.0) || hi[i] <= lo[i];
            if frozen {
                a[i][i] = 1.0;
                continue;
            }
            b[i] = jtr[i];
            for k in 0..3 {
                let frozen_k = (p[k] >= hi[k] && jtr[k] > 0.0) || (p[k] <= lo[k] && jtr[k] < 0.0) || hi[k] <= lo[k];
                if !frozen_k {
                    a[i][k] = jtj[i][k];
                }
            }
            a[i][i] += lambda * jtj[i][i].max(1e-9);
        }
        if b.iter().all(|v| *v == 0.0) {
            break;
        }
        let Some(delta) = solve_spd3(&a, &b) else {
            lambda *= 10.0;
            if lambda > 1e8 {
                break;
            }
            continue;
        };
        let p_new = clamp3([p[0] + delta[0], p[1] + delta[1], p[2] + delta[2]], lo, hi);
        let c_new = cost_of(&p_new, h_km, y);
        if c_new.is_finite() && c_new < cost {
            let small_step = (0..3).all(|i| (p_new[i] - p[i]).abs() <= 1e-6 * (1.0 + p[i].abs()));
            let small_gain = cost - c_new <= 1e-7 * cost;
            p = p_new;
            (cost, jtj, jtr) = normal_equations(&p, h_km, y);
            lambda = (lambda * 0.3).max(1e-9);
            if small_step || small_gain {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e8 {
                break;
            }
        }
    }
    Some((p, cost, iterations))
}

/// Deterministic noise in [−0.5, 0.5) (Knuth's multiplicative hash).
fn noise(k: u32) -> f32 {
    (k.wrapping_mul(2_654_435_761) >> 8) as f32 / (1u32 << 24) as f32 - 0.5
}

/// Along-wind data of the profile (a1, a2, a3) at `n` altitudes from 40 km down to
/// `h_end_km`, plus noise of peak-to-peak `noise_mps`, into a job.
fn job_with(profile: (f32, f32, f32), n: usize, h_end_km: f32, noise_mps: f32) -> FitJob {
    let mut job = FitJob::new();
    for i in 0..n {
        let h_km = 40.0 - (40.0 - h_end_km) * i as f32 / (n - 1) as f32;
        job.h_km[i] = h_km;
        job.y_mps[i] = logistic_wind_mps(profile.0, profile.1, profile.2, h_km * 1e3) + noise_mps * noise(i as u32);
    }
    job.n = n;
    job
}

#[test]
fn fit_job_reproduces_the_fit_in_one_go_bit_for_bit_whatever_the_budget() {
    let thesis = WindPredictorParams::default();
    let wide = WindPredictorParams {
        a1_min_mps: 5.0,
        a1_max_mps: 60.0,
        a2_max_km: 60.0,
        a3_max_km: 30.0,
        ..WindPredictorParams::default()
    };
    let cases = [
        // (profile, samples, lowest altitude, noise, bounds)
        ((25.0, 38.0, 11.0), FIT_CAPACITY, 18.7, 0.6, &thesis),
        ((25.0, 38.0, 11.0), 61, 37.25, 0.3, &thesis),
        ((20.0, 30.0, 5.0), 200, 20.0, 0.4, &thesis),
        ((45.0, 30.0, 6.0), 150, 25.0, 1.0, &thesis), // a1 outside: on its bound
        ((15.0, 20.0, 1.0), 120, 30.0, 0.2, &thesis), // nearly calm data
        ((25.0, 38.0, 11.0), 8, 39.0, 0.1, &thesis),
        ((25.0, 38.0, 11.0), 230, 22.0, 0.5, &wide),
    ];
    let budgets = [1, SOLVE_WORK, 5, 97, 256, FIT_EVALUATIONS_PER_STEP, u32::MAX];
    for (case, &(profile, n, h_end, noise_mps, params)) in cases.iter().enumerate() {
        let (lo, hi) = (params.lower(), params.upper());
        let mut job = job_with(profile, n, h_end, noise_mps);
        let (p, cost, iterations) =
            fit_logistic(&job.h_km[..n], &job.y_mps[..n], &lo, &hi, params.max_iterations).unwrap();
        for budget in budgets {
            job.start(n, lo, hi, params.max_iterations);
            let (mut calls, mut work) = (0u32, 0u64);
            while job.is_running() {
                let w = job.advance(budget);
                assert!(w <= budget.max(SOLVE_WORK), "case {case}: {w} units > budget {budget}");
                assert!(w > 0, "case {case}: no progress");
                work += u64::from(w);
                calls += 1;
            }
            let Stage::Done(Some(sol)) = job.stage else {
                unreachable!("case {case}: {:?}", job.stage)
            };
            assert_eq!(
                sol.p.map(f32::to_bits),
                p.map(f32::to_bits),
                "case {case} budget {budget}"
            );
            assert_eq!(sol.cost.to_bits(), cost.to_bits(), "case {case} budget {budget}");
            assert_eq!(sol.iterations, iterations, "case {case} budget {budget}");
            // The work: n·(2·12² + 1) for the grid and the start, then ≤ 2n + 4 per
            // iteration (one more solve when the iteration limit ends the fit).
            let n64 = n as u64;
            let most = n64 * 289 + (u64::from(iterations) + 1) * (2 * n64 + u64::from(SOLVE_WORK));
            assert!(work >= n64 * 289 && work <= most, "case {case}: work {work}");
            if budget == FIT_EVALUATIONS_PER_STEP {
                std::println!("case {case}: n {n}, {iterations} iterations, {work} units, {calls} calls of {budget}");
            }
        }
    }
    // No grid point with a finite cost (non-finite data): no solution, whatever the split.
    let mut job = job_with((25.0, 38.0, 11.0), 40, 30.0, 0.0);
    job.y_mps[3] = f32::NAN;
    let (lo, hi) = (thesis.lower(), thesis.upper());
    assert_eq!(fit_logistic(&job.h_km[..40], &job.y_mps[..40], &lo, &hi, 50), None);
    job.start(40, lo, hi, 50);
    while job.is_running() {
        assert!(job.advance(50) <= 50);
    }
    assert_eq!(job.stage, Stage::Done(None));
}

/// A descent at 5 m/s from 40 km in the profile 13.34 towards East with noise: one
/// sample per 10 Hz fix, `on_tick` at every 100 Hz tick (after that tick's push).
fn descend(ticks: u32, mut on_tick: impl FnMut(u32, f32, &mut [&mut WindPredictor]), preds: &mut [&mut WindPredictor]) {
    for k in 0..ticks {
        let t = k as f32 * 0.01;
        if k % 10 == 0 {
            let h_m = 40_000.0 - 5.0 * t;
            let w = logistic_wind_mps(25.0, 38.0, 11.0, h_m);
            let wind = [0.3 * noise(k), w + noise(k + 1)];
            for p in preds.iter_mut() {
                assert!(p.push(h_m, t, wind));
            }
        }
        on_tick(k, t, preds);
    }
}

#[test]
fn step_fit_publishes_the_blocking_fit_with_bounded_work_per_tick() {
    let params = WindPredictorParams::default();
    let mut blocking = WindPredictor::new(&params).unwrap();
    let mut stepped = WindPredictor::new(&params).unwrap();
    let mut fits_blocking: StdVec<(u32, LogisticFit)> = StdVec::new();
    let mut fits_stepped: StdVec<(u32, LogisticFit)> = StdVec::new();
    let mut max_work = 0;
    let mut busy_ticks = 0u32;
    // 1200 s: the updates at 300, 650 and 1100 s.
    descend(
        120_001,
        |k, t, preds| {
            let [b, s] = preds else { unreachable!() };
            if b.update(t) {
                fits_blocking.push((k, b.fit().unwrap()));
            }
            let before = s.fit();
            let accepted = s.step_fit(t);
            assert!(
                s.last_step_work() <= FIT_EVALUATIONS_PER_STEP,
                "t {t}: {}",
                s.last_step_work()
            );
            max_work = max_work.max(s.last_step_work());
            busy_ticks += u32::from(s.last_step_work() > 0);
            if accepted {
                fits_stepped.push((k, s.fit().unwrap()));
            } else {
                assert_eq!(s.fit(), before, "t {t}: nothing published before the job is done");
            }
        },
        &mut [&mut blocking, &mut stepped],
    );
    assert_eq!(fits_blocking.len(), 3);
    assert_eq!(fits_stepped.len(), 3);
    for ((kb, fb), (ks, fs)) in fits_blocking.iter().zip(&fits_stepped) {
        std::println!(
            "update at tick {kb}: n {} it {}, published {} ticks later: a1 {} a2 {} a3 {}",
            fb.samples_used,
            fb.iterations,
            ks - kb,
            fs.a1_mps,
            fs.a2_km,
            fs.a3_km
        );
        // Bit for bit the same fit; only the publication time differs.
        assert_eq!(
            LogisticFit {
                completed_time_s: fb.completed_time_s,
                ..*fs
            },
            *fb
        );
        assert_eq!(fb.fit_time_s, fb.completed_time_s);
        assert_eq!(fs.completed_time_s, *ks as f32 * 0.01);
        // Published within the documented ≤ 196 ticks (n ≤ 257, 50 iterations).
        assert!(ks > kb && ks - kb < 196, "{kb} → {ks}");
    }
    assert_eq!(max_work, FIT_EVALUATIONS_PER_STEP, "the budget is used");
    assert!(busy_ticks <= 3 * 196, "{busy_ticks} ticks with fit work");
    assert!(!stepped.fit_in_progress());
    assert_eq!(stepped.updates_done(), 3);
    assert_eq!(stepped.failed_fits(), 0);
}

#[test]
fn a_full_history_fit_takes_at_most_196_ticks() {
    let params = WindPredictorParams::default();
    let mut pred = WindPredictor::new(&params).unwrap();
    // 256 closed 5 s bins and an open one: 257 samples, the most a fit takes.
    for k in 0..=12_815u32 {
        let t = k as f32 * 0.1;
        let h_m = 40_000.0 - 12.0 * t;
        let w = logistic_wind_mps(25.0, 38.0, 11.0, h_m) + noise(k);
        assert!(pred.push(h_m, t, [0.0, w]));
    }
    assert_eq!(pred.samples_stored(), HISTORY_CAPACITY);
    let mut blocking = pred.clone();
    assert!(blocking.fit_now(1281.5));
    assert_eq!(blocking.fit().unwrap().samples_used, FIT_CAPACITY as u32);
    // The same fit started by step_fit (an update time at 1281.5 s).
    pred.params.update_times_s.clear();
    let _ = pred.params.update_times_s.push(1281.5);
    let mut calls = 0u32;
    let mut work = 0u32;
    loop {
        let t = 1281.5 + calls as f32 * 0.01;
        let accepted = pred.step_fit(t);
        calls += 1;
        work += pred.last_step_work();
        assert!(pred.last_step_work() <= FIT_EVALUATIONS_PER_STEP);
        if accepted {
            break;
        }
        assert!(pred.fit_in_progress() && calls < 1000);
    }
    let (fb, fs) = (blocking.fit().unwrap(), pred.fit().unwrap());
    std::println!(
        "257 samples, {} iterations: {work} units in {calls} calls",
        fs.iterations
    );
    assert!(calls <= 196, "{calls} calls");
    assert_eq!(
        (fs.a1_mps, fs.a2_km, fs.a3_km, fs.iterations),
        (fb.a1_mps, fb.a2_km, fb.a3_km, fb.iterations)
    );
}

#[test]
fn update_time_during_a_running_fit_is_queued_not_restarted() {
    // Three update times 0.1 s apart: the second and third come while the first fit
    // (61 samples, ≈ 0.45 s of ticks) is running.
    let mut params = WindPredictorParams::default();
    params.update_times_s.clear();
    for t in [300.0, 300.1, 300.2] {
        let _ = params.update_times_s.push(t);
    }
    let mut stepped = WindPredictor::new(&params).unwrap();
    let mut reference = WindPredictor::new(&params).unwrap();
    let mut published: StdVec<(u32, LogisticFit)> = StdVec::new();
    let mut first_reference = None;
    descend(
        31_000,
        |k, t, preds| {
            let [r, s] = preds else { unreachable!() };
            if k == 30_000 {
                // The fit in one go on the data of the first update time.
                assert!(r.fit_now(t));
                first_reference = r.fit();
            }
            if s.step_fit(t) {
                published.push((k, s.fit().unwrap()));
            }
            if k == 30_010 || k == 30_020 {
                assert!(s.fit_in_progress() && s.update_pending(), "t {t}");
            }
        },
        &mut [&mut reference, &mut stepped],
    );
    assert_eq!(published.len(), 2, "{published:?}");
    let ((k1, f1), (k2, f2)) = (published[0], published[1]);
    // The first fit ran to its end on the data of 300 s (not restarted at 300.1 s).
    let r = first_reference.unwrap();
    assert_eq!(
        LogisticFit {
            completed_time_s: r.completed_time_s,
            ..f1
        },
        r
    );
    assert!(k1 > 30_020);
    // The queued update (300.1 and 300.2 s merged into one) started at the next tick,
    // with the data of then, and finished too.
    assert_eq!(f2.fit_time_s, (k1 + 1) as f32 * 0.01);
    assert!(f2.samples_used >= f1.samples_used && k2 > k1 + 1);
    assert_eq!(f2.updates_done, 2);
    assert!(!stepped.fit_in_progress() && !stepped.update_pending());
    assert_eq!(stepped.updates_done(), 2);
    std::println!("published at ticks {k1} and {k2}: {f1:?} {f2:?}");
}

#[test]
fn step_fit_refuses_too_few_samples_and_reset_or_fit_now_drop_the_job() {
    let params = WindPredictorParams::default();
    let mut pred = WindPredictor::new(&params).unwrap();
    pred.push(40_000.0, 0.0, [0.0, 20.0]);
    assert!(!pred.step_fit(300.0));
    assert!(!pred.fit_in_progress());
    assert_eq!(pred.failed_fits(), 1);
    assert!(!pred.step_fit(f32::NAN));
    // A job in progress: dropped by reset, replaced by fit_now.
    let mut pred = WindPredictor::new(&params).unwrap();
    for k in 0..=6_500u32 {
        pred.push(40_000.0 - 0.5 * k as f32, k as f32 * 0.1, [0.0, 20.0]);
    }
    let mut other = pred.clone();
    assert!(!pred.step_fit(650.0));
    assert!(pred.fit_in_progress() && pred.last_step_work() == FIT_EVALUATIONS_PER_STEP);
    assert!(!pred.step_fit(650.01)); // the 300 s update was merged with 650 s
    assert!(pred.fit_in_progress());
    let mut dropped = pred.clone();
    dropped.reset();
    assert!(!dropped.fit_in_progress() && dropped.fit().is_none() && dropped.last_step_work() == 0);
    assert!(pred.fit_now(650.02));
    assert!(!pred.fit_in_progress());
    assert!(other.fit_now(650.02));
    assert_eq!(pred.fit(), other.fit());
    assert_eq!(pred.updates_done(), 1);
    // Nothing left to do: no work.
    assert!(!pred.step_fit(651.0));
    assert_eq!(pred.last_step_work(), 0);
}
