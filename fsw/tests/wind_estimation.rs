//! Wind estimation (thesis §13.1): direct computation, low-pass, predicted error against a
//! Monte Carlo with the Table 13.1 noises, and the forward prediction of §13.1.4 on a
//! descent through the thesis profile.
#![allow(clippy::needless_range_loop)]

use fsw::estimation::wind::{
    air_velocity_ned_mps, lowpass_gain, predicted_error_mps, WindEstimator, WindEstimatorParams, WindMeasurement,
};
use fsw::estimation::wind_prediction::{logistic_wind_mps, WindPredictor, WindPredictorParams};

/// splitmix64 with Box–Muller: deterministic standard normals.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
    }
}

/// Noise-free measurement of a vehicle flying (Va, γa, χa) in `wind`.
fn truth(wind: [f32; 3], va: f32, gamma: f32, chi: f32) -> WindMeasurement {
    let a = air_velocity_ned_mps(va, gamma, chi);
    WindMeasurement {
        ground_velocity_ned_mps: [a[0] + wind[0], a[1] + wind[1], a[2] + wind[2]],
        airspeed_mps: va,
        flight_path_angle_rad: gamma,
        heading_angle_rad: chi,
    }
}

/// Table 13.1 noise added to a measurement (13.16–13.21).
fn noisy(m: &WindMeasurement, p: &WindEstimatorParams, rng: &mut Rng) -> WindMeasurement {
    let sg = f64::from(p.ground_velocity_sigma_mps);
    let g = m.ground_velocity_ned_mps;
    WindMeasurement {
        ground_velocity_ned_mps: [
            (f64::from(g[0]) + sg * rng.normal()) as f32,
            (f64::from(g[1]) + sg * rng.normal()) as f32,
            (f64::from(g[2]) + sg * rng.normal()) as f32,
        ],
        airspeed_mps: (f64::from(m.airspeed_mps) + f64::from(p.airspeed_sigma_mps) * rng.normal()) as f32,
        flight_path_angle_rad: (f64::from(m.flight_path_angle_rad) + f64::from(p.air_angle_sigma_rad) * rng.normal())
            as f32,
        heading_angle_rad: (f64::from(m.heading_angle_rad) + f64::from(p.air_angle_sigma_rad) * rng.normal()) as f32,
    }
}

#[test]
fn constant_wind_is_recovered_exactly_without_noise() {
    let p = WindEstimatorParams::default();
    let mut est = WindEstimator::new(&p).unwrap();
    let wind = [3.0, -4.0, 0.5];
    // Descending (γa < 0), turning through all headings.
    for k in 0..400 {
        let chi = k as f32 * 0.05 - 3.0;
        let gamma = -0.3 - 0.1 * (k as f32 * 0.01).sin();
        let e = est.step(&truth(wind, 12.0 + 0.01 * k as f32, gamma, chi), 0.1);
        assert!(e.valid, "step {k}");
        for i in 0..3 {
            assert!((e.wind_raw_ned_mps[i] - wind[i]).abs() < 1e-4, "step {k} raw axis {i}");
            assert!(
                (e.wind_filtered_ned_mps[i] - wind[i]).abs() < 1e-4,
                "step {k} filtered axis {i}"
            );
        }
    }
}

#[test]
fn lowpass_step_response_has_time_constant_one_over_two_pi_fc() {
    let p = WindEstimatorParams::default();
    let mut est = WindEstimator::new(&p).unwrap();
    let (va, g, c) = (10.0, -0.4, 0.7);
    est.step(&truth([0.0; 3], va, g, c), 0.0);
    let dt = 0.1f32;
    let tau = 1.0 / (core::f32::consts::TAU * p.cutoff_hz); // 1.5915 s
    let mut t63 = None;
    for k in 1..=100 {
        let e = est.step(&truth([1.0, 0.0, 0.0], va, g, c), dt);
        let t = k as f32 * dt;
        // Exact discretisation: the samples lie on 1 − exp(−t/τ).
        let exact = 1.0 - (-t / tau).exp();
        assert!((e.wind_filtered_ned_mps[0] - exact).abs() < 2e-5, "t = {t}");
        if t63.is_none() && e.wind_filtered_ned_mps[0] >= 1.0 - (-1.0f32).exp() {
            t63 = Some(t);
        }
    }
    // First sample above 63.2 %: the first one at or after τ = 1.59 s.
    assert_eq!(t63.map(|t| (t * 10.0).round() as i32), Some(16));
    // Exactness: one step of 1 s equals ten steps of 0.1 s.
    let a10 = 1.0 - (1.0 - lowpass_gain(0.1, 0.1)).powi(10);
    assert!((a10 - lowpass_gain(0.1, 1.0)).abs() < 1e-6);
    // Rejected steps' dt is carried over to the next accepted one.
    let mut a = WindEstimator::new(&p).unwrap();
    let mut b = WindEstimator::new(&p).unwrap();
    a.step(&truth([0.0; 3], va, g, c), 0.0);
    b.step(&truth([0.0; 3], va, g, c), 0.0);
    let bad = WindMeasurement {
        airspeed_mps: f32::NAN,
        ..truth([1.0, 0.0, 0.0], va, g, c)
    };
    assert!(!a.step(&bad, 0.5).valid);
    let ea = a.step(&truth([1.0, 0.0, 0.0], va, g, c), 0.5);
    let eb = b.step(&truth([1.0, 0.0, 0.0], va, g, c), 1.0);
    assert!((ea.wind_filtered_ned_mps[0] - eb.wind_filtered_ned_mps[0]).abs() < 1e-6);
}

/// Monte Carlo of 13.16–13.24 at one flight condition: RMS error per axis and total.
fn monte_carlo(va: f32, gamma: f32, chi: f32, runs: usize, seed: u64) -> ([f64; 3], f64, f64) {
    let p = WindEstimatorParams::default();
    let mut rng = Rng(seed);
    let wind = [5.0, -2.0, 0.3];
    let m = truth(wind, va, gamma, chi);
    let mut sq = [0.0f64; 3];
    let mut mean_norm = 0.0;
    for _ in 0..runs {
        let mut est = WindEstimator::new(&p).unwrap();
        let e = est.step(&noisy(&m, &p, &mut rng), 0.0);
        let mut n2 = 0.0;
        for i in 0..3 {
            let d = f64::from(e.wind_raw_ned_mps[i] - wind[i]);
            sq[i] += d * d;
            n2 += d * d;
        }
        mean_norm += n2.sqrt();
    }
    let r = runs as f64;
    let rms = [(sq[0] / r).sqrt(), (sq[1] / r).sqrt(), (sq[2] / r).sqrt()];
    let total = ((sq[0] + sq[1] + sq[2]) / r).sqrt();
    (rms, total, mean_norm / r)
}

#[test]
fn predicted_error_matches_monte_carlo_within_5_percent() {
    let p = WindEstimatorParams::default();
    // Start of the descent (Va ≈ 20 m/s) and near touchdown (Va ≈ 8 m/s), two headings.
    for (va, gamma_deg, chi_deg, seed) in [(20.0f32, -27.8f32, 40.0f32, 1u64), (8.0, -20.0, 200.0, 2)] {
        let (g, c) = (gamma_deg.to_radians(), chi_deg.to_radians());
        let (rms, total, mean_norm) = monte_carlo(va, g, c, 40_000, seed);
        let mut est = WindEstimator::new(&p).unwrap();
        let e = est.step(&truth([0.0; 3], va, g, c), 0.0);
        for i in 0..3 {
            let s = f64::from(e.predicted_error_sigma_ned_mps[i]);
            assert!(
                (rms[i] - s).abs() / s < 0.05,
                "Va {va} axis {i}: MC {} vs predicted {s}",
                rms[i]
            );
        }
        let pe = f64::from(e.predicted_error_mps);
        assert!((total - pe).abs() / pe < 0.05, "Va {va}: MC {total} vs predicted {pe}");
        assert!((pe - f64::from(predicted_error_mps(&p, va, g))).abs() < 1e-6);
        // The thesis' "average error" (mean of 13.28) lies below e = √tr Σw, as it reports.
        assert!(mean_norm < pe, "Va {va}: mean |e| {mean_norm} vs {pe}");
    }
    // 13.15 numbers at the start of the descent: e ≈ 0.53 m/s (thesis: 0.55 to 0.35 m/s).
    let e0 = predicted_error_mps(&p, 20.0, (-27.8f32).to_radians());
    assert!((e0 - 0.533).abs() < 0.01, "{e0}");
}

#[test]
fn filtered_error_matches_monte_carlo_within_5_percent() {
    let p = WindEstimatorParams::default();
    let (va, g, c) = (15.0f32, (-25.0f32).to_radians(), 0.6f32);
    let wind = [2.0, 1.0, -0.2];
    let m = truth(wind, va, g, c);
    let mut rng = Rng(7);
    let runs = 3000;
    let mut sq = [0.0f64; 3];
    let mut predicted = None;
    for _ in 0..runs {
        let mut est = WindEstimator::new(&p).unwrap();
        let mut e = est.step(&noisy(&m, &p, &mut rng), 0.0);
        // 20 s at the 10 Hz fix rate: ~12 time constants, stationary.
        for _ in 0..200 {
            e = est.step(&noisy(&m, &p, &mut rng), 0.1);
        }
        for i in 0..3 {
            let d = f64::from(e.wind_filtered_ned_mps[i] - wind[i]);
            sq[i] += d * d;
        }
        predicted = Some(e);
    }
    let e = predicted.unwrap();
    let mut total = 0.0;
    for i in 0..3 {
        let mc = (sq[i] / runs as f64).sqrt();
        let s = f64::from(e.filtered_error_sigma_ned_mps[i]);
        assert!((mc - s).abs() / s < 0.05, "axis {i}: MC {mc} vs predicted {s}");
        total += sq[i] / runs as f64;
    }
    let pf = f64::from(e.filtered_error_mps);
    assert!((total.sqrt() - pf).abs() / pf < 0.05);
    // Stationary white-noise ratio α/(2 − α) = 0.0314 of the variances, α = 1 − exp(−2π·0.1·0.1)
    // (2 %: Σw is evaluated on board at the noisy Va, γa, χa of each step).
    let a = f64::from(lowpass_gain(0.1, 0.1));
    let ratio = f64::from(e.filtered_error_mps / e.predicted_error_mps).powi(2);
    assert!((ratio - a / (2.0 - a)).abs() / (a / (2.0 - a)) < 0.02, "{ratio}");
}

// ---------------------------------------------------------------------------------------------
// Forward prediction (§13.1.4) on a descent through the thesis profile.

/// Steady-glide descent of thesis §3.1.1/§5 (3 DOF: 122.9 min from 40 km, 3.393 m/s at the
/// surface, ρ = 5.43 exp(−5.12e-5 h)): v_down(h) = v0 exp(b h / 2), integrated in closed form.
fn altitude_m(t_s: f64) -> f64 {
    let (b, v0, h0) = (5.12e-5, 3.393, 40_000.0);
    -(2.0 / b) * ((-b * h0 / 2.0f64).exp() + b * v0 * t_s / 2.0).ln()
}

fn descent_rate_mps(h_m: f64) -> f64 {
    3.393 * (5.12e-5 * h_m / 2.0).exp()
}

/// Fly the descent from t = 0 to `t_end_s`, estimating the wind with Table 13.1 noise at the
/// 10 Hz fix rate, pushing the filtered wind into the predictor and calling `update`.
/// Returns the times at which `update` accepted a fit.
fn fly(
    pred: &mut WindPredictor,
    profile: (f32, f32, f32),
    towards_deg: f32,
    t_end_s: f64,
    seed: u64,
    mut on_fit: impl FnMut(f64, &WindPredictor),
) {
    let p = WindEstimatorParams::default();
    let mut est = WindEstimator::new(&p).unwrap();
    let mut rng = Rng(seed);
    let (st, ct) = towards_deg.to_radians().sin_cos();
    // Glide ratio 1.9 (75.9 km over 40 km): γa = −atan(1/1.9), flying North.
    let gamma = -(1.0f64 / 1.9).atan();
    let dt = 0.1;
    let steps = (t_end_s / dt).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * dt;
        let h = altitude_m(t);
        let va = descent_rate_mps(h) / (-gamma).sin();
        let w = logistic_wind_mps(profile.0, profile.1, profile.2, h as f32);
        let m = truth([w * ct, w * st, 0.0], va as f32, gamma as f32, 0.0);
        let e = est.step(&noisy(&m, &p, &mut rng), if k == 0 { 0.0 } else { dt as f32 });
        assert!(e.valid);
        assert!(pred.push(
            h as f32,
            t as f32,
            [e.wind_filtered_ned_mps[0], e.wind_filtered_ned_mps[1]]
        ));
        if pred.update(t as f32) {
            on_fit(t, pred);
        }
    }
}

/// Largest relative error |w_pred − w| / w over the altitudes flown between `t0` and `t1`.
fn max_relative_error(pred: &WindPredictor, profile: (f32, f32, f32), towards_deg: f32, t0: f64, t1: f64) -> f64 {
    let (st, ct) = towards_deg.to_radians().sin_cos();
    let mut worst: f64 = 0.0;
    let n = 200;
    for i in 0..=n {
        let h = altitude_m(t0 + (t1 - t0) * i as f64 / n as f64) as f32;
        let w = logistic_wind_mps(profile.0, profile.1, profile.2, h);
        let p = pred.predict(h).unwrap();
        let err = ((p[0] - w * ct).powi(2) + (p[1] - w * st).powi(2)).sqrt();
        worst = worst.max(f64::from(err / w));
    }
    worst
}

#[test]
fn descent_profile_matches_thesis_numbers() {
    assert!((altitude_m(0.0) - 40_000.0).abs() < 1e-6);
    // Touchdown at 122.9 min (thesis T3DOF = 122.94 min).
    let t_land = (2.0 / (5.12e-5 * 3.393)) * (1.0 - (-5.12e-5f64 * 20_000.0).exp());
    assert!((t_land / 60.0 - 122.9).abs() < 0.2, "{t_land}");
    // Altitudes at the update times.
    assert!((altitude_m(300.0) - 37_250.0).abs() < 50.0);
    assert!((altitude_m(3000.0) - 18_690.0).abs() < 50.0);
}

#[test]
fn forward_prediction_after_each_update_stays_within_25_percent_until_the_next() {
    let profile = (25.0, 38.0, 11.0);
    let towards = 90.0; // East, as in the blast-of-wind scenarios.
    let params = WindPredictorParams::default();
    let times: Vec<f64> = params.update_times_s.iter().map(|&t| f64::from(t)).collect();
    let mut pred = WindPredictor::new(&params).unwrap();
    assert_eq!(pred.predict(30_000.0), None, "no prediction before the first fit");
    let t_land = 7376.0;
    let mut fits = Vec::new();
    fly(&mut pred, profile, towards, 3000.0, 11, |t, p| {
        let next = times.iter().copied().find(|&x| x > t + 1e-6).unwrap_or(t_land);
        let err = max_relative_error(p, profile, towards, t, next);
        let f = p.fit().unwrap();
        // Bounds of §13.1.4 respected at every update.
        assert!((15.0..=35.0).contains(&f.a1_mps) && (20.0..=38.0).contains(&f.a2_km));
        assert!((1.0..=11.0).contains(&f.a3_km));
        fits.push((t, err, f));
    });
    for (t, err, f) in &fits {
        println!(
            "t {t:6.0} s  h {:6.0} m  a1 {:6.2}  a2 {:6.2}  a3 {:6.2}  dir {:6.2} deg  rms {:.3}  n {}  it {}  err to next {:.1} %",
            altitude_m(*t),
            f.a1_mps,
            f.a2_km,
            f.a3_km,
            f.direction_rad.to_degrees(),
            f.residual_rms_mps,
            f.samples_used,
            f.iterations,
            err * 100.0
        );
    }
    assert_eq!(fits.len(), 6, "one fit per update time");
    assert_eq!(pred.updates_done(), 6);
    assert!((fits[0].0 - 300.0).abs() < 1e-6);
    for (t, err, _) in &fits {
        assert!(*err <= 0.25, "update at {t} s: error {err} until the next update");
    }
    // After the last update (data 40 → 18.7 km): the profile itself.
    let f = pred.fit().unwrap();
    assert!((f.a1_mps - 25.0).abs() < 1.5, "a1 {}", f.a1_mps);
    assert!((f.a2_km - 38.0).abs() < 1.5, "a2 {}", f.a2_km);
    assert!((f.a3_km - 11.0).abs() < 1.0, "a3 {}", f.a3_km);
    assert!((f.direction_rad.to_degrees() - 90.0).abs() < 1.0);
    assert!(f.residual_rms_mps < 0.2, "{}", f.residual_rms_mps);
}

#[test]
fn wide_bounds_recover_the_thesis_profile_from_its_upper_half() {
    // Truth a2 = 38, a3 = 11 sits on the thesis' upper bounds; widen them to see the fit find it.
    let params = WindPredictorParams {
        a1_min_mps: 5.0,
        a1_max_mps: 60.0,
        a2_max_km: 60.0,
        a3_max_km: 30.0,
        ..WindPredictorParams::default()
    };
    let mut pred = WindPredictor::new(&params).unwrap();
    fly(&mut pred, (25.0, 38.0, 11.0), 30.0, 3000.0, 12, |_, _| {});
    let f = pred.fit().unwrap();
    println!("{f:?}");
    assert!((f.a1_mps - 25.0).abs() < 2.5, "a1 {}", f.a1_mps);
    assert!((f.a2_km - 38.0).abs() < 2.0, "a2 {}", f.a2_km);
    assert!((f.a3_km - 11.0).abs() < 1.0, "a3 {}", f.a3_km);
    assert!((f.direction_rad.to_degrees() - 30.0).abs() < 1.0);
}

#[test]
fn interior_profile_towards_south_west_is_recovered() {
    // Negative North and East components: the magnitude + direction fit handles them.
    let profile = (20.0, 30.0, 5.0);
    let mut pred = WindPredictor::new(&WindPredictorParams::default()).unwrap();
    fly(&mut pred, profile, -135.0, 3000.0, 13, |_, _| {});
    let f = pred.fit().unwrap();
    println!("{f:?}");
    assert!((f.a1_mps - 20.0).abs() < 0.5, "a1 {}", f.a1_mps);
    assert!((f.a2_km - 30.0).abs() < 0.3, "a2 {}", f.a2_km);
    assert!((f.a3_km - 5.0).abs() < 0.3, "a3 {}", f.a3_km);
    assert!((f.direction_rad.to_degrees() + 135.0).abs() < 1.0);
    // Prediction to the ground within 25 % once the data reach 18.7 km.
    let err = max_relative_error(&pred, profile, -135.0, 3000.0, 7300.0);
    assert!(err < 0.25, "{err}");
}

#[test]
fn fit_respects_bounds_when_truth_is_outside() {
    // a1 = 45 m/s > 35: the fit stops on the bound.
    let mut pred = WindPredictor::new(&WindPredictorParams::default()).unwrap();
    fly(&mut pred, (45.0, 30.0, 6.0), 0.0, 1650.0, 14, |_, _| {});
    let f = pred.fit().unwrap();
    assert_eq!(f.a1_mps, 35.0);
    assert!((20.0..=38.0).contains(&f.a2_km) && (1.0..=11.0).contains(&f.a3_km));
}

#[test]
fn update_fires_once_per_update_time() {
    let mut pred = WindPredictor::new(&WindPredictorParams::default()).unwrap();
    // Constant 20 m/s towards East while descending 5 m/s (40 → 25 km): inside the bounds.
    for k in 0..=3000 {
        let t = k as f32;
        pred.push(40_000.0 - 5.0 * t, t, [0.0, 20.0]);
        let fired = pred.update(t);
        let expected = [300, 650, 1100, 1650, 2200, 3000].contains(&k);
        assert_eq!(fired, expected, "t = {t}");
    }
    assert_eq!(pred.updates_done(), 6);
    assert!(!pred.update(1e6), "no update time left");
    assert!(!pred.update(f32::NAN));
    // Several update times passed at once: one fit.
    let mut pred = WindPredictor::new(&WindPredictorParams::default()).unwrap();
    for k in 0..=1200 {
        pred.push(40_000.0 - 5.0 * k as f32, k as f32, [0.0, 20.0]);
    }
    assert!(pred.update(1200.0));
    assert_eq!(pred.updates_done(), 1);
    assert!(!pred.update(1200.0));
    // Too few samples: refused, no fit.
    let mut pred = WindPredictor::new(&WindPredictorParams::default()).unwrap();
    pred.push(40_000.0, 0.0, [0.0, 20.0]);
    assert!(!pred.update(300.0));
    assert_eq!(pred.fit(), None);
    assert_eq!(pred.failed_fits(), 1);
    pred.reset();
    assert_eq!(pred.failed_fits(), 0);
}

/// The thesis' §13.1.4 experiment on a 3×3×3 subset of its grid (a1 = 15/25/35 m/s,
/// a2 = 20/29/38 km, a3 = 1/6/11 km): after each update, the largest error until the next
/// update (the last one: until touchdown), relative to max(w, 1 m/s) so that the nearly calm
/// lower layers of the sharp profiles do not divide by ~0.
#[test]
fn thesis_grid_forward_prediction_errors() {
    let params = WindPredictorParams::default();
    let times: Vec<f64> = params.update_times_s.iter().map(|&t| f64::from(t)).collect();
    let t_land = 7376.0;
    let mut all = Vec::new();
    let mut seed = 100;
    for a1 in [15.0f32, 25.0, 35.0] {
        for a2 in [20.0f32, 29.0, 38.0] {
            for a3 in [1.0f32, 6.0, 11.0] {
                let profile = (a1, a2, a3);
                let mut pred = WindPredictor::new(&params).unwrap();
                let mut errs = Vec::new();
                seed += 1;
                fly(&mut pred, profile, 90.0, 3000.0, seed, |t, p| {
                    let next = times.iter().copied().find(|&x| x > t + 1e-6).unwrap_or(t_land);
                    let mut worst: f64 = 0.0;
                    for i in 0..=200 {
                        let h = altitude_m(t + (next - t) * f64::from(i) / 200.0) as f32;
                        let w = logistic_wind_mps(a1, a2, a3, h);
                        let pr = p.predict(h).unwrap();
                        let err = (pr[0].powi(2) + (pr[1] - w).powi(2)).sqrt();
                        worst = worst.max(f64::from(err / w.max(1.0)));
                    }
                    errs.push(worst);
                });
                println!(
                    "{profile:?}: {:?}",
                    errs.iter().map(|e| (e * 1000.0).round() / 10.0).collect::<Vec<_>>()
                );
                all.push(errs);
            }
        }
    }
    let n = all.len() as f64;
    for k in 0..6 {
        let mean = all.iter().map(|e| e.get(k).copied().unwrap_or(1.0)).sum::<f64>() / n;
        let max = all.iter().map(|e| e.get(k).copied().unwrap_or(1.0)).fold(0.0, f64::max);
        println!("update {k}: mean {:.1} %  max {:.1} %", mean * 100.0, max * 100.0);
        // Thesis Fig. 13.12: a bit above 20 % at worst; here (exact model form, Table 13.1
        // noise only, no gusts) the worst seen is 3.6 %.
        assert!(max <= 0.10, "update {k}: worst error {max}");
    }
    assert!(
        all.iter().all(|e| e.len() == 6),
        "every run fits at all six update times"
    );
}
