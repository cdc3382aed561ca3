//! Forward prediction of the lateral wind (thesis §13.1.4): a bounded least-squares fit of the
//! Titan wind profile to the winds estimated during the descent, refitted at set times.
//!
//! Readings of the (garbled) thesis equations:
//!
//! * 13.33 (= 7.1 with its coefficients free): w(h) = a1 / (1 + exp((a2 − h) / a3)), h in km,
//!   a1 in m/s, a2 and a3 in km. The wind grows with altitude: w → a1 aloft, w(a2) = a1/2, and
//!   at the surface w(0) = 0.78 m/s for the thesis' a1 = 25 m/s, a2 = 38 km, a3 = 11 km (13.34).
//! * Bounds of §13.1.4: a1 ∈ [15, 35] m/s, a2 ∈ [20, 38] km, a3 ∈ [1, 11] km (configurable).
//! * Update times of §13.1.4: Tf = 300, 650, 1100, 1650, 2200, 3000 s (configurable); at each the
//!   profile is refitted to all data gathered so far and used until the next.
//! * The data are the low-pass-filtered winds of 13.35 (from [`super::wind`]).
//!
//! What is fitted: 13.33 is a speed profile (the thesis' bounds on a1 are positive speeds), and
//! the thesis' winds blow in one direction at every altitude. Fitting North and East separately
//! would put the bounds on cos/sin-scaled amplitudes (an eastward wind has a North amplitude of
//! 0, outside [15, 35]) and would not share a2, a3. So we fit magnitude and direction: the
//! direction θ (towards which the wind blows, from North) is that of the mean wind vector of the
//! history; the profile is fitted to the wind component along θ (signed, so noise does not bias
//! it as |w| would at low speeds), and the prediction is w(h)·[cos θ, sin θ].
//!
//! The fit: a coarse grid over (a2, a3) inside the bounds with a1 solved in closed form (the
//! model is linear in a1) gives the start, then a projected Levenberg–Marquardt (parameters
//! clipped to the box, parameters held at a bound by the gradient frozen) refines it, at most
//! `max_iterations` iterations. Plain unweighted least squares over the stored samples.
//!
//! History: fixed capacity [`HISTORY_CAPACITY`]. Pushed samples are averaged into bins of
//! `sample_interval_s`; when the history is full adjacent pairs are merged and the bin length
//! doubles, so the history always spans the whole descent with no allocation.

use heapless::Vec;
use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};

/// Largest number of update times.
pub const MAX_UPDATE_TIMES: usize = 16;
/// Number of stored (altitude, wind) samples (even).
pub const HISTORY_CAPACITY: usize = 256;
/// Grid points per parameter (a2, a3) of the start search.
const GRID_POINTS: usize = 12;
/// Fit data: the history plus the open bin.
const FIT_CAPACITY: usize = HISTORY_CAPACITY + 1;

/// Parameters of the wind predictor (keys under `fsw.wind_prediction`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindPredictorParams {
    /// [s] times Tf at which the profile is refitted (§13.1.4), strictly increasing, each ≥ 0,
    /// at most 16. Default [300, 650, 1100, 1650, 2200, 3000].
    pub update_times_s: Vec<f32, MAX_UPDATE_TIMES>,
    /// [m/s] lower bound of a1. Thesis 15, range [−1000, 1000].
    pub a1_min_mps: f32,
    /// [m/s] upper bound of a1. Thesis 35, range [a1_min, 1000].
    pub a1_max_mps: f32,
    /// [km] lower bound of a2. Thesis 20, range [−100, 1000].
    pub a2_min_km: f32,
    /// [km] upper bound of a2. Thesis 38, range [a2_min, 1000].
    pub a2_max_km: f32,
    /// [km] lower bound of a3. Thesis 1, range (0, 1000].
    pub a3_min_km: f32,
    /// [km] upper bound of a3. Thesis 11, range [a3_min, 1000].
    pub a3_max_km: f32,
    /// [s] initial length of the averaging bins of the history. Default 5, range (0, 3600].
    pub sample_interval_s: f32,
    /// Fewest samples for a fit. Default 8, range [4, 256].
    pub min_samples: u32,
    /// Most Levenberg–Marquardt iterations per fit. Default 50, range [1, 1000].
    pub max_iterations: u32,
    /// [m/s] a fit whose RMS vector residual exceeds this is refused (the previous fit stays).
    /// Default 3, range (0, 1000].
    pub max_residual_rms_mps: f32,
}

impl Default for WindPredictorParams {
    fn default() -> Self {
        let mut update_times_s = Vec::new();
        for t in [300.0, 650.0, 1100.0, 1650.0, 2200.0, 3000.0] {
            // Capacity 16 > 6: cannot fail.
            let _ = update_times_s.push(t);
        }
        Self {
            update_times_s,
            a1_min_mps: 15.0,
            a1_max_mps: 35.0,
            a2_min_km: 20.0,
            a2_max_km: 38.0,
            a3_min_km: 1.0,
            a3_max_km: 11.0,
            sample_interval_s: 5.0,
            min_samples: 8,
            max_iterations: 50,
            max_residual_rms_mps: 3.0,
        }
    }
}

impl WindPredictorParams {
    /// Check every parameter against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut last = f32::NEG_INFINITY;
        for &t in &self.update_times_s {
            check(
                "fsw.wind_prediction.update_times_s",
                t,
                t.is_finite() && t >= 0.0 && t > last,
                ">= 0 and strictly increasing",
            )?;
            last = t;
        }
        let (lo, hi) = (self.a1_min_mps, self.a1_max_mps);
        check(
            "fsw.wind_prediction.a1_min_mps",
            lo,
            (-1000.0..=1000.0).contains(&lo),
            "[-1000, 1000]",
        )?;
        check(
            "fsw.wind_prediction.a1_max_mps",
            hi,
            hi >= lo && hi <= 1000.0,
            "[a1_min_mps, 1000]",
        )?;
        let (lo, hi) = (self.a2_min_km, self.a2_max_km);
        check(
            "fsw.wind_prediction.a2_min_km",
            lo,
            (-100.0..=1000.0).contains(&lo),
            "[-100, 1000]",
        )?;
        check(
            "fsw.wind_prediction.a2_max_km",
            hi,
            hi >= lo && hi <= 1000.0,
            "[a2_min_km, 1000]",
        )?;
        let (lo, hi) = (self.a3_min_km, self.a3_max_km);
        check(
            "fsw.wind_prediction.a3_min_km",
            lo,
            lo > 0.0 && lo <= 1000.0,
            "(0, 1000]",
        )?;
        check(
            "fsw.wind_prediction.a3_max_km",
            hi,
            hi >= lo && hi <= 1000.0,
            "[a3_min_km, 1000]",
        )?;
        let s = self.sample_interval_s;
        check(
            "fsw.wind_prediction.sample_interval_s",
            s,
            s > 0.0 && s <= 3600.0,
            "(0, 3600]",
        )?;
        let n = self.min_samples;
        check(
            "fsw.wind_prediction.min_samples",
            n as f32,
            (4..=HISTORY_CAPACITY as u32).contains(&n),
            "[4, 256]",
        )?;
        let n = self.max_iterations;
        check(
            "fsw.wind_prediction.max_iterations",
            n as f32,
            (1..=1000).contains(&n),
            "[1, 1000]",
        )?;
        let r = self.max_residual_rms_mps;
        check(
            "fsw.wind_prediction.max_residual_rms_mps",
            r,
            r > 0.0 && r <= 1000.0,
            "(0, 1000]",
        )?;
        Ok(())
    }

    fn lower(&self) -> [f32; 3] {
        [self.a1_min_mps, self.a2_min_km, self.a3_min_km]
    }

    fn upper(&self) -> [f32; 3] {
        [self.a1_max_mps, self.a2_max_km, self.a3_max_km]
    }
}

/// A fitted profile 13.33 and its direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogisticFit {
    /// [m/s] a1 of 13.33 (wind speed aloft), within its bounds.
    pub a1_mps: f32,
    /// [km] a2 of 13.33 (altitude of half speed), within its bounds.
    pub a2_km: f32,
    /// [km] a3 of 13.33 (altitude scale), within its bounds.
    pub a3_km: f32,
    /// [rad] direction the wind blows towards, from North towards East, in (−π, π].
    pub direction_rad: f32,
    /// [m/s] RMS over the samples of |w_sample − w_fit| (horizontal vector residual).
    pub residual_rms_mps: f32,
    /// [m/s] RMS of the sample winds across `direction_rad` (part of `residual_rms_mps`).
    pub cross_residual_rms_mps: f32,
    /// Samples the fit used.
    pub samples_used: u32,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: u32,
    /// [s] time of the update that produced this fit.
    pub fit_time_s: f32,
    /// Accepted fits so far, this one included.
    pub updates_done: u32,
}

/// Wind speed of the profile 13.33 at `altitude_m` [m]: a1 / (1 + exp((a2 − h) / a3)), h, a2,
/// a3 in km. NaN when a3 ≤ 0 or an input is not finite.
#[must_use]
pub fn logistic_wind_mps(a1_mps: f32, a2_km: f32, a3_km: f32, altitude_m: f32) -> f32 {
    if !(a3_km > 0.0 && a1_mps.is_finite() && a2_km.is_finite() && altitude_m.is_finite()) {
        return f32::NAN;
    }
    a1_mps * sigmoid((a2_km - altitude_m * 1e-3) / a3_km)
}

/// 1 / (1 + exp(u)); 0 for large u (exp → ∞), 1 for very negative u.
fn sigmoid(u: f32) -> f32 {
    1.0 / (1.0 + libm::expf(u))
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sample {
    h_km: f32,
    north_mps: f32,
    east_mps: f32,
    weight: f32,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Bin {
    sum_h_km: f32,
    sum_north: f32,
    sum_east: f32,
    count: u32,
    start_time_s: f32,
}

impl Bin {
    fn mean(&self) -> Option<Sample> {
        if self.count == 0 {
            return None;
        }
        let n = self.count as f32;
        Some(Sample {
            h_km: self.sum_h_km / n,
            north_mps: self.sum_north / n,
            east_mps: self.sum_east / n,
            weight: n,
        })
    }
}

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

/// Solve the 3×3 symmetric positive-definite system a·x = b by Cholesky; `None` if not SPD.
#[allow(clippy::needless_range_loop)]
fn solve_spd3(a: &[[f32; 3]; 3], b: &[f32; 3]) -> Option<[f32; 3]> {
    let mut l = [[0.0f32; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i][i] = libm::sqrtf(s);
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut z = [0.0f32; 3];
    for i in 0..3 {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * z[k];
        }
        z[i] = s / l[i][i];
    }
    let mut x = [0.0f32; 3];
    for i in (0..3).rev() {
        let mut s = z[i];
        for k in (i + 1)..3 {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

fn clamp3(p: [f32; 3], lo: &[f32; 3], hi: &[f32; 3]) -> [f32; 3] {
    [
        p[0].clamp(lo[0], hi[0]),
        p[1].clamp(lo[1], hi[1]),
        p[2].clamp(lo[2], hi[2]),
    ]
}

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

/// Collects (altitude, wind) samples during the descent and refits 13.33 at the update times.
///
/// First step: nothing is predicted until a fit has succeeded at an update time
/// ([`WindPredictor::predict`] and [`WindPredictor::fit`] return `None`).
/// Non-finite inputs and times going backwards are refused and counted.
#[derive(Debug, Clone)]
pub struct WindPredictor {
    params: WindPredictorParams,
    history: Vec<Sample, HISTORY_CAPACITY>,
    bin: Bin,
    bin_length_s: f32,
    last_push_time_s: Option<f32>,
    next_update: usize,
    fit: Option<LogisticFit>,
    updates_done: u32,
    failed_fits: u32,
    rejected: u32,
}

impl WindPredictor {
    /// Build the predictor, checking the parameters first.
    pub fn new(params: &WindPredictorParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self {
            params: params.clone(),
            history: Vec::new(),
            bin: Bin::default(),
            bin_length_s: params.sample_interval_s,
            last_push_time_s: None,
            next_update: 0,
            fit: None,
            updates_done: 0,
            failed_fits: 0,
            rejected: 0,
        })
    }

    /// Back to the state right after [`WindPredictor::new`].
    pub fn reset(&mut self) {
        self.history.clear();
        self.bin = Bin::default();
        self.bin_length_s = self.params.sample_interval_s;
        self.last_push_time_s = None;
        self.next_update = 0;
        self.fit = None;
        self.updates_done = 0;
        self.failed_fits = 0;
        self.rejected = 0;
    }

    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &WindPredictorParams {
        &self.params
    }

    /// Add a sample: `altitude_m` [m] above the surface, `time_s` [s] (non-decreasing),
    /// `wind_ne_mps` [m/s] North and East wind (the filtered estimate). `false` if refused.
    pub fn push(&mut self, altitude_m: f32, time_s: f32, wind_ne_mps: [f32; 2]) -> bool {
        let finite = altitude_m.is_finite() && time_s.is_finite() && wind_ne_mps.iter().all(|v| v.is_finite());
        if !finite || self.last_push_time_s.is_some_and(|t| time_s < t) {
            self.rejected = self.rejected.saturating_add(1);
            return false;
        }
        self.last_push_time_s = Some(time_s);
        if self.bin.count > 0 && time_s - self.bin.start_time_s >= self.bin_length_s {
            self.flush_bin();
        }
        if self.bin.count == 0 {
            self.bin.start_time_s = time_s;
        }
        self.bin.sum_h_km += altitude_m * 1e-3;
        self.bin.sum_north += wind_ne_mps[0];
        self.bin.sum_east += wind_ne_mps[1];
        self.bin.count = self.bin.count.saturating_add(1);
        true
    }

    fn flush_bin(&mut self) {
        let Some(s) = self.bin.mean() else {
            return;
        };
        self.bin = Bin::default();
        if self.history.is_full() {
            self.compact();
        }
        // Not full after compaction; a failed push would only drop this sample.
        let _ = self.history.push(s);
    }

    /// Merge adjacent pairs (weighted means) and double the bin length.
    fn compact(&mut self) {
        let n = self.history.len() / 2;
        for i in 0..n {
            let (Some(&a), Some(&b)) = (self.history.get(2 * i), self.history.get(2 * i + 1)) else {
                break;
            };
            let w = a.weight + b.weight;
            let m = if w > 0.0 {
                Sample {
                    h_km: (a.h_km * a.weight + b.h_km * b.weight) / w,
                    north_mps: (a.north_mps * a.weight + b.north_mps * b.weight) / w,
                    east_mps: (a.east_mps * a.weight + b.east_mps * b.weight) / w,
                    weight: w,
                }
            } else {
                a
            };
            if let Some(slot) = self.history.get_mut(i) {
                *slot = m;
            }
        }
        let odd = self.history.len() % 2 == 1;
        let last = self.history.last().copied();
        self.history.truncate(n);
        if let (true, Some(l)) = (odd, last) {
            let _ = self.history.push(l);
        }
        self.bin_length_s *= 2.0;
    }

    /// Refit if `time_s` [s] has reached the next update time (several passed at once give one
    /// fit). `true` when a new fit was accepted.
    pub fn update(&mut self, time_s: f32) -> bool {
        if !time_s.is_finite() {
            return false;
        }
        let mut due = false;
        while let Some(&t) = self.params.update_times_s.get(self.next_update) {
            if time_s < t {
                break;
            }
            self.next_update += 1;
            due = true;
        }
        due && self.fit_now(time_s)
    }

    /// Refit now with all the data so far (as at an update time). `true` when accepted; when
    /// refused (too few samples, residual too large) the previous fit stays.
    pub fn fit_now(&mut self, time_s: f32) -> bool {
        let mut h = [0.0f32; FIT_CAPACITY];
        let mut north = [0.0f32; FIT_CAPACITY];
        let mut east = [0.0f32; FIT_CAPACITY];
        let mut n = 0usize;
        for s in self.history.iter().copied().chain(self.bin.mean()) {
            if let (Some(hh), Some(nn), Some(ee)) = (h.get_mut(n), north.get_mut(n), east.get_mut(n)) {
                (*hh, *nn, *ee) = (s.h_km, s.north_mps, s.east_mps);
                n += 1;
            }
        }
        if n < self.params.min_samples as usize || n == 0 {
            self.failed_fits = self.failed_fits.saturating_add(1);
            return false;
        }
        let (h, north, east) = (&h[..n], &north[..n], &east[..n]);
        // Direction of the mean wind vector.
        let sum_n: f32 = north.iter().sum();
        let sum_e: f32 = east.iter().sum();
        let theta = if libm::hypotf(sum_n, sum_e) > 1e-6 * n as f32 {
            libm::atan2f(sum_e, sum_n)
        } else {
            0.0
        };
        let (st, ct) = (libm::sinf(theta), libm::cosf(theta));
        let mut along = [0.0f32; FIT_CAPACITY];
        let mut cross_sq = 0.0f32;
        for ((a, &nn), &ee) in along.iter_mut().zip(north).zip(east) {
            *a = nn * ct + ee * st;
            let c = -nn * st + ee * ct;
            cross_sq += c * c;
        }
        let along = &along[..n];
        let (lo, hi) = (self.params.lower(), self.params.upper());
        let Some((p, cost, iterations)) = fit_logistic(h, along, &lo, &hi, self.params.max_iterations) else {
            self.failed_fits = self.failed_fits.saturating_add(1);
            return false;
        };
        let nf = n as f32;
        let residual = libm::sqrtf((cost + cross_sq) / nf);
        if !(residual.is_finite() && residual <= self.params.max_residual_rms_mps) {
            self.failed_fits = self.failed_fits.saturating_add(1);
            return false;
        }
        self.updates_done = self.updates_done.saturating_add(1);
        self.fit = Some(LogisticFit {
            a1_mps: p[0],
            a2_km: p[1],
            a3_km: p[2],
            direction_rad: theta,
            residual_rms_mps: residual,
            cross_residual_rms_mps: libm::sqrtf(cross_sq / nf),
            samples_used: n as u32,
            iterations,
            fit_time_s: time_s,
            updates_done: self.updates_done,
        });
        true
    }

    /// [m/s] predicted North and East wind at `altitude_m` [m] from the last accepted fit;
    /// `None` before the first fit or for a non-finite altitude.
    #[must_use]
    pub fn predict(&self, altitude_m: f32) -> Option<[f32; 2]> {
        let f = self.fit?;
        let w = logistic_wind_mps(f.a1_mps, f.a2_km, f.a3_km, altitude_m);
        w.is_finite()
            .then(|| [w * libm::cosf(f.direction_rad), w * libm::sinf(f.direction_rad)])
    }

    /// The last accepted fit, `None` before the first.
    #[must_use]
    pub fn fit(&self) -> Option<LogisticFit> {
        self.fit
    }

    /// Accepted fits since `new`/`reset`.
    #[must_use]
    pub fn updates_done(&self) -> u32 {
        self.updates_done
    }

    /// Fits refused since `new`/`reset` (too few samples, residual too large).
    #[must_use]
    pub fn failed_fits(&self) -> u32 {
        self.failed_fits
    }

    /// Pushes refused since `new`/`reset` (non-finite, time going backwards).
    #[must_use]
    pub fn rejected_count(&self) -> u32 {
        self.rejected
    }

    /// Samples in the history (closed bins), at most [`HISTORY_CAPACITY`].
    #[must_use]
    pub fn samples_stored(&self) -> usize {
        self.history.len()
    }

    /// [s] current averaging-bin length (doubles at each compaction of the history).
    #[must_use]
    pub fn bin_length_s(&self) -> f32 {
        self.bin_length_s
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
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
}
