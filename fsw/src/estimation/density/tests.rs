//! The density EKF against a simulated descent (Table 13.2 tuning), and its edge cases.

use super::*;

/// Deterministic xorshift64* with Box–Muller normals.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(core::f64::consts::TAU * u2)
    }
}

/// Truth: the 3-DOF point mass of thesis 3.9 (φa = 0, no wind), f64, with the filter's
/// own vehicle constants and ρ = 5.43·e^(−b·h).
#[derive(Clone, Copy)]
struct Truth {
    va: f64,
    gamma: f64,
    h: f64,
}
const CL: f64 = 0.5825;
fn truth_rho(h: f64) -> f64 {
    5.43 * libm::exp(-5.12e-5 * h)
}
fn deriv(p: &DensityEkfParams, s: Truth) -> [f64; 3] {
    let (m, sa, cd, g) = (
        f64::from(p.mass_kg),
        f64::from(p.canopy_area_m2),
        f64::from(p.drag_coefficient),
        f64::from(p.gravity_mps2),
    );
    let q = 0.5 * truth_rho(s.h) * s.va * s.va * sa;
    [
        -(q * cd) / m - g * libm::sin(s.gamma),
        (q * CL - m * g * libm::cos(s.gamma)) / (m * s.va),
        s.va * libm::sin(s.gamma),
    ]
}
fn rk4(p: &DensityEkfParams, s: Truth, dt: f64) -> Truth {
    let add = |s: Truth, k: [f64; 3], c: f64| Truth {
        va: s.va + c * k[0],
        gamma: s.gamma + c * k[1],
        h: s.h + c * k[2],
    };
    let k1 = deriv(p, s);
    let k2 = deriv(p, add(s, k1, 0.5 * dt));
    let k3 = deriv(p, add(s, k2, 0.5 * dt));
    let k4 = deriv(p, add(s, k3, dt));
    let k = [0, 1, 2].map(|i| (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0);
    add(s, k, dt)
}

struct Run {
    /// Mean |error| / ρ over 100–1000 s.
    early_mean: f64,
    /// Mean |error| / ρ over the last 1000 s.
    late_mean: f64,
    late_max: f64,
    duration_s: f64,
    valid_from_s: f64,
}

/// Fly the descent from 40 km (thesis §5.1 release: 10.44 m/s, −16.7°) with air data at
/// 50 Hz, calling the filter at the 100 Hz fsw tick.
fn fly(params: &DensityEkfParams, sigma_va: f64, sigma_gamma: f64, seed: u64) -> Run {
    let mut ekf = DensityEkf::new(params).unwrap_or_else(|_| unreachable!());
    let mut rng = Rng(seed);
    let mut s = Truth {
        va: 10.44,
        gamma: (-16.7f64).to_radians(),
        h: 40_000.0,
    };
    let mut meas = DensityMeasurement::default();
    let (mut early, mut n_early) = (0.0, 0u32);
    let mut errs: std::vec::Vec<(f64, f64)> = std::vec::Vec::new();
    let mut valid_from = f64::NAN;
    let mut tick: u64 = 0;
    while s.h > 0.0 {
        s = rk4(params, s, 0.01);
        tick += 1;
        let t = tick as f64 * 0.01;
        if tick.is_multiple_of(2) {
            meas = DensityMeasurement {
                time_us: tick * 10_000,
                airspeed_mps: (s.va + sigma_va * rng.normal()) as f32,
                flight_path_angle_rad: (s.gamma + sigma_gamma * rng.normal()) as f32,
                valid: true,
            };
        }
        let est = ekf.step(&meas);
        if est.valid && valid_from.is_nan() {
            valid_from = t;
        }
        let e = (f64::from(est.density_kg_m3) - truth_rho(s.h)).abs() / truth_rho(s.h);
        if (100.0..=1000.0).contains(&t) {
            early += e;
            n_early += 1;
        }
        errs.push((t, e));
    }
    let t_end = tick as f64 * 0.01;
    let late: std::vec::Vec<f64> = errs
        .iter()
        .filter(|(t, _)| *t >= t_end - 1000.0)
        .map(|(_, e)| *e)
        .collect();
    let run = Run {
        early_mean: early / f64::from(n_early),
        late_mean: late.iter().sum::<f64>() / late.len() as f64,
        late_max: late.iter().copied().fold(0.0, f64::max),
        duration_s: t_end,
        valid_from_s: valid_from,
    };
    std::eprintln!(
        "  N {}: early mean {:.5} late mean {:.5} late max {:.5} valid from {:.2} s",
        params.derivative_window_samples,
        run.early_mean,
        run.late_mean,
        run.late_max,
        run.valid_from_s
    );
    run
}

extern crate std;

/// Equality that treats NaN fields as equal.
fn dbg<T: core::fmt::Debug>(v: &T) -> std::string::String {
    std::format!("{v:?}")
}

#[test]
fn defaults_are_table_13_2_and_valid() {
    let p = DensityEkfParams::default();
    assert!(p.validate().is_ok());
    assert_eq!(p.initial_density_kg_m3, 0.0);
    assert_eq!(p.initial_variance_kg2_m6, 0.0);
    assert_eq!(p.process_noise_density, 0.01);
    assert_eq!(p.measurement_noise_density, 0.1);
    assert_eq!(p.input_distribution, 1.0);
}

#[test]
fn validate_names_the_bad_key() {
    let p = DensityEkfParams {
        derivative_window_samples: 2,
        ..Default::default()
    };
    assert_eq!(
        p.validate().map_err(|e| e.key),
        Err("fsw.density.derivative_window_samples")
    );
    let p = DensityEkfParams {
        drag_coefficient: f32::NAN,
        ..Default::default()
    };
    assert_eq!(p.validate().map_err(|e| e.key), Err("fsw.density.drag_coefficient"));
}

#[test]
fn noise_free_descent_converges_to_the_truth() {
    let p = DensityEkfParams::default();
    let r = fly(&p, 0.0, 0.0, 1);
    // Measured: 1e-5 and 5e-5 (f32 round-off and the fit's 1 s lag, compensated).
    assert!(r.early_mean < 1e-3, "early mean error {}", r.early_mean);
    assert!(r.late_mean < 1e-3, "late mean error {}", r.late_mean);
    assert!(r.late_max < 1e-3, "late max error {}", r.late_max);
    // Flagged valid after settle_time_s of corrections (window fill 2 s + 60 s).
    assert!((r.valid_from_s - 62.0).abs() < 0.5, "valid from {}", r.valid_from_s);
}

#[test]
fn noisy_airspeed_meets_thesis_accuracy() {
    // Issue targets: ≤ 25 % over 100–1000 s, ≤ 10 % over the last 1000 s.
    let p = DensityEkfParams::default();
    let r = fly(&p, 0.2, 0.0, 0x9E37_79B9_7F4A_7C15);
    assert!(r.duration_s > 6000.0, "descent {} s", r.duration_s);
    assert!(r.early_mean < 0.25, "early mean error {}", r.early_mean);
    assert!(r.late_mean < 0.10, "late mean error {}", r.late_mean);
    // What the design gives (margin for f32 and seed): about 0.6 % and 0.15 %.
    assert!(r.early_mean < 0.02, "early mean error {}", r.early_mean);
    assert!(r.late_mean < 0.01, "late mean error {}", r.late_mean);
}

#[test]
fn noisy_airspeed_and_flight_path_angle_meet_thesis_accuracy() {
    // Table 13.1: σ_Va = 0.2 m/s, σ_γa = 1 deg.
    let p = DensityEkfParams::default();
    let r = fly(&p, 0.2, 1f64.to_radians(), 7);
    assert!(r.early_mean < 0.25, "early mean error {}", r.early_mean);
    assert!(r.late_mean < 0.10, "late mean error {}", r.late_mean);
    assert!(r.early_mean < 0.03, "early mean error {}", r.early_mean);
    assert!(r.late_mean < 0.01, "late mean error {}", r.late_mean);
}

#[test]
fn thesis_central_difference_also_meets_the_targets_but_worse() {
    // N = 3 is exactly 13.48.
    let p = DensityEkfParams {
        derivative_window_samples: 3,
        ..Default::default()
    };
    let r3 = fly(&p, 0.2, 0.0, 11);
    let r = fly(&DensityEkfParams::default(), 0.2, 0.0, 11);
    assert!(r3.early_mean < 0.25, "early mean error {}", r3.early_mean);
    assert!(r3.late_mean < 0.10, "late mean error {}", r3.late_mean);
    assert!(
        r.early_mean < 0.5 * r3.early_mean,
        "fit {} vs 13.48 {}",
        r.early_mean,
        r3.early_mean
    );
}

#[test]
fn starts_from_zero_and_repeated_samples_change_nothing() {
    let p = DensityEkfParams::default();
    let mut ekf = DensityEkf::new(&p).unwrap_or_else(|_| unreachable!());
    let m = DensityMeasurement {
        time_us: 20_000,
        airspeed_mps: 10.0,
        flight_path_angle_rad: -0.4,
        valid: true,
    };
    let e = ekf.step(&m);
    assert_eq!(e.density_kg_m3, 0.0);
    assert!(!e.valid);
    let before = ekf.clone();
    assert_eq!(dbg(&ekf.step(&m)), dbg(&e));
    assert_eq!(dbg(&ekf), dbg(&before));
}

#[test]
fn invalid_samples_keep_the_state() {
    let p = DensityEkfParams {
        derivative_window_samples: 3,
        ..Default::default()
    };
    let mut ekf = DensityEkf::new(&p).unwrap_or_else(|_| unreachable!());
    for k in 1..=50u64 {
        let m = DensityMeasurement {
            time_us: k * 20_000,
            airspeed_mps: 10.0 + 0.01 * k as f32,
            flight_path_angle_rad: -0.4,
            valid: true,
        };
        ekf.step(&m);
    }
    let before = ekf.clone();
    for (va, g, ok) in [
        (f32::NAN, -0.4, true),
        (10.0, f32::NAN, true),
        (f32::INFINITY, -0.4, true),
        (-1.0, -0.4, true),
        (10.0, 2.0, true),
        (10.0, -0.4, false),
    ] {
        let m = DensityMeasurement {
            time_us: 60 * 20_000,
            airspeed_mps: va,
            flight_path_angle_rad: g,
            valid: ok,
        };
        let e = ekf.step(&m);
        assert!(e.density_kg_m3.is_finite());
        assert_eq!(dbg(&ekf), dbg(&before));
    }
}

#[test]
fn reset_mid_run_restarts_from_initial_conditions() {
    let p = DensityEkfParams::default();
    let mut ekf = DensityEkf::new(&p).unwrap_or_else(|_| unreachable!());
    let fresh = ekf.clone();
    for k in 1..=500u64 {
        let m = DensityMeasurement {
            time_us: k * 20_000,
            airspeed_mps: 15.0,
            flight_path_angle_rad: -0.44,
            valid: true,
        };
        ekf.step(&m);
    }
    assert!(ekf.telemetry().density_kg_m3 > 0.0);
    ekf.reset();
    assert_eq!(dbg(&ekf), dbg(&fresh));
}

#[test]
fn steady_glide_gives_the_equilibrium_density() {
    // V̇a = 0 ⇒ ρ = −H0/H1 = 2m·g·(−sin γ)/(Va²·S·C_D); propagated at ρ̇ = A_c·ρ.
    let p = DensityEkfParams {
        density_decay_per_m: 0.0,
        ..Default::default()
    };
    let mut ekf = DensityEkf::new(&p).unwrap_or_else(|_| unreachable!());
    let (va, g) = (12.0f32, -0.44f32);
    let rho = 2.0 * p.mass_kg * p.gravity_mps2 * -libm::sinf(g) / (va * va * p.canopy_area_m2 * p.drag_coefficient);
    let mut e = ekf.telemetry();
    for k in 1..=50_000u64 {
        let m = DensityMeasurement {
            time_us: k * 20_000,
            airspeed_mps: va,
            flight_path_angle_rad: g,
            valid: true,
        };
        e = ekf.step(&m);
    }
    assert!(e.valid);
    assert!(
        (e.density_kg_m3 - rho).abs() < 1e-3 * rho,
        "{} vs {}",
        e.density_kg_m3,
        rho
    );
    assert!(e.airspeed_rate_mps2.abs() < 1e-5);
}

#[test]
fn gap_restarts_the_window_and_keeps_the_estimate() {
    let p = DensityEkfParams::default();
    let mut ekf = DensityEkf::new(&p).unwrap_or_else(|_| unreachable!());
    let mut k = 0u64;
    let mut feed = |ekf: &mut DensityEkf, n: u64, start: u64| {
        let mut last = ekf.telemetry();
        for i in 0..n {
            k = start + i;
            let m = DensityMeasurement {
                time_us: k * 20_000,
                airspeed_mps: 12.0,
                flight_path_angle_rad: -0.44,
                valid: true,
            };
            last = ekf.step(&m);
        }
        last
    };
    let e1 = feed(&mut ekf, 5_000, 1);
    let e2 = feed(&mut ekf, 50, 10_000); // 100 s gap; window refilling: no correction yet.
    assert_eq!(e2.airspeed_rate_mps2, e1.airspeed_rate_mps2);
    // Held estimate, propagated over the gap with ρ̇ = A_c·ρ (A_c ≈ 2.6e-4 1/s here).
    assert!(e2.density_kg_m3 > e1.density_kg_m3 && e2.density_kg_m3 < 1.05 * e1.density_kg_m3);
    let e3 = feed(&mut ekf, 200, 10_050);
    assert!(e3.valid && e3.density_kg_m3.is_finite());
    let _ = k;
}
