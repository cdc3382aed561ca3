//! Position/velocity Kalman filter of joint C: three decoupled per-axis Singer filters.
//!
//! **State** per NED axis i: x_i = [p_i, v_i, a_i] (\[m\], [m/s], [m/s²]).
//!
//! **Process model** (Singer 1970): the acceleration is a first-order Gauss–Markov process
//! ȧ = −a/τ + w, E[w(t)w(s)] = q_c·δ(t−s), q_c = 2σ_a²/τ, so the stationary RMS
//! acceleration is σ_a. Exact discretisation over T (α = 1/τ):
//!
//! ```text
//! Φ(T) = | 1  T  (αT − 1 + e^{−αT})/α² |      Q(T) = q_c ∫₀ᵀ g(s) g(s)ᵀ ds,
//!        | 0  1  (1 − e^{−αT})/α       |      g(s) = Φ(s)·[0, 0, 1]ᵀ,
//!        | 0  0  e^{−αT}               |
//! ```
//!
//! evaluated in f64 with `expm1` (no cancellation for αT ≪ 1) and 5-point Gauss–Legendre
//! quadrature, which is exact in the Wiener limit (g₁² is a quartic) and better than 1e-9
//! relative for αT ≤ 0.5; longer gaps are split into equal sub-steps no longer than
//! min(0.5 s, τ/2). Φ and the unit-q_c Q are cached for the last step length.
//!
//! Why Singer: a parafoil's C moves at a nearly constant velocity (≈ 6 m/s horizontal,
//! 3–4 m/s down) and accelerates in turns (V·ψ̇ ≲ 1 m/s²) and gusts for seconds. The
//! Singer model carries that acceleration like a Wiener-acceleration model at 100 Hz, but
//! when the fix stops the acceleration decays with τ and the prediction falls back to
//! constant velocity instead of extrapolating a turn forever.
//!
//! **Measurement** (10 Hz fix): z_i = [p_i, v_i] + n, R = diag(σ_p², σ_v²); update
//! K = P Hᵀ (H P Hᵀ + R)⁻¹, x ← x + K (z − H x), Joseph form
//! P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ, then symmetrised. Process and measurement noises
//! are per-axis independent, so the 9-state filter is exactly block-diagonal and the three
//! 3×3 filters are the full filter: the 6×6 covariance of [pos; vel] has zero cross-axis
//! blocks.
//!
//! **Numerics**: the position is an f32 offset from an anchor at the last fix (see
//! [`AxisState`]); covariances are f32, Joseph form, symmetrised.
//!
//! **Initialisation**: the first finite fix sets p = z_p, v = z_v exactly, a = 0,
//! P = diag(σ_p², σ_v², σ_a²).

use nalgebra::{Matrix2, Matrix3, Matrix3x2, Vector2, Vector3};

use crate::math::all_finite;

/// \[s\] Longest single prediction step of the quadrature.
const MAX_SUBSTEP_S: f64 = 0.5;
/// Most sub-steps of one prediction (a longer gap predicts only this far).
const MAX_SUBSTEPS: u32 = 2000;

/// Gauss–Legendre 5-point nodes and weights on [−1, 1].
const GL_NODES: [f64; 5] = [
    0.0,
    -0.538_469_310_105_683_1,
    0.538_469_310_105_683_1,
    -0.906_179_845_938_664,
    0.906_179_845_938_664,
];
const GL_WEIGHTS: [f64; 5] = [
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_5,
    0.478_628_670_499_366_5,
    0.236_926_885_056_189_1,
    0.236_926_885_056_189_1,
];

/// Exact Singer transition and process noise (for q_c = 1) over `t_s`.
fn singer_discrete(t_s: f64, tau_s: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let alpha = 1.0 / tau_s;
    let g = |s: f64| {
        let em1 = libm::expm1(-alpha * s);
        Vector3::new((em1 + alpha * s) / (alpha * alpha), -em1 / alpha, em1 + 1.0)
    };
    let gt = g(t_s);
    let phi = Matrix3::new(1.0, t_s, gt.x, 0.0, 1.0, gt.y, 0.0, 0.0, gt.z);
    let mut q = Matrix3::zeros();
    for (x, w) in GL_NODES.iter().zip(GL_WEIGHTS.iter()) {
        let gs = g(0.5 * t_s * (x + 1.0));
        q += gs * gs.transpose() * (0.5 * t_s * w);
    }
    (phi, q)
}

/// Tuning of the position/velocity filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosVelTuning {
    /// \[m\] fix position σ.
    pub position_sigma_m: f32,
    /// [m/s] fix velocity σ.
    pub velocity_sigma_mps: f32,
    /// [m/s²] RMS acceleration per axis (N, E, D).
    pub accel_sigma_mps2: [f32; 3],
    /// \[s\] acceleration correlation time.
    pub accel_time_constant_s: f32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Discrete {
    dt_us: u64,
    tau_s: f32,
    substeps: u32,
    phi: Matrix3<f32>,
    q_unit: Matrix3<f32>,
}

/// One axis: state [p − anchor, v, a] and its covariance.
///
/// The position is carried as an offset from an anchor (the last fused fix, re-anchored at
/// every update): at 40 km an f32 position has a 4 mm ulp, and adding v·Δt ≈ 3.5 cm at
/// 100 Hz would round with the same sign tick after tick (a drift of up to 0.2 m/s). The
/// offset stays within a few metres, where f32 resolves micrometres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisState {
    /// \[m\] anchor of the position.
    pub anchor_m: f32,
    /// [m, m/s, m/s²] state: position relative to `anchor_m`, velocity, acceleration.
    pub x: Vector3<f32>,
    /// Covariance of `x` (of the position itself: the anchor is a constant).
    pub p: Matrix3<f32>,
}

impl AxisState {
    /// \[m\] position (anchor + offset, rounded to f32).
    #[must_use]
    pub fn position_m(&self) -> f32 {
        self.anchor_m + self.x.x
    }

    /// \[m\] position in f64 (no rounding of the sum).
    #[must_use]
    pub fn position_f64_m(&self) -> f64 {
        f64::from(self.anchor_m) + f64::from(self.x.x)
    }
}

/// The three per-axis filters with their time of validity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosVelFilter {
    axes: Option<[AxisState; 3]>,
    time_us: u64,
    cache: Option<Discrete>,
    last_nis: f32,
}

impl Default for PosVelFilter {
    fn default() -> Self {
        Self::new()
    }
}

impl PosVelFilter {
    /// Not initialised: waits for the first fix.
    #[must_use]
    pub fn new() -> Self {
        Self {
            axes: None,
            time_us: 0,
            cache: None,
            last_nis: f32::NAN,
        }
    }

    /// Per-axis state and covariance (N, E, D), `None` before the first fix.
    #[must_use]
    pub fn axes(&self) -> Option<&[AxisState; 3]> {
        self.axes.as_ref()
    }

    /// \[µs\] time of validity of the state.
    #[must_use]
    pub fn time_us(&self) -> u64 {
        self.time_us
    }

    /// Normalised innovation squared of the last fix (chi-square, 6 dof); NaN before.
    #[must_use]
    pub fn last_nis(&self) -> f32 {
        self.last_nis
    }

    fn discrete(&mut self, dt_us: u64, tuning: &PosVelTuning) -> Discrete {
        let tau = tuning.accel_time_constant_s;
        if let Some(c) = self.cache {
            if c.dt_us == dt_us && c.tau_s == tau {
                return c;
            }
        }
        let dt_s = dt_us as f64 * 1e-6;
        let tau_s = f64::from(tau);
        let h_max = MAX_SUBSTEP_S.min(0.5 * tau_s);
        let n = libm::ceil(dt_s / h_max).clamp(1.0, f64::from(MAX_SUBSTEPS));
        let (phi, q) = singer_discrete(dt_s / n, tau_s);
        let c = Discrete {
            dt_us,
            tau_s: tau,
            substeps: n as u32,
            phi: phi.cast::<f32>(),
            q_unit: q.cast::<f32>(),
        };
        self.cache = Some(c);
        c
    }

    /// Predict the state to `t_us` (no-op before the first fix or for `t_us` not after
    /// the state's time). A non-finite result leaves the state as it was.
    pub fn predict_to(&mut self, t_us: u64, tuning: &PosVelTuning) {
        if self.axes.is_none() || t_us <= self.time_us {
            return;
        }
        let d = self.discrete(t_us - self.time_us, tuning);
        let tau = tuning.accel_time_constant_s;
        let Some(axes) = self.axes.as_mut() else {
            return;
        };
        let mut next = *axes;
        for (ax, sa) in next.iter_mut().zip(tuning.accel_sigma_mps2.iter()) {
            let q = d.q_unit * (2.0 * sa * sa / tau);
            for _ in 0..d.substeps {
                ax.x = d.phi * ax.x;
                ax.p = d.phi * ax.p * d.phi.transpose() + q;
            }
            ax.p = (ax.p + ax.p.transpose()) * 0.5;
        }
        if next
            .iter()
            .all(|a| all_finite(a.x.as_slice()) && all_finite(a.p.as_slice()))
        {
            *axes = next;
        }
        self.time_us = t_us;
    }

    /// Fuse a fix valid at the state's time (call [`Self::predict_to`] first). The first
    /// fix initialises. Returns `false` (state kept) when the fix or the result is not
    /// finite.
    pub fn update(&mut self, t_us: u64, pos: &[f32; 3], vel: &[f32; 3], tuning: &PosVelTuning) -> bool {
        if !pos.iter().chain(vel.iter()).all(|v| v.is_finite()) {
            return false;
        }
        let rp = tuning.position_sigma_m * tuning.position_sigma_m;
        let rv = tuning.velocity_sigma_mps * tuning.velocity_sigma_mps;
        let Some(axes) = self.axes.as_mut() else {
            let init = |p: f32, v: f32, sa: f32| AxisState {
                anchor_m: p,
                x: Vector3::new(0.0, v, 0.0),
                p: Matrix3::from_diagonal(&Vector3::new(rp, rv, sa * sa)),
            };
            let s = &tuning.accel_sigma_mps2;
            self.axes = Some([
                init(pos[0], vel[0], s[0]),
                init(pos[1], vel[1], s[1]),
                init(pos[2], vel[2], s[2]),
            ]);
            self.time_us = t_us;
            return true;
        };
        let r = Matrix2::new(rp, 0.0, 0.0, rv);
        let mut next = *axes;
        let mut nis = 0.0;
        for ((ax, zp), zv) in next.iter_mut().zip(pos.iter()).zip(vel.iter()) {
            // H = [I2 0]: H P Hᵀ is the upper-left block, P Hᵀ the first two columns.
            let p = ax.p;
            let pht = Matrix3x2::new(p.m11, p.m12, p.m21, p.m22, p.m31, p.m32);
            let s = Matrix2::new(p.m11, p.m12, p.m21, p.m22) + r;
            let Some(s_inv) = s.try_inverse() else {
                return false;
            };
            let k = pht * s_inv;
            // zp − anchor is exact for a fix near the anchor (Sterbenz).
            let nu = Vector2::new((zp - ax.anchor_m) - ax.x.x, zv - ax.x.y);
            nis += nu.dot(&(s_inv * nu));
            ax.x += k * nu;
            let mut ikh = Matrix3::<f32>::identity();
            ikh.m11 -= k.m11;
            ikh.m12 -= k.m12;
            ikh.m21 -= k.m21;
            ikh.m22 -= k.m22;
            ikh.m31 -= k.m31;
            ikh.m32 -= k.m32;
            let pj: Matrix3<f32> = ikh * p * ikh.transpose() + k * r * k.transpose();
            ax.p = (pj + pj.transpose()) * 0.5;
            // Re-anchor at the fix.
            ax.x.x += ax.anchor_m - zp;
            ax.anchor_m = *zp;
        }
        if !(nis.is_finite()
            && next
                .iter()
                .all(|a| all_finite(a.x.as_slice()) && all_finite(a.p.as_slice())))
        {
            return false;
        }
        *axes = next;
        self.last_nis = nis;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn singer_discretisation_tends_to_the_wiener_acceleration_model() {
        // τ → ∞: Φ = [[1, T, T²/2], [0, 1, T], [0, 0, 1]], Q = [T⁵/20, T⁴/8, T³/6; …].
        let t = 0.01;
        let (phi, q) = singer_discrete(t, 1.0e6);
        assert!((phi.m13 - t * t / 2.0).abs() < 1e-12);
        assert!((q.m11 / (t.powi(5) / 20.0) - 1.0).abs() < 1e-5);
        assert!((q.m12 / (t.powi(4) / 8.0) - 1.0).abs() < 1e-5);
        assert!((q.m22 / (t.powi(3) / 3.0) - 1.0).abs() < 1e-5);
        assert!((q.m33 / t - 1.0).abs() < 1e-5);
    }

    #[test]
    fn singer_acceleration_variance_is_stationary() {
        // Q33 = (1 − e^{−2αT})/(2α) for unit q_c: with q_c = 2σ²/τ, σ² is kept.
        let (t, tau) = (0.3, 2.0);
        let (phi, q) = singer_discrete(t, tau);
        let exact = (1.0 - (-2.0 * t / tau).exp()) * tau / 2.0;
        assert!((q.m33 - exact).abs() < 1e-12);
        assert!((phi.m33 - (-t / tau).exp()).abs() < 1e-15);
    }
}
