//! The resumable Levenberg–Marquardt fit of profile 13.33: a job that a call of
//! [`super::WindPredictor::step_fit`] advances by a bounded amount of work.

use super::*;

/// Solve the 3×3 symmetric positive-definite system a·x = b by Cholesky; `None` if not SPD.
#[allow(clippy::needless_range_loop)]
pub(super) fn solve_spd3(a: &[[f32; 3]; 3], b: &[f32; 3]) -> Option<[f32; 3]> {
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

pub(super) fn clamp3(p: [f32; 3], lo: &[f32; 3], hi: &[f32; 3]) -> [f32; 3] {
    [
        p[0].clamp(lo[0], hi[0]),
        p[1].clamp(lo[1], hi[1]),
        p[2].clamp(lo[2], hi[2]),
    ]
}

/// Work units of one Levenberg–Marquardt step outside the passes over the samples (the
/// damped 3×3 system and its Cholesky solve), in sample evaluations: about the arithmetic of
/// a few evaluations of 13.33 and its Jacobian.
pub(super) const SOLVE_WORK: u32 = 4;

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
pub(super) struct Solution {
    pub(super) p: [f32; 3],
    pub(super) cost: f32,
    pub(super) iterations: u32,
}

/// What a pass over the samples accumulates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum PassKind {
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
pub(super) enum Stage {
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
pub(super) struct Sums {
    /// Σ r² (cost passes), Σ y·s (grid sums).
    pub(super) first: f32,
    /// Σ s² (grid sums).
    pub(super) s_sq: f32,
    /// JᵀJ, upper triangle (normal equations).
    pub(super) jtj: [[f32; 3]; 3],
    /// Jᵀr (normal equations).
    pub(super) jtr: [f32; 3],
}

/// The bounded least-squares fit of 13.33 (grid start over (a2, a3) with a1 in closed form,
/// then projected Levenberg–Marquardt) as a resumable job over a snapshot of the data:
/// [`FitJob::advance`] does at most a given number of sample evaluations and stops, in the
/// middle of a pass if need be, and the next call carries on. The arithmetic and its order
/// are those of a fit in one go, so the result does not depend on how the work is split.
/// Fixed size: the snapshot is 2 × 257 floats.
#[derive(Debug, Clone)]
pub(super) struct FitJob {
    /// \[km\] altitudes of the samples (first `n`).
    pub(super) h_km: [f32; FIT_CAPACITY],
    /// [m/s] wind along the fitted direction (first `n`).
    pub(super) y_mps: [f32; FIT_CAPACITY],
    /// Samples in the snapshot (≤ 257).
    pub(super) n: usize,
    /// Bounds of (a1 [m/s], a2 \[km\], a3 \[km\]) and the LM iteration limit (§13.1.4).
    pub(super) lo: [f32; 3],
    pub(super) hi: [f32; 3],
    pub(super) max_iterations: u32,
    pub(super) stage: Stage,
    /// Point of the pass in progress (GridSums: only a2, a3).
    pub(super) pass_p: [f32; 3],
    pub(super) next_sample: usize,
    pub(super) sums: Sums,
    /// Grid point (i2·12 + i3) of the grid passes.
    pub(super) grid_point: usize,
    pub(super) best: Option<([f32; 3], f32)>,
    /// LM state: point, its cost, JᵀJ, Jᵀr, damping, iterations so far.
    pub(super) p: [f32; 3],
    pub(super) cost: f32,
    pub(super) jtj: [[f32; 3]; 3],
    pub(super) jtr: [f32; 3],
    pub(super) lambda: f32,
    pub(super) iterations: u32,
    /// The Normal pass in progress ends the fit (the step before it was small).
    pub(super) stop_after_normal: bool,
}

impl FitJob {
    pub(super) const fn new() -> Self {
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
    pub(super) fn start(&mut self, n: usize, lo: [f32; 3], hi: [f32; 3], max_iterations: u32) {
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

    pub(super) fn is_running(&self) -> bool {
        matches!(self.stage, Stage::Pass(_) | Stage::Iterate)
    }

    pub(super) fn begin_pass(&mut self, kind: PassKind, p: [f32; 3]) {
        self.stage = Stage::Pass(kind);
        self.pass_p = p;
        self.next_sample = 0;
        self.sums = Sums::default();
    }

    /// (a2, a3) of grid point `grid_point`: the 12 × 12 grid over the box, bounds included.
    pub(super) fn begin_grid_point(&mut self) {
        let (lo, hi) = (&self.lo, &self.hi);
        let step = |i: usize, k: usize| lo[k] + (hi[k] - lo[k]) * i as f32 / (GRID_POINTS - 1) as f32;
        let (i2, i3) = (self.grid_point / GRID_POINTS, self.grid_point % GRID_POINTS);
        let p = [0.0, step(i2, 1), step(i3, 2)];
        self.begin_pass(PassKind::GridSums, p);
    }

    /// Do at most `budget` units of work (sample evaluations; an LM solve is `SOLVE_WORK`),
    /// stopping in the middle of a pass if need be. Returns the units done: ≤ `budget`, and
    /// > 0 while running (a budget below `SOLVE_WORK` counts as `SOLVE_WORK`).
    pub(super) fn advance(&mut self, budget: u32) -> u32 {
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
    pub(super) fn accumulate(&mut self, kind: PassKind, end: usize) {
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
    pub(super) fn finish_pass(&mut self, kind: PassKind) {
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

    pub(super) fn solution(&self) -> Solution {
        Solution {
            p: self.p,
            cost: self.cost,
            iterations: self.iterations,
        }
    }

    /// One projected LM iteration up to its trial point: parameters held at a bound by the
    /// gradient are frozen (the descent direction is +Jᵀr), the damped normal equations
    /// (JᵀJ + λ diag JᵀJ) δ = Jᵀr are solved and p + δ is clipped to the box.
    pub(super) fn iterate(&mut self) {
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
