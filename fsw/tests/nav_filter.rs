//! Navigation filter against synthetic truth: accuracy, NEES consistency over a 50-run
//! campaign, heading, gyro low-pass, payload attitude and bias, pass-through, stale fix,
//! non-finite rejection.
//!
//! Truth: joint C gliding at 6 m/s horizontal and ≈ 3.5 m/s down, with two turns at
//! 0.2 rad/s (1.2 m/s² centripetal) entered and left over 2 s; sensors with the plant's
//! default σ's (fix 1 m / 0.1 m/s at 10 Hz, attitude 1° / 0.1°/s at 100 Hz, air data
//! 0.2 m/s / 1° at 50 Hz, gyro eq. 12.23–12.24) from a small deterministic PRNG.

use fsw::nav::{NavMode, NavParams, Navigator};
use fsw::FswInputs;
use interfaces::{AirData, AttitudeSample, GyroSample, Header, MotorTelemetry, NavFix, TickSync};

const DT_US: u64 = interfaces::rates::FSW_DT_US;
const DT: f64 = 1.0e-6 * DT_US as f64;
const FIX_EVERY: u64 = (interfaces::rates::FSW_RATE_HZ / interfaces::rates::NAV_FIX_RATE_HZ) as u64;
const AIR_EVERY: u64 = (interfaces::rates::FSW_RATE_HZ / interfaces::rates::AIR_DATA_RATE_HZ) as u64;
/// Two-sided 95 % bounds of chi-square with 6 dof.
const CHI2_6_LO: f32 = 1.2373;
const CHI2_6_HI: f32 = 14.4494;
/// Two-sided 95 % bounds of the mean of 50 chi-square(6) samples (chi2(300)/50).
const CHI2_300_LO_OVER_50: f32 = 5.078;
const CHI2_300_HI_OVER_50: f32 = 6.997;

/// xorshift64* with Box–Muller normals.
struct Rng {
    s: u64,
    spare: Option<f64>,
}

impl Rng {
    fn new(seed: u64) -> Self {
        Self {
            s: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
            spare: None,
        }
    }
    fn uniform(&mut self) -> f64 {
        self.s ^= self.s >> 12;
        self.s ^= self.s << 25;
        self.s ^= self.s >> 27;
        let r = self.s.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((r >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

fn wrap(a: f64) -> f64 {
    let mut w = a % std::f64::consts::TAU;
    if w <= -std::f64::consts::PI {
        w += std::f64::consts::TAU;
    } else if w > std::f64::consts::PI {
        w -= std::f64::consts::TAU;
    }
    w
}

fn header(k: u64) -> Header {
    Header {
        seq: k as u32,
        time_us: k * DT_US,
    }
}

fn tick(k: u64) -> TickSync {
    TickSync {
        header: header(k),
        tick: k,
    }
}

/// Truth of joint C and canopy at time t.
#[derive(Clone, Copy)]
struct Truth {
    pos: [f64; 3],
    vel: [f64; 3],
    /// canopy [φ, θ, ψ] (ψ continuous), body rates.
    euler: [f64; 3],
    rates: [f64; 3],
}

/// [rad/s] yaw rate profile: turns at ±0.2 rad/s with 2 s smooth entries and exits
/// (none on a straight glide).
fn yaw_rate(t: f64, turns: bool) -> f64 {
    if !turns {
        return 0.0;
    }
    let ramp = |t: f64, t0: f64| ((t - t0) / 2.0).clamp(0.0, 1.0);
    let smooth = |x: f64| x * x * (3.0 - 2.0 * x);
    let w = 0.2;
    w * (smooth(ramp(t, 20.0)) - smooth(ramp(t, 45.0))) - w * (smooth(ramp(t, 70.0)) - smooth(ramp(t, 90.0)))
}

/// Truth generator integrating the glide with 20 sub-steps per tick (RK2).
struct TruthGen {
    t: f64,
    psi: f64,
    pos: [f64; 3],
    turns: bool,
}

const V_H: f64 = 6.0;

fn sink(t: f64) -> f64 {
    3.5 + 0.3 * (0.05 * t).sin()
}

impl TruthGen {
    fn new(psi0: f64, turns: bool) -> Self {
        Self {
            t: 0.0,
            psi: psi0,
            pos: [0.0, 0.0, -40_000.0],
            turns,
        }
    }
    fn state(&self) -> Truth {
        let t = self.t;
        let r = yaw_rate(t, self.turns);
        let vel = [V_H * self.psi.cos(), V_H * self.psi.sin(), sink(t)];
        // Coordinated-ish bank and a constant pitch; Euler rates → body rates.
        let g = 1.352;
        let phi = (V_H * r / g).atan() * 0.3;
        let h = 1e-4;
        let phid = ((V_H * yaw_rate(t + h, self.turns) / g).atan() - (V_H * yaw_rate(t - h, self.turns) / g).atan())
            * 0.3
            / (2.0 * h);
        let theta: f64 = -0.05;
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let rates = [phid - r * st, r * ct * sp, r * ct * cp];
        Truth {
            pos: self.pos,
            vel,
            euler: [phi, theta, self.psi],
            rates,
        }
    }
    fn advance(&mut self, dt: f64) {
        let n = 20;
        let h = dt / n as f64;
        for _ in 0..n {
            let f = |t: f64, psi: f64| [V_H * psi.cos(), V_H * psi.sin(), sink(t)];
            let psi_m = self.psi + 0.5 * h * yaw_rate(self.t, self.turns);
            let vm = f(self.t + 0.5 * h, psi_m);
            self.psi += h * yaw_rate(self.t + 0.5 * h, self.turns);
            for (p, v) in self.pos.iter_mut().zip(vm.iter()) {
                *p += h * v;
            }
            self.t += h;
        }
    }
}

fn f32s(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// Noisy inputs of tick k from truth (default sensor σ's).
fn noisy_inputs(k: u64, tr: &Truth, rng: &mut Rng) -> FswInputs {
    let mut n3 = |v: [f64; 3], s: f64| {
        [
            v[0] + s * rng.normal(),
            v[1] + s * rng.normal(),
            v[2] + s * rng.normal(),
        ]
    };
    let nav_fix = k.is_multiple_of(FIX_EVERY).then(|| NavFix {
        header: header(k),
        position_ned_m: f32s(n3(tr.pos, 1.0)),
        velocity_ned_mps: f32s(n3(tr.vel, 0.1)),
        valid: true,
        ..NavFix::default()
    });
    let e = n3(tr.euler, 1f64.to_radians());
    let attitude = Some(AttitudeSample {
        header: header(k),
        euler_canopy_rad: f32s([wrap(e[0]), e[1], wrap(e[2])]),
        omega_canopy_body_radps: f32s(n3(tr.rates, 0.1f64.to_radians())),
        euler_payload_rad: f32s([wrap(e[0]), e[1], wrap(e[2])]),
        omega_payload_body_radps: f32s(tr.rates),
        valid: true,
    });
    let air_data = k.is_multiple_of(AIR_EVERY).then(|| AirData {
        header: header(k),
        airspeed_mps: (7.0 + 0.2 * rng.normal()) as f32,
        angle_of_attack_rad: (0.1 + 1f64.to_radians() * rng.normal()) as f32,
        sideslip_rad: (1f64.to_radians() * rng.normal()) as f32,
        valid: true,
        ..AirData::default()
    });
    FswInputs {
        nav_fix,
        attitude,
        air_data,
        tick: tick(k),
        ..FswInputs::default()
    }
}

struct RunStats {
    nees: Vec<f32>,
    pos_err2: f64,
    vel_err2: f64,
    fix_pos_err2: f64,
    fix_vel_err2: f64,
    heading_err2: f64,
    heading_err_max: f64,
    n: usize,
    n_fix: usize,
}

const RUN_TICKS: u64 = 12_000; // 120 s

/// Random acceleration added to the truth: per axis a first-order Gauss–Markov process
/// (the Singer model itself) with RMS `sigma` and correlation time `tau`, integrated at
/// 1 kHz.
struct RandomAccel {
    rng: Rng,
    sigma: [f64; 3],
    tau: f64,
    a: [f64; 3],
    v: [f64; 3],
    p: [f64; 3],
}

impl RandomAccel {
    fn new(seed: u64, params: &NavParams) -> Self {
        let h = f64::from(params.accel_sigma_horizontal_mps2);
        let mut rng = Rng::new(seed ^ 0xA5A5);
        let sigma = [h, h, f64::from(params.accel_sigma_vertical_mps2)];
        let a = [
            sigma[0] * rng.normal(),
            sigma[1] * rng.normal(),
            sigma[2] * rng.normal(),
        ];
        Self {
            rng,
            sigma,
            tau: f64::from(params.accel_time_constant_s),
            a,
            v: [0.0; 3],
            p: [0.0; 3],
        }
    }
    fn advance(&mut self, dt: f64) {
        let n = 10;
        let h = dt / n as f64;
        let phi = (-h / self.tau).exp();
        for _ in 0..n {
            for i in 0..3 {
                self.p[i] += h * self.v[i] + 0.5 * h * h * self.a[i];
                self.v[i] += h * self.a[i];
                self.a[i] = phi * self.a[i] + self.sigma[i] * (1.0 - phi * phi).sqrt() * self.rng.normal();
            }
        }
    }
}

fn run(seed: u64, params: &NavParams) -> RunStats {
    run_with(seed, params, false)
}

fn run_with(seed: u64, params: &NavParams, random_accel: bool) -> RunStats {
    let mut rng = Rng::new(seed);
    let mut extra = random_accel.then(|| RandomAccel::new(seed, params));
    let mut nav = Navigator::new(params, 0.5).unwrap();
    let mut truth = TruthGen::new(0.0, !random_accel);
    let mut s = RunStats {
        nees: Vec::new(),
        pos_err2: 0.0,
        vel_err2: 0.0,
        fix_pos_err2: 0.0,
        fix_vel_err2: 0.0,
        heading_err2: 0.0,
        heading_err_max: 0.0,
        n: 0,
        n_fix: 0,
    };
    for k in 0..RUN_TICKS {
        let mut tr = truth.state();
        if let Some(x) = &extra {
            for i in 0..3 {
                tr.pos[i] += x.p[i];
                tr.vel[i] += x.v[i];
            }
        }
        let inputs = noisy_inputs(k, &tr, &mut rng);
        nav.step(&inputs);
        if let Some(fix) = &inputs.nav_fix {
            for i in 0..3 {
                s.fix_pos_err2 += (f64::from(fix.position_ned_m[i]) - tr.pos[i]).powi(2);
                s.fix_vel_err2 += (f64::from(fix.velocity_ned_mps[i]) - tr.vel[i]).powi(2);
            }
            s.n_fix += 1;
        }
        let nees = nav
            .nees_position_velocity(&tr.pos, &tr.vel)
            .expect("nees after the first fix");
        s.nees.push(nees);
        let e = nav.estimate();
        for i in 0..3 {
            s.pos_err2 += (f64::from(e.position_ned_m[i]) - tr.pos[i]).powi(2);
            s.vel_err2 += (f64::from(e.velocity_ned_mps[i]) - tr.vel[i]).powi(2);
        }
        let he = wrap(f64::from(e.heading_rad) - tr.euler[2]).abs();
        let hc = (f64::from(nav.model_state().map_or(f32::NAN, |m| m.heading_continuous_rad)) - tr.euler[2]).abs();
        if k > 0 {
            assert!(hc < 0.1, "tick {k}: continuous heading off by {hc}");
        }
        s.heading_err2 += he * he;
        s.heading_err_max = s.heading_err_max.max(he);
        s.n += 1;
        truth.advance(DT);
        if let Some(x) = extra.as_mut() {
            x.advance(DT);
        }
    }
    s
}

fn rms(sum2: f64, n: usize) -> f64 {
    (sum2 / n as f64).sqrt()
}

#[test]
fn filter_beats_the_fix_noise_on_a_glide_with_turns() {
    let s = run(1, &NavParams::default());
    // Per-component RMS errors (3 components per sample).
    let pos = rms(s.pos_err2, 3 * s.n);
    let vel = rms(s.vel_err2, 3 * s.n);
    let fix_pos = rms(s.fix_pos_err2, 3 * s.n_fix);
    let fix_vel = rms(s.fix_vel_err2, 3 * s.n_fix);
    println!("pos rms {pos:.4} m (fix {fix_pos:.4}), vel rms {vel:.4} m/s (fix {fix_vel:.4})");
    assert!(pos < 0.5, "position RMS {pos} m vs fix 1 m");
    assert!(vel < 0.08, "velocity RMS {vel} m/s vs fix 0.1 m/s");
    assert!(pos < 0.5 * fix_pos && vel < 0.8 * fix_vel);
    let head = rms(s.heading_err2, s.n).to_degrees();
    let head_max = s.heading_err_max.to_degrees();
    println!("heading rms {head:.4} deg, max {head_max:.4} deg");
    assert!(head < 0.3, "heading RMS {head} deg vs 1 deg measurement");
    assert!(head_max < 1.5, "heading max error {head_max} deg");
}

/// (fraction of per-run NEES samples inside chi2(6) bounds, fraction of ticks whose
/// campaign-averaged NEES is inside chi2(300)/50 bounds, mean NEES).
fn campaign(random_accel: bool) -> (f64, f64, f64) {
    let p = NavParams::default();
    let runs: Vec<RunStats> = (0..50).map(|seed| run_with(100 + seed, &p, random_accel)).collect();
    let total: usize = runs.iter().map(|r| r.nees.len()).sum();
    let inside: usize = runs
        .iter()
        .flat_map(|r| r.nees.iter())
        .filter(|&&n| (CHI2_6_LO..=CHI2_6_HI).contains(&n))
        .count();
    let ticks = runs[0].nees.len();
    let mut avg_inside = 0;
    let mut grand = 0.0;
    for k in 0..ticks {
        let m: f32 = runs.iter().map(|r| r.nees[k]).sum::<f32>() / runs.len() as f32;
        grand += f64::from(m);
        if (CHI2_300_LO_OVER_50..=CHI2_300_HI_OVER_50).contains(&m) {
            avg_inside += 1;
        }
    }
    (
        inside as f64 / total as f64,
        avg_inside as f64 / ticks as f64,
        grand / ticks as f64,
    )
}

/// The reading asserted: each run's NEES sample at every tick (100 Hz, 120 s, 50 runs)
/// against the two-sided 95 % chi2(6) bounds [1.237, 14.45]. The truth is deterministic
/// (glide and turns, no random acceleration), so the filter is expected to be slightly
/// conservative there; the campaign-averaged reading is reported, and asserted on the
/// campaign below whose truth carries the random acceleration the model assumes.
#[test]
fn nees_is_consistent_over_a_50_run_campaign() {
    let (frac, avg_frac, mean) = campaign(false);
    println!(
        "deterministic truth: per-run NEES inside chi2(6): {frac:.4}; averaged inside: {avg_frac:.4}; mean {mean:.3}"
    );
    assert!(
        frac >= 0.90,
        "fraction of NEES samples inside the chi2(6) bounds {frac}"
    );
    assert!((4.5..7.5).contains(&mean), "mean NEES {mean} vs 6");
}

/// Truth = straight glide + a Singer random acceleration with the filter's own σ_a, τ:
/// both readings hold, the campaign-averaged NEES (chi2(300)/50 bounds [5.08, 7.00])
/// included — the filter's equations are consistent, not only conservative.
#[test]
fn nees_is_consistent_with_random_acceleration_truth() {
    let (frac, avg_frac, mean) = campaign(true);
    println!("random-acceleration truth: per-run inside: {frac:.4}; averaged inside: {avg_frac:.4}; mean {mean:.3}");
    assert!(frac >= 0.90, "per-run fraction {frac}");
    assert!(avg_frac >= 0.90, "campaign-averaged fraction {avg_frac}");
    assert!((5.5..6.5).contains(&mean), "mean NEES {mean} vs 6");
}

fn gyro(k: u64, omega: [f32; 3]) -> GyroSample {
    GyroSample {
        header: header(k),
        omega_payload_body_radps: omega,
        valid: true,
    }
}

fn only_gyro(k: u64, omega: [f32; 3]) -> FswInputs {
    FswInputs {
        gyro: Some(gyro(k, omega)),
        tick: tick(k),
        ..FswInputs::default()
    }
}

/// Thesis eq. 12.25 with f_cut = 10 Hz read as ω_c = 2π·10 rad/s: after a step u the
/// output is u(1 − aᵏ), a = e^{−ω_c Δt}, i.e. the time constant 1/ω_c = 15.9 ms.
#[test]
fn gyro_low_pass_has_the_thesis_time_constant() {
    let p = NavParams::default();
    let mut nav = Navigator::new(&p, 0.5).unwrap();
    nav.step(&only_gyro(0, [0.0; 3]));
    let u = 0.1f32;
    let a = (-std::f64::consts::TAU * 10.0 * DT).exp();
    for k in 1..=20u64 {
        nav.step(&only_gyro(k, [u, -u, 2.0 * u]));
        let y = nav.payload_gyro_filtered_radps().unwrap();
        let expected = f64::from(u) * (1.0 - a.powi(k as i32));
        assert!(
            (f64::from(y[0]) - expected).abs() < 1e-6,
            "sample {k}: {} vs {expected}",
            y[0]
        );
        assert!((f64::from(y[1]) + expected).abs() < 1e-6 && (f64::from(y[2]) - 2.0 * expected).abs() < 2e-6);
        if k == 1 {
            let tau = -DT / (1.0 - f64::from(y[0] / u)).ln();
            assert!(
                (tau - 1.0 / (std::f64::consts::TAU * 10.0)).abs() < 1e-5,
                "time constant {tau} s"
            );
        }
    }
}

/// The gyro of eq. 12.23–12.24 (χ_g = 0.005, β_g(0) = 1°/h, σ_gv, σ_gu of the thesis) on a
/// constant rate: the low-passed rate settles to (1 + χ_g)·ω + β_g (unit filter DC gain).
#[test]
fn gyro_low_pass_dc_gain_carries_the_scale_factor() {
    let p = NavParams::default();
    let mut nav = Navigator::new(&p, 0.5).unwrap();
    let mut rng = Rng::new(7);
    let omega = [0.2, -0.1, 0.05];
    let (chi, b0) = (0.005, (1.0f64 / 3600.0).to_radians());
    let (su, sv) = (10f64.sqrt() * 1e-10, 10f64.sqrt() * 1e-7);
    let mut bias = [b0; 3];
    let mut mean = [0.0f64; 3];
    for k in 0..300u64 {
        let mut m = [0.0f32; 3];
        for i in 0..3 {
            let next = bias[i] + su * DT.sqrt() * rng.normal();
            let white = (sv * sv / DT + su * su * DT / 12.0).sqrt();
            m[i] = ((1.0 + chi) * omega[i] + 0.5 * (bias[i] + next) + white * rng.normal()) as f32;
            bias[i] = next;
        }
        nav.step(&only_gyro(k, m));
        if k >= 200 {
            let y = nav.payload_gyro_filtered_radps().unwrap();
            for i in 0..3 {
                mean[i] += f64::from(y[i]) / 100.0;
            }
        }
    }
    for i in 0..3 {
        let expected = (1.0 + chi) * omega[i] + b0;
        assert!((mean[i] - expected).abs() < 1e-6, "axis {i}: {} vs {expected}", mean[i]);
        let gain = (mean[i] - b0) / omega[i];
        assert!((gain - 1.005).abs() < 2e-5, "axis {i}: DC gain {gain}");
    }
}

/// Payload swinging ±3°/±2° and yawing slowly; gyro with a 50°/h bias, χ_g = 0.005; the
/// attitude sample's payload angles with σ = 1°.
#[test]
fn payload_attitude_fuses_gyro_and_angles_and_estimates_the_bias() {
    let p = NavParams {
        gyro_bias_initial_sigma_dph: 100.0,
        ..NavParams::default()
    };
    let mut nav = Navigator::new(&p, 0.5).unwrap();
    let mut rng = Rng::new(11);
    let bias = (50.0f64 / 3600.0).to_radians();
    let (mut err2, mut n) = (0.0, 0);
    let ticks = 30_000u64; // 300 s
    for k in 0..ticks {
        let t = k as f64 * DT;
        let w = std::f64::consts::TAU;
        let (phi, phid) = (0.05 * (w * 0.25 * t).sin(), 0.05 * w * 0.25 * (w * 0.25 * t).cos());
        let (theta, thetad) = (0.035 * (w * 0.2 * t).sin(), 0.035 * w * 0.2 * (w * 0.2 * t).cos());
        let (psi, psid) = (0.3 + 0.01 * t, 0.01);
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let rates = [
            phid - psid * st,
            thetad * cp + psid * ct * sp,
            -thetad * sp + psid * ct * cp,
        ];
        // The gyro reports the interval average: evaluate at the interval midpoint.
        let g: Vec<f32> = rates
            .iter()
            .map(|r| (1.005 * r + bias + 3e-6 * rng.normal()) as f32)
            .collect();
        let s = 1f64.to_radians();
        let e = [phi + s * rng.normal(), theta + s * rng.normal(), psi + s * rng.normal()];
        let inputs = FswInputs {
            gyro: Some(gyro(k, [g[0], g[1], g[2]])),
            attitude: Some(AttitudeSample {
                header: header(k),
                euler_payload_rad: f32s(e),
                valid: true,
                ..AttitudeSample::default()
            }),
            tick: tick(k),
            ..FswInputs::default()
        };
        nav.step(&inputs);
        if k > 10_000 {
            let est = nav.payload_euler_rad().unwrap();
            for (a, b) in est.iter().zip([phi, theta, psi].iter()) {
                err2 += wrap(f64::from(*a) - b).powi(2);
                n += 1;
            }
        }
    }
    let rms_deg = (err2 / f64::from(n)).sqrt().to_degrees();
    let b = nav.gyro_bias_radps();
    let bs = nav.gyro_bias_sigma_radps();
    let sig = nav.payload_euler_sigma_rad();
    println!(
        "payload rms {rms_deg:.4} deg (σ {:.4} deg), bias {:?} dph ± {:?} (true 50)",
        sig[0].to_degrees(),
        b.map(|x| x.to_degrees() * 3600.0),
        bs.map(|x| x.to_degrees() * 3600.0)
    );
    assert!(rms_deg < 0.3, "payload attitude RMS {rms_deg} deg vs 1 deg measurement");
    // x, y: swing, zero-mean scale-factor error; z: + χ_g·ψ̇·cosθcosφ ≈ 0.005·0.01 rad/s.
    let expected_dph = [50.0, 50.0, 50.0 + (0.005f64 * 0.01).to_degrees() * 3600.0];
    for i in 0..3 {
        let est = f64::from(b[i]).to_degrees() * 3600.0;
        assert!(
            (est - expected_dph[i]).abs() < 10.0,
            "axis {i}: bias {est} dph vs {}",
            expected_dph[i]
        );
    }
}

/// Pass-through: the estimate and the model state are the latest samples, bit for bit.
#[test]
fn pass_through_mode_equals_the_measurements_exactly() {
    let p = NavParams {
        mode: NavMode::PassThrough,
        ..NavParams::default()
    };
    let mut nav = Navigator::new(&p, 0.5).unwrap();
    let mut rng = Rng::new(3);
    let mut truth = TruthGen::new(3.0, true);
    let (mut last_fix, mut last_att, mut last_air) = (None, None, None);
    let mut psi_cont = 0.0f32;
    for k in 0..3000u64 {
        let tr = truth.state();
        let mut inputs = noisy_inputs(k, &tr, &mut rng);
        inputs.motor = Some(MotorTelemetry {
            header: header(k),
            pulley_angle_rad: [k as f32 * 1e-3, -(k as f32) * 1e-3],
            valid: true,
            ..MotorTelemetry::default()
        });
        nav.step(&inputs);
        if let Some(f) = inputs.nav_fix {
            last_fix = Some(f);
        }
        if let Some(a) = inputs.attitude {
            psi_cont = match last_att {
                Some(AttitudeSample { euler_canopy_rad, .. }) => {
                    psi_cont + fsw::math::wrap_pi(a.euler_canopy_rad[2] - euler_canopy_rad[2])
                }
                None => a.euler_canopy_rad[2],
            };
            last_att = Some(a);
        }
        if let Some(a) = inputs.air_data {
            last_air = Some(a);
        }
        let (f, a, air) = (last_fix.unwrap(), last_att.unwrap(), last_air.unwrap());
        let e = nav.estimate();
        assert_eq!(e.position_ned_m, f.position_ned_m, "tick {k}");
        assert_eq!(e.velocity_ned_mps, f.velocity_ned_mps, "tick {k}");
        assert_eq!(e.heading_rad, a.euler_canopy_rad[2], "tick {k}");
        assert_eq!(e.airspeed_mps, air.airspeed_mps, "tick {k}");
        let m = nav.model_state().unwrap();
        assert_eq!(m.altitude_m, -f.position_ned_m[2]);
        assert_eq!(m.euler_canopy_rad, a.euler_canopy_rad);
        assert_eq!(m.omega_canopy_radps, a.omega_canopy_body_radps);
        assert_eq!(m.euler_payload_rad, a.euler_payload_rad);
        assert_eq!(m.omega_payload_radps, a.omega_payload_body_radps);
        assert_eq!(m.heading_continuous_rad, psi_cont, "tick {k}");
        let (sa, ca) = air.angle_of_attack_rad.sin_cos();
        let (sb, cb) = air.sideslip_rad.sin_cos();
        let v = air.airspeed_mps;
        let expected = [v * ca * cb, v * sb, v * sa * cb];
        for (x, y) in m.air_velocity_canopy_body_mps.iter().zip(expected.iter()) {
            assert!((x - y).abs() <= 1e-6 * v, "tick {k}");
        }
        assert_eq!(nav.pulley_angles_rad(), Some(inputs.motor.unwrap().pulley_angle_rad));
        assert_eq!(nav.stale_ticks(), 0);
        truth.advance(DT);
    }
}

/// Filter mode: the first fix initialises the state exactly at the fix; the canopy rates
/// go to the model unfiltered (no lag) with the default rate cut-off 0.
#[test]
fn first_fix_initialises_the_filter_exactly_and_rates_pass_without_lag() {
    let p = NavParams::default();
    let mut nav = Navigator::new(&p, 0.5).unwrap();
    let mut rng = Rng::new(9);
    let truth = TruthGen::new(0.0, true);
    let inputs = noisy_inputs(0, &truth.state(), &mut rng);
    nav.step(&inputs);
    let f = inputs.nav_fix.unwrap();
    assert_eq!(nav.estimate().position_ned_m, f.position_ned_m);
    assert_eq!(nav.estimate().velocity_ned_mps, f.velocity_ned_mps);
    assert!(nav.has_fix());
    assert_eq!(nav.position_sigma_m(), [1.0; 3]);
    assert_eq!(nav.velocity_sigma_mps(), [0.1; 3]);
    assert_eq!(
        nav.model_state().unwrap().omega_canopy_radps,
        inputs.attitude.unwrap().omega_canopy_body_radps
    );
    let c = nav.position_velocity_covariance().unwrap();
    assert_eq!(c.m11, 1.0);
    assert_eq!(c.m44, 0.1f32 * 0.1);
    assert_eq!(c.m14, 0.0);
}

/// The fix stops for 5 s: stale ticks are counted as before (tick time more than 0.5 s
/// after the last fix), the filter keeps predicting at constant velocity with a growing
/// covariance, and the next fixes pull it back.
#[test]
fn stale_fix_is_bridged_by_prediction_and_counted() {
    let p = NavParams::default();
    let mut nav = Navigator::new(&p, 0.5).unwrap();
    let mut rng = Rng::new(21);
    let mut truth = TruthGen::new(0.0, false);
    let mut prev_sigma = 0.0;
    for k in 0..3000u64 {
        let tr = truth.state();
        let mut inputs = noisy_inputs(k, &tr, &mut rng);
        if (2000..2500).contains(&k) {
            inputs.nav_fix = None;
        }
        nav.step(&inputs);
        let sigma = nav.position_sigma_m()[0];
        let err = (f64::from(nav.estimate().position_ned_m[0]) - tr.pos[0]).abs();
        if (2000..2500).contains(&k) {
            assert!(sigma > prev_sigma, "tick {k}: σ {sigma} did not grow");
            assert!(
                err < 3.0 * f64::from(sigma).max(0.1),
                "tick {k}: error {err} vs σ {sigma}"
            );
        }
        if k == 2499 {
            println!("after 5 s without fix: error {err:.3} m, σ {sigma:.3} m");
            assert!(err < 3.0, "dead-reckoned 5 s: error {err} m");
            assert!(sigma > 0.5 && sigma < 5.0, "σ after 5 s without fix {sigma}");
            assert_eq!(
                nav.stale_ticks(),
                459,
                "ticks 2041..=2499 are more than 0.5 s after the fix at 1990"
            );
        }
        if k == 2600 {
            assert!(sigma < 0.3, "σ 1 s after the fix returned {sigma}");
        }
        prev_sigma = sigma;
        truth.advance(DT);
    }
    assert_eq!(nav.stale_ticks(), 459);
}

/// Non-finite samples (they never pass `ingest`, but the navigator does not rely on it)
/// are ignored and counted: every output equals that of a twin that never received them.
#[test]
fn non_finite_samples_are_rejected_and_the_state_kept() {
    let p = NavParams::default();
    let mut nav = Navigator::new(&p, 0.5).unwrap();
    let mut twin = Navigator::new(&p, 0.5).unwrap();
    let mut rng = Rng::new(5);
    let mut truth = TruthGen::new(0.0, true);
    for k in 0..400u64 {
        let tr = truth.state();
        let mut clean = noisy_inputs(k, &tr, &mut rng);
        clean.gyro = Some(gyro(k, f32s(tr.rates)));
        let mut bad = clean;
        match k {
            100 => {
                let mut f = clean.nav_fix.unwrap();
                f.position_ned_m[1] = f32::NAN;
                bad.nav_fix = Some(f);
                clean.nav_fix = None;
            }
            201 => {
                let mut a = clean.attitude.unwrap();
                a.euler_canopy_rad[2] = f32::INFINITY;
                bad.attitude = Some(a);
                clean.attitude = None;
            }
            202 => {
                bad.gyro = Some(gyro(k, [0.0, f32::NAN, 0.0]));
                clean.gyro = None;
            }
            204 => {
                let mut a = clean.air_data.unwrap();
                a.airspeed_mps = f32::NAN;
                bad.air_data = Some(a);
                clean.air_data = None;
            }
            _ => {}
        }
        nav.step(&bad);
        twin.step(&clean);
        assert_eq!(
            format!("{:?}", nav.estimate()),
            format!("{:?}", twin.estimate()),
            "tick {k}"
        );
        assert_eq!(
            format!("{:?}", nav.model_state()),
            format!("{:?}", twin.model_state()),
            "tick {k}"
        );
        assert_eq!(
            nav.position_velocity_covariance(),
            twin.position_velocity_covariance(),
            "tick {k}"
        );
        assert_eq!(
            nav.payload_gyro_filtered_radps(),
            twin.payload_gyro_filtered_radps(),
            "tick {k}"
        );
        let e = nav.estimate();
        assert!(
            e.position_ned_m
                .iter()
                .chain(e.velocity_ned_mps.iter())
                .all(|v| v.is_finite()),
            "tick {k}"
        );
        assert!(e.heading_rad.is_finite() && e.airspeed_mps.is_finite(), "tick {k}");
        truth.advance(DT);
    }
    assert_eq!(nav.rejected_samples(), 4);
    assert_eq!(twin.rejected_samples(), 0);
}

/// Air data: held between the 50 Hz samples and low-passed at 1 Hz; the steady noise is
/// σ·√((1 − a)/(1 + a)), a = e^{−2π·1·0.02}.
#[test]
fn air_data_is_low_passed_with_the_stated_noise_reduction() {
    let p = NavParams::default();
    let mut nav = Navigator::new(&p, 0.5).unwrap();
    let mut rng = Rng::new(17);
    let (mut s2, mut n) = (0.0, 0);
    for k in 0..20_000u64 {
        let inputs = FswInputs {
            air_data: k.is_multiple_of(AIR_EVERY).then(|| AirData {
                header: header(k),
                airspeed_mps: (7.0 + 0.2 * rng.normal()) as f32,
                valid: true,
                ..AirData::default()
            }),
            tick: tick(k),
            ..FswInputs::default()
        };
        nav.step(&inputs);
        if k > 1000 && k.is_multiple_of(AIR_EVERY) {
            s2 += (f64::from(nav.air_data().unwrap()[0]) - 7.0).powi(2);
            n += 1;
        }
    }
    let a = (-std::f64::consts::TAU * 1.0 * 0.02).exp();
    let expected = 0.2 * ((1.0 - a) / (1.0 + a)).sqrt();
    let got = (s2 / f64::from(n)).sqrt();
    assert!(
        (got / expected - 1.0).abs() < 0.15,
        "airspeed noise {got} vs {expected}"
    );
}
