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
//! Spread over ticks: a whole fit is ≈ 390 passes over up to 257 samples (one `expf` per
//! sample and pass), 4.2–4.5 M instructions on a Cortex-M4F, several 10 ms ticks. In flight
//! ([`WindPredictor::step_fit`]) the update snapshots the fit data (altitudes, along- and
//! cross-wind components, θ) into a fixed-size job, which then does at most
//! [`FIT_EVALUATIONS_PER_STEP`] sample evaluations per tick (two passes over 257 samples;
//! ≤ 196 ticks, under 2 s, with the defaults) and publishes the fit when done. The job is
//! the same arithmetic in the same order as a fit in one go ([`WindPredictor::fit_now`]),
//! so both give the same parameters, bit for bit.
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
    /// \[s\] times Tf at which the profile is refitted (§13.1.4), strictly increasing, each ≥ 0,
    /// at most 16. Default [300, 650, 1100, 1650, 2200, 3000].
    pub update_times_s: Vec<f32, MAX_UPDATE_TIMES>,
    /// [m/s] lower bound of a1. Thesis 15, range [−1000, 1000].
    pub a1_min_mps: f32,
    /// [m/s] upper bound of a1. Thesis 35, range [a1_min, 1000].
    pub a1_max_mps: f32,
    /// \[km\] lower bound of a2. Thesis 20, range [−100, 1000].
    pub a2_min_km: f32,
    /// \[km\] upper bound of a2. Thesis 38, range [a2_min, 1000].
    pub a2_max_km: f32,
    /// \[km\] lower bound of a3. Thesis 1, range (0, 1000].
    pub a3_min_km: f32,
    /// \[km\] upper bound of a3. Thesis 11, range [a3_min, 1000].
    pub a3_max_km: f32,
    /// \[s\] initial length of the averaging bins of the history. Default 5, range (0, 3600].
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
    /// \[km\] a2 of 13.33 (altitude of half speed), within its bounds.
    pub a2_km: f32,
    /// \[km\] a3 of 13.33 (altitude scale), within its bounds.
    pub a3_km: f32,
    /// \[rad\] direction the wind blows towards, from North towards East, in (−π, π].
    pub direction_rad: f32,
    /// [m/s] RMS over the samples of |w_sample − w_fit| (horizontal vector residual).
    pub residual_rms_mps: f32,
    /// [m/s] RMS of the sample winds across `direction_rad` (part of `residual_rms_mps`).
    pub cross_residual_rms_mps: f32,
    /// Samples the fit used.
    pub samples_used: u32,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: u32,
    /// \[s\] time of the data of this fit: the tick at which its update time was reached (for
    /// an update queued behind a running fit job, the tick its own job started).
    pub fit_time_s: f32,
    /// \[s\] time at which the fit was finished and published: `fit_time_s` for a blocking fit
    /// ([`WindPredictor::fit_now`]), up to a few seconds later for an incremental one
    /// ([`WindPredictor::step_fit`], [`FIT_EVALUATIONS_PER_STEP`]).
    pub completed_time_s: f32,
    /// Accepted fits so far, this one included.
    pub updates_done: u32,
}

/// Wind speed of the profile 13.33 at `altitude_m` \[m\]: a1 / (1 + exp((a2 − h) / a3)), h, a2,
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

/// Work units of one Levenberg–Marquardt step outside the passes over the samples (the
/// damped 3×3 system and its Cholesky solve), in sample evaluations: about the arithmetic of
/// a few evaluations of 13.33 and its Jacobian.
const SOLVE_WORK: u32 = 4;

/// Most work a fit job does per call of [`WindPredictor::step_fit`], in sample evaluations
/// (one evaluation = one sample through 13.33, i.e. one `expf`; an LM solve counts
/// `SOLVE_WORK` = 4): two passes over a full fit data set (2 × 257).
///
/// The call that starts a job counts its snapshot too, one unit per sample copied.
///
/// Ticks per fit: n units for the snapshot, n·(2·12² + 1) evaluations for the grid start
/// and the first normal equations, then per LM iteration n for the trial cost and, when the
/// step is accepted, n for the new normal equations, plus 4 for the solve (and 4 for the
/// check that ends the fit at the iteration limit). With n = 257 samples and the default 50
/// iterations that is at most 257·290 + 50·518 + 4 = 100 434 units, 196 calls: under 2 s at
/// the 100 Hz tick (at `max_iterations` = 1000, the largest allowed, 1153 calls, under 12 s).
/// Update times are minutes apart (§13.1.4).
pub const FIT_EVALUATIONS_PER_STEP: u32 = 2 * FIT_CAPACITY as u32;

// The snapshot of a full data set and one solve fit in the budget of the call that starts a job.
const _: () = assert!(FIT_EVALUATIONS_PER_STEP >= FIT_CAPACITY as u32 + SOLVE_WORK);

/// A solution of the bounded fit: (a1, a2, a3), cost Σr², LM iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Solution {
    p: [f32; 3],
    cost: f32,
    iterations: u32,
}

/// What a pass over the samples accumulates.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PassKind {
    /// Σ y·s and Σ s² at (a2, a3) = (p[1], p[2]) of grid point `grid_point`: its a1.
    GridSums,
    /// Σ r² at p, grid point `grid_point` with its a1.
    GridCost,
    /// Σ r², JᵀJ and Jᵀr at p (start of LM, or after an accepted step).
    Normal,
    /// Σ r² at the trial point p of an LM step.
    Trial,
}

/// Where a fit job is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// No job.
    Idle,
    /// A pass over the samples at `pass_p`, done up to `next_sample`.
    Pass(PassKind),
    /// Ready for the next LM iteration (damped system, solve, trial point).
    Iterate,
    /// Finished: the solution, `None` when no grid point had a finite cost.
    Done(Option<Solution>),
}

/// Sums of a pass; all start at 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sums {
    /// Σ r² (cost passes), Σ y·s (grid sums).
    first: f32,
    /// Σ s² (grid sums).
    s_sq: f32,
    /// JᵀJ, upper triangle (normal equations).
    jtj: [[f32; 3]; 3],
    /// Jᵀr (normal equations).
    jtr: [f32; 3],
}

/// The bounded least-squares fit of 13.33 (grid start over (a2, a3) with a1 in closed form,
/// then projected Levenberg–Marquardt) as a resumable job over a snapshot of the data:
/// [`FitJob::advance`] does at most a given number of sample evaluations and stops, in the
/// middle of a pass if need be, and the next call carries on. The arithmetic and its order
/// are those of a fit in one go, so the result does not depend on how the work is split.
/// Fixed size: the snapshot is 2 × 257 floats.
#[derive(Debug, Clone)]
struct FitJob {
    /// \[km\] altitudes of the samples (first `n`).
    h_km: [f32; FIT_CAPACITY],
    /// [m/s] wind along the fitted direction (first `n`).
    y_mps: [f32; FIT_CAPACITY],
    /// Samples in the snapshot (≤ 257).
    n: usize,
    /// Bounds of (a1 [m/s], a2 \[km\], a3 \[km\]) and the LM iteration limit (§13.1.4).
    lo: [f32; 3],
    hi: [f32; 3],
    max_iterations: u32,
    stage: Stage,
    /// Point of the pass in progress (GridSums: only a2, a3).
    pass_p: [f32; 3],
    next_sample: usize,
    sums: Sums,
    /// Grid point (i2·12 + i3) of the grid passes.
    grid_point: usize,
    best: Option<([f32; 3], f32)>,
    /// LM state: point, its cost, JᵀJ, Jᵀr, damping, iterations so far.
    p: [f32; 3],
    cost: f32,
    jtj: [[f32; 3]; 3],
    jtr: [f32; 3],
    lambda: f32,
    iterations: u32,
    /// The Normal pass in progress ends the fit (the step before it was small).
    stop_after_normal: bool,
}

impl FitJob {
    const fn new() -> Self {
        Self {
            h_km: [0.0; FIT_CAPACITY],
            y_mps: [0.0; FIT_CAPACITY],
            n: 0,
            lo: [0.0; 3],
            hi: [0.0; 3],
            max_iterations: 0,
            stage: Stage::Idle,
            pass_p: [0.0; 3],
            next_sample: 0,
            sums: Sums {
                first: 0.0,
                s_sq: 0.0,
                jtj: [[0.0; 3]; 3],
                jtr: [0.0; 3],
            },
            grid_point: 0,
            best: None,
            p: [0.0; 3],
            cost: 0.0,
            jtj: [[0.0; 3]; 3],
            jtr: [0.0; 3],
            lambda: 0.0,
            iterations: 0,
            stop_after_normal: false,
        }
    }

    /// Start on the first `n` samples already in `h_km` and `y_mps` (n ≥ 1). Bounds must be
    /// valid (lo ≤ hi, a3 lo > 0).
    fn start(&mut self, n: usize, lo: [f32; 3], hi: [f32; 3], max_iterations: u32) {
        self.n = n.min(FIT_CAPACITY);
        self.lo = lo;
        self.hi = hi;
        self.max_iterations = max_iterations;
        self.best = None;
        self.iterations = 0;
        self.stop_after_normal = false;
        self.grid_point = 0;
        if self.n == 0 {
            self.stage = Stage::Done(None);
            return;
        }
        self.begin_grid_point();
    }

    fn is_running(&self) -> bool {
        matches!(self.stage, Stage::Pass(_) | Stage::Iterate)
    }

    fn begin_pass(&mut self, kind: PassKind, p: [f32; 3]) {
        self.stage = Stage::Pass(kind);
        self.pass_p = p;
        self.next_sample = 0;
        self.sums = Sums::default();
    }

    /// (a2, a3) of grid point `grid_point`: the 12 × 12 grid over the box, bounds included.
    fn begin_grid_point(&mut self) {
        let (lo, hi) = (&self.lo, &self.hi);
        let step = |i: usize, k: usize| lo[k] + (hi[k] - lo[k]) * i as f32 / (GRID_POINTS - 1) as f32;
        let (i2, i3) = (self.grid_point / GRID_POINTS, self.grid_point % GRID_POINTS);
        let p = [0.0, step(i2, 1), step(i3, 2)];
        self.begin_pass(PassKind::GridSums, p);
    }

    /// Do at most `budget` units of work (sample evaluations; an LM solve is `SOLVE_WORK`),
    /// stopping in the middle of a pass if need be. Returns the units done: ≤ `budget`, and
    /// > 0 while running (a budget below `SOLVE_WORK` counts as `SOLVE_WORK`).
    fn advance(&mut self, budget: u32) -> u32 {
        let budget = budget.max(SOLVE_WORK);
        let mut used = 0u32;
        loop {
            match self.stage {
                Stage::Pass(kind) => {
                    let left = (budget - used) as usize;
                    let end = self.n.min(self.next_sample.saturating_add(left));
                    self.accumulate(kind, end);
                    used += (end - self.next_sample.min(end)) as u32;
                    self.next_sample = end;
                    if end < self.n {
                        return used;
                    }
                    self.finish_pass(kind);
                }
                Stage::Iterate => {
                    if budget - used < SOLVE_WORK {
                        return used;
                    }
                    used += SOLVE_WORK;
                    self.iterate();
                }
                Stage::Idle | Stage::Done(_) => return used,
            }
        }
    }

    /// Samples `next_sample..end` of the pass in progress, in order (the same sums as a pass
    /// in one go: f32 additions in the same sequence).
    fn accumulate(&mut self, kind: PassKind, end: usize) {
        let range = self.next_sample.min(end)..end;
        let (Some(hs), Some(ys)) = (self.h_km.get(range.clone()), self.y_mps.get(range)) else {
            return;
        };
        let [a1, a2, a3] = self.pass_p;
        let s = &mut self.sums;
        match kind {
            PassKind::GridSums => {
                for (&h, &yi) in hs.iter().zip(ys) {
                    let sg = sigmoid((a2 - h) / a3);
                    s.first += yi * sg;
                    s.s_sq += sg * sg;
                }
            }
            PassKind::GridCost | PassKind::Trial => {
                for (&h, &yi) in hs.iter().zip(ys) {
                    let r = yi - a1 * sigmoid((a2 - h) / a3);
                    s.first += r * r;
                }
            }
            PassKind::Normal => {
                for (&h, &yi) in hs.iter().zip(ys) {
                    let u = (a2 - h) / a3;
                    let sg = sigmoid(u);
                    let ds = sg * (1.0 - sg);
                    let r = yi - a1 * sg;
                    // ∂w/∂a1 = s, ∂w/∂a2 = −a1 s(1−s)/a3, ∂w/∂a3 = a1 s(1−s) u / a3.
                    let j = [sg, -a1 * ds / a3, a1 * ds * u / a3];
                    s.first += r * r;
                    for i in 0..3 {
                        s.jtr[i] += j[i] * r;
                        for k in i..3 {
                            s.jtj[i][k] += j[i] * j[k];
                        }
                    }
                }
            }
        }
    }

    /// A pass is complete: take its sums and set up what follows.
    fn finish_pass(&mut self, kind: PassKind) {
        let sums = self.sums;
        match kind {
            PassKind::GridSums => {
                // a1 = clamp(Σ y s / Σ s²): 13.33 is linear in a1.
                let (lo, hi) = (&self.lo, &self.hi);
                let a1 = if sums.s_sq > 1e-12 {
                    sums.first / sums.s_sq
                } else {
                    0.5 * (lo[0] + hi[0])
                };
                let p = clamp3([a1, self.pass_p[1], self.pass_p[2]], lo, hi);
                self.begin_pass(PassKind::GridCost, p);
            }
            PassKind::GridCost => {
                let c = sums.first;
                if c.is_finite() && self.best.is_none_or(|(_, bc)| c < bc) {
                    self.best = Some((self.pass_p, c));
                }
                self.grid_point += 1;
                if self.grid_point < GRID_POINTS * GRID_POINTS {
                    self.begin_grid_point();
                } else if let Some((p, _)) = self.best {
                    self.p = p;
                    self.lambda = 1e-3;
                    self.iterations = 0;
                    self.stop_after_normal = false;
                    self.begin_pass(PassKind::Normal, p);
                } else {
                    self.stage = Stage::Done(None);
                }
            }
            PassKind::Normal => {
                self.cost = sums.first;
                // JᵀJ symmetric: the lower triangle is the upper one (the same products).
                let mut jtj = sums.jtj;
                (jtj[1][0], jtj[2][0], jtj[2][1]) = (jtj[0][1], jtj[0][2], jtj[1][2]);
                self.jtj = jtj;
                self.jtr = sums.jtr;
                self.stage = if self.stop_after_normal {
                    Stage::Done(Some(self.solution()))
                } else {
                    Stage::Iterate
                };
            }
            PassKind::Trial => {
                let c_new = sums.first;
                let (p, p_new, cost) = (self.p, self.pass_p, self.cost);
                if c_new.is_finite() && c_new < cost {
                    let small_step = (0..3).all(|i| (p_new[i] - p[i]).abs() <= 1e-6 * (1.0 + p[i].abs()));
                    let small_gain = cost - c_new <= 1e-7 * cost;
                    self.p = p_new;
                    self.lambda = (self.lambda * 0.3).max(1e-9);
                    self.stop_after_normal = small_step || small_gain;
                    self.begin_pass(PassKind::Normal, p_new);
                } else {
                    self.lambda *= 10.0;
                    self.stage = if self.lambda > 1e8 {
                        Stage::Done(Some(self.solution()))
                    } else {
                        Stage::Iterate
                    };
                }
            }
        }
    }

    fn solution(&self) -> Solution {
        Solution {
            p: self.p,
            cost: self.cost,
            iterations: self.iterations,
        }
    }

    /// One projected LM iteration up to its trial point: parameters held at a bound by the
    /// gradient are frozen (the descent direction is +Jᵀr), the damped normal equations
    /// (JᵀJ + λ diag JᵀJ) δ = Jᵀr are solved and p + δ is clipped to the box.
    fn iterate(&mut self) {
        if self.iterations >= self.max_iterations {
            self.stage = Stage::Done(Some(self.solution()));
            return;
        }
        self.iterations += 1;
        let (p, lo, hi, jtj, jtr) = (&self.p, &self.lo, &self.hi, &self.jtj, &self.jtr);
        let frozen = |i: usize| (p[i] >= hi[i] && jtr[i] > 0.0) || (p[i] <= lo[i] && jtr[i] < 0.0) || hi[i] <= lo[i];
        let mut a = [[0.0f32; 3]; 3];
        let mut b = [0.0f32; 3];
        for i in 0..3 {
            if frozen(i) {
                a[i][i] = 1.0;
                continue;
            }
            b[i] = jtr[i];
            for k in 0..3 {
                if !frozen(k) {
                    a[i][k] = jtj[i][k];
                }
            }
            a[i][i] += self.lambda * jtj[i][i].max(1e-9);
        }
        if b.iter().all(|v| *v == 0.0) {
            self.stage = Stage::Done(Some(self.solution()));
            return;
        }
        let Some(delta) = solve_spd3(&a, &b) else {
            self.lambda *= 10.0;
            self.stage = if self.lambda > 1e8 {
                Stage::Done(Some(self.solution()))
            } else {
                Stage::Iterate
            };
            return;
        };
        let p_new = clamp3([p[0] + delta[0], p[1] + delta[1], p[2] + delta[2]], lo, hi);
        self.begin_pass(PassKind::Trial, p_new);
    }
}

/// Data of the fit job in progress that the publication needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct JobSnapshot {
    time_s: f32,
    direction_rad: f32,
    cross_sq: f32,
}

/// Collects (altitude, wind) samples during the descent and refits 13.33 at the update times.
///
/// First step: nothing is predicted until a fit has succeeded at an update time
/// ([`WindPredictor::predict`] and [`WindPredictor::fit`] return `None`).
/// Non-finite inputs and times going backwards are refused and counted.
///
/// Two ways to refit. In flight, [`WindPredictor::step_fit`] at every tick: at an update
/// time it snapshots the data and starts a fit job, which then does at most
/// [`FIT_EVALUATIONS_PER_STEP`] sample evaluations per call and publishes the fit when it
/// is done (a few hundred ticks at most). For tests and tools, [`WindPredictor::update`] and
/// [`WindPredictor::fit_now`] do the whole fit in the call. Both give the same fit for the
/// same data, bit for bit.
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
    job: FitJob,
    snapshot: JobSnapshot,
    /// An update time was reached while a job was running: refit once it is done.
    update_pending: bool,
    last_step_work: u32,
}

impl WindPredictor {
    /// Build the predictor, checking the parameters first.
    pub fn new(params: &WindPredictorParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::with_checked_params(params))
    }

    /// [`WindPredictor::new`] for parameters already checked (part of a validated
    /// [`crate::FswConfig`]).
    #[inline(always)]
    pub(crate) fn with_checked_params(params: &WindPredictorParams) -> Self {
        Self {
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
            job: FitJob::new(),
            snapshot: JobSnapshot::default(),
            update_pending: false,
            last_step_work: 0,
        }
    }

    /// Back to the state right after [`WindPredictor::new`] (a fit job in progress is dropped).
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
        self.job.stage = Stage::Idle;
        self.snapshot = JobSnapshot::default();
        self.update_pending = false;
        self.last_step_work = 0;
    }
    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &WindPredictorParams {
        &self.params
    }

    /// Add a sample: `altitude_m` \[m\] above the surface, `time_s` \[s\] (non-decreasing),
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

    /// Consume the update times reached at `time_s` \[s\]; `true` if there was one (several
    /// passed at once count as one).
    fn take_due_updates(&mut self, time_s: f32) -> bool {
        let mut due = false;
        while let Some(&t) = self.params.update_times_s.get(self.next_update) {
            if time_s < t {
                break;
            }
            self.next_update += 1;
            due = true;
        }
        due
    }

    /// Blocking: refit in this call if `time_s` \[s\] has reached the next update time
    /// (several passed at once give one fit), as [`WindPredictor::fit_now`]. `true` when a
    /// new fit was accepted. For tests and tools; the flight software calls
    /// [`WindPredictor::step_fit`], which spreads the same fit over ticks.
    pub fn update(&mut self, time_s: f32) -> bool {
        if !time_s.is_finite() {
            return false;
        }
        self.take_due_updates(time_s) && self.fit_now(time_s)
    }

    /// Incremental refit (§13.1.4), to be called at every tick with its time `time_s` \[s\].
    ///
    /// * When `time_s` reaches the next update time (several passed at once count as one)
    ///   and no fit job is running, the data so far are copied into the job (the snapshot)
    ///   and the job starts; too few samples refuse the fit at once.
    /// * A job does at most [`FIT_EVALUATIONS_PER_STEP`] units of work per call (sample
    ///   evaluations and the snapshot, counted, never timed: the same ticks on every target), see
    ///   [`WindPredictor::last_step_work`]. When it is done the fit is accepted or refused
    ///   as in [`WindPredictor::fit_now`] and published: `fit_time_s` is the time of the
    ///   snapshot, `completed_time_s` that of this call.
    /// * An update time reached while a job is running does not interrupt it: the update is
    ///   queued (several are merged into one) and its job starts at the first call after the
    ///   running one is done, with the data at that call. No update is lost and every job
    ///   finishes, however close the update times are.
    ///
    /// `true` when a new fit was accepted in this call. A non-finite `time_s` does nothing.
    pub fn step_fit(&mut self, time_s: f32) -> bool {
        self.last_step_work = 0;
        if !time_s.is_finite() {
            return false;
        }
        if self.take_due_updates(time_s) {
            self.update_pending = true;
        }
        if !self.job.is_running() && self.update_pending {
            self.update_pending = false;
            let started = self.start_job(time_s);
            // The snapshot counts one unit per sample copied (at most 257: the budget
            // holds it and more, see the assertion at FIT_EVALUATIONS_PER_STEP).
            self.last_step_work = self.job.n as u32;
            if !started {
                return false;
            }
        }
        if !self.job.is_running() {
            return false;
        }
        let budget = FIT_EVALUATIONS_PER_STEP.saturating_sub(self.last_step_work);
        self.last_step_work += self.job.advance(budget);
        self.conclude_job(time_s)
    }

    /// Blocking: refit now with all the data so far (as at an update time), the whole fit
    /// in this call (up to ≈ 390 passes over 257 samples: milliseconds on a PC, tens of
    /// milliseconds on a microcontroller). `true` when accepted; when refused (too few
    /// samples, residual too large) the previous fit stays. A job of
    /// [`WindPredictor::step_fit`] in progress, and an update queued behind it, are dropped:
    /// this fit has data at least as fresh.
    pub fn fit_now(&mut self, time_s: f32) -> bool {
        self.update_pending = false;
        if !self.start_job(time_s) {
            return false;
        }
        let _ = self.job.advance(u32::MAX);
        self.conclude_job(time_s)
    }

    /// Snapshot the data (history and open bin) into the job and start it: direction θ of
    /// the mean wind vector, the along-θ component (fitted) and the squared cross component
    /// (part of the residual). `false`, counted as a failed fit, with too few samples.
    fn start_job(&mut self, time_s: f32) -> bool {
        self.job.stage = Stage::Idle;
        // First sweep: altitudes and the sums of the wind vectors. The sums start at −0.0,
        // the neutral element of f32 addition (as `Iterator::sum`).
        let (mut sum_n, mut sum_e) = (-0.0f32, -0.0f32);
        let mut n = 0usize;
        for s in self.history.iter().copied().chain(self.bin.mean()) {
            if let Some(h) = self.job.h_km.get_mut(n) {
                *h = s.h_km;
                sum_n += s.north_mps;
                sum_e += s.east_mps;
                n += 1;
            }
        }
        self.job.n = n;
        if n < self.params.min_samples as usize || n == 0 {
            self.failed_fits = self.failed_fits.saturating_add(1);
            return false;
        }
        // Direction of the mean wind vector.
        let theta = if libm::hypotf(sum_n, sum_e) > 1e-6 * n as f32 {
            libm::atan2f(sum_e, sum_n)
        } else {
            0.0
        };
        let (st, ct) = (libm::sinf(theta), libm::cosf(theta));
        // Second sweep (the history has not changed): along and across θ.
        let mut cross_sq = 0.0f32;
        for (y, s) in self
            .job
            .y_mps
            .iter_mut()
            .zip(self.history.iter().copied().chain(self.bin.mean()))
        {
            let (nn, ee) = (s.north_mps, s.east_mps);
            *y = nn * ct + ee * st;
            let c = -nn * st + ee * ct;
            cross_sq += c * c;
        }
        self.snapshot = JobSnapshot {
            time_s,
            direction_rad: theta,
            cross_sq,
        };
        self.job
            .start(n, self.params.lower(), self.params.upper(), self.params.max_iterations);
        true
    }

    /// If the job is done: accept (publish) or refuse its fit, and go idle. `true` when a
    /// fit was accepted.
    fn conclude_job(&mut self, time_s: f32) -> bool {
        let Stage::Done(solution) = self.job.stage else {
            return false;
        };
        self.job.stage = Stage::Idle;
        let Some(Solution { p, cost, iterations }) = solution else {
            self.failed_fits = self.failed_fits.saturating_add(1);
            return false;
        };
        let nf = self.job.n as f32;
        let JobSnapshot {
            time_s: fit_time_s,
            direction_rad,
            cross_sq,
        } = self.snapshot;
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
            direction_rad,
            residual_rms_mps: residual,
            cross_residual_rms_mps: libm::sqrtf(cross_sq / nf),
            samples_used: self.job.n as u32,
            iterations,
            fit_time_s,
            completed_time_s: time_s,
            updates_done: self.updates_done,
        });
        true
    }

    /// `true` while a fit job of [`WindPredictor::step_fit`] is running (its fit not yet
    /// published).
    #[must_use]
    pub fn fit_in_progress(&self) -> bool {
        self.job.is_running()
    }

    /// `true` when an update time was reached during the running job and waits for it.
    #[must_use]
    pub fn update_pending(&self) -> bool {
        self.update_pending
    }

    /// Work done by the fit job in the last [`WindPredictor::step_fit`] call, in sample
    /// evaluations (an LM solve counts 4, the snapshot one per sample copied), at most
    /// [`FIT_EVALUATIONS_PER_STEP`].
    #[must_use]
    pub fn last_step_work(&self) -> u32 {
        self.last_step_work
    }
    /// [m/s] predicted North and East wind at `altitude_m` \[m\] from the last accepted fit;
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

    /// \[s\] current averaging-bin length (doubles at each compaction of the history).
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
    fn fit_logistic(
        h_km: &[f32],
        y: &[f32],
        lo: &[f32; 3],
        hi: &[f32; 3],
        max_iter: u32,
    ) -> Option<([f32; 3], f32, u32)> {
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
                    std::println!(
                        "case {case}: n {n}, {iterations} iterations, {work} units, {calls} calls of {budget}"
                    );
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
    fn descend(
        ticks: u32,
        mut on_tick: impl FnMut(u32, f32, &mut [&mut WindPredictor]),
        preds: &mut [&mut WindPredictor],
    ) {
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
}
