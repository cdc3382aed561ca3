//! Attitude filters: canopy Euler angles from the attitude sample (angles + rates),
//! payload Euler angles + gyro bias from the payload gyro and the attitude sample, and
//! the first-order low-pass filters (gyro, thesis eq. 12.25; air data; optional rates).
//!
//! Euler angles and body rates follow the convention of [`crate::math`] (3-2-1, G → body,
//! passive; Euler rates by [`euler_rate_matrix`]). ψ is carried
//! unwrapped (continuous since the first sample); φ is kept in (−π, π].

use nalgebra::{Matrix3, Matrix3x6, Matrix6, Matrix6x3, Vector3, Vector6};

use crate::math::{all_finite as finite, euler_rate_matrix, wrap_pi, MIN_COS_THETA};

/// \[s\] Longest interval propagated in one step (a longer gap only grows the variance).
const MAX_PROPAGATION_S: f32 = 1.0;

fn euler_rates(euler_rad: &[f32; 3], omega: &Vector3<f32>) -> Option<Vector3<f32>> {
    Some(euler_rate_matrix(euler_rad)? * omega)
}

fn add(e: &[f32; 3], d: &Vector3<f32>, k: f32) -> [f32; 3] {
    [e[0] + d.x * k, e[1] + d.y * k, e[2] + d.z * k]
}

/// Innovation of a measured Euler triple against an estimate (φ, ψ wrapped).
fn innovation(z: &[f32; 3], e: &[f32; 3]) -> Vector3<f32> {
    Vector3::new(wrap_pi(z[0] - e[0]), z[1] - e[1], wrap_pi(z[2] - e[2]))
}

fn dt_s(from_us: u64, to_us: u64) -> f32 {
    (to_us.saturating_sub(from_us) as f64 * 1e-6) as f32
}

/// First-order low-pass y' = ω_c (u − y), ω_c = 2π f_c, discretised exactly for an input
/// held over the interval preceding each sample: y_k = a y_{k−1} + (1 − a) u_k,
/// a = e^{−ω_c Δt_k} with Δt_k from the samples' times of validity. The first sample
/// initialises y = u (no start-up transient). Unit DC gain; steady output noise
/// σ_y = σ_u √((1 − a)/(1 + a)) for white input noise. `f_c = 0` holds the input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass3 {
    y: Option<[f32; 3]>,
    time_us: u64,
}

impl Default for LowPass3 {
    fn default() -> Self {
        Self::new()
    }
}

impl LowPass3 {
    /// Empty filter.
    #[must_use]
    pub fn new() -> Self {
        Self { y: None, time_us: 0 }
    }

    /// Filtered value, `None` before the first sample.
    #[must_use]
    pub fn value(&self) -> Option<[f32; 3]> {
        self.y
    }

    /// Smoothing factor a for a step of `dt` at cut-off `cutoff_hz` (0 holds the input).
    #[must_use]
    pub fn factor(cutoff_hz: f32, dt: f32) -> f32 {
        if cutoff_hz > 0.0 {
            libm::expf(-core::f32::consts::TAU * cutoff_hz * dt)
        } else {
            0.0
        }
    }

    /// Take sample `u` valid at `t_us`. Non-finite samples are ignored (`false`).
    pub fn push(&mut self, t_us: u64, u: &[f32; 3], cutoff_hz: f32) -> bool {
        if !finite(u) {
            return false;
        }
        self.y = Some(match self.y {
            Some(y) if t_us > self.time_us => {
                let a = Self::factor(cutoff_hz, dt_s(self.time_us, t_us));
                let b = 1.0 - a;
                [a * y[0] + b * u[0], a * y[1] + b * u[1], a * y[2] + b * u[2]]
            }
            Some(y) => y,
            None => *u,
        });
        self.time_us = self.time_us.max(t_us);
        true
    }
}

/// Tuning of the attitude filters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTuning {
    /// \[rad\] Euler-angle measurement σ.
    pub angle_sigma_rad: f32,
    /// [rad/s] canopy body-rate measurement σ.
    pub rate_sigma_radps: f32,
    /// [rad²/s] extra angle random-walk density.
    pub angle_random_walk_rad2ps: f32,
    /// [rad/√s] gyro rate-noise density.
    pub gyro_sigma_v: f32,
    /// [rad/s] initial gyro-bias σ.
    pub gyro_bias_initial_sigma_radps: f32,
    /// [rad/s^1.5] gyro-bias random-walk density.
    pub gyro_bias_random_walk: f32,
}

/// Canopy Euler angles: three scalar Kalman filters whose prediction integrates the
/// measured body rates through E(φ, θ) (trapezoidal: Heun on the previous and the new
/// rate sample) and whose update takes the measured angles. Prediction variance per step
/// Δt: (σ_ω Δt)²·‖E row‖² + q_rw Δt; update K = P/(P + σ²).
///
/// With the defaults (σ = 1°, σ_ω = 0.1°/s, q_rw = (0.05°)²/s, 100 Hz) the per-sample
/// process variance is Q ≈ 2.6e-5 deg², the steady gain K ≈ √(Q/R) ≈ 0.0051, i.e. the
/// angle measurement is low-passed with a crossover of K/Δt ≈ 0.51 rad/s (0.08 Hz) while
/// everything above it comes from integrating the rates, without lag; steady σ ≈ 0.07°.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanopyAttitudeFilter {
    euler: Option<[f32; 3]>,
    var: [f32; 3],
    rates: [f32; 3],
    time_us: u64,
}

impl Default for CanopyAttitudeFilter {
    fn default() -> Self {
        Self::new()
    }
}

impl CanopyAttitudeFilter {
    /// Waits for the first sample.
    #[must_use]
    pub fn new() -> Self {
        Self {
            euler: None,
            var: [0.0; 3],
            rates: [0.0; 3],
            time_us: 0,
        }
    }

    /// \[rad\] [φ, θ, ψ] with ψ continuous; `None` before the first sample.
    #[must_use]
    pub fn euler_rad(&self) -> Option<[f32; 3]> {
        self.euler
    }

    /// \[rad²\] variance of φ, θ, ψ.
    #[must_use]
    pub fn variance_rad2(&self) -> [f32; 3] {
        self.var
    }

    /// Take an attitude sample (angles, body rates) valid at `t_us`. Non-finite samples
    /// are ignored (`false`); a non-finite result keeps the previous state.
    pub fn update(&mut self, t_us: u64, euler: &[f32; 3], rates: &[f32; 3], tun: &AttitudeTuning) -> bool {
        if !(finite(euler) && finite(rates)) {
            return false;
        }
        let r = tun.angle_sigma_rad * tun.angle_sigma_rad;
        let Some(e0) = self.euler else {
            self.euler = Some(*euler);
            self.var = [r; 3];
            self.rates = *rates;
            self.time_us = t_us;
            return true;
        };
        let dt = dt_s(self.time_us, t_us);
        let mut e = e0;
        let mut var = self.var;
        if dt > 0.0 {
            let w0 = Vector3::from(self.rates);
            let w1 = Vector3::from(*rates);
            let h = dt.min(MAX_PROPAGATION_S);
            if let Some(d0) = euler_rates(&e0, &w0) {
                let e1 = add(&e0, &d0, h);
                if let Some(d1) = euler_rates(&e1, &w1) {
                    e = add(&e0, &(d0 + d1), 0.5 * h);
                }
            }
            let (_, ct) = libm::sincosf(e0[1]);
            let sec2 = 1.0 / (ct * ct).max(MIN_COS_THETA);
            let sw = tun.rate_sigma_radps * h;
            let q_rate = [sw * sw * sec2, sw * sw, sw * sw * sec2];
            for (v, q) in var.iter_mut().zip(q_rate.iter()) {
                *v += q + tun.angle_random_walk_rad2ps * dt;
            }
        }
        let nu = innovation(euler, &e);
        let mut out = e;
        for ((o, v), n) in out.iter_mut().zip(var.iter_mut()).zip(nu.iter()) {
            let k = *v / (*v + r);
            *o += k * n;
            *v *= 1.0 - k;
        }
        out[0] = wrap_pi(out[0]);
        if finite(&out) && finite(&var) {
            self.euler = Some(out);
            self.var = var;
            self.rates = *rates;
            self.time_us = self.time_us.max(t_us);
            true
        } else {
            false
        }
    }
}

/// Payload attitude and gyro bias: a 6-state extended Kalman filter on
/// x = [φ, θ, ψ, b_p, b_q, b_r] (\[rad\], [rad/s], ψ continuous).
///
/// Propagation at each gyro sample ω_m (the plant's discrete gyro reports the interval
/// average, so it is applied over the interval that ends at its time of validity):
/// ė = E(e)(ω_m − b) by the midpoint rule, ḃ = 0;
/// F = I + Δt·[[∂(E w)/∂(φ, θ, ψ), −E], [0, 0]], w = ω_m − b;
/// Q = diag((σ_gv² ‖E row‖² + q_rw) Δt, σ_bw² Δt). The raw gyro (noise ≈ 3e-6 rad/s per
/// sample) drives the propagation, not the low-passed ω_f: ω_f lags by 1/ω_c ≈ 16 ms,
/// which at a 0.5 rad/s swing would be a 0.46° error, half the measurement σ.
///
/// Update at each attitude sample with its payload angles: H = [I₃ 0], R = σ² I₃,
/// innovation wrapped on φ, ψ, Joseph form. The bias is observable from the absolute
/// angles (a 1°/h bias integrates to ≈ 3° over the ≈ 3 h descent, above the 1° noise);
/// with the inflated bias random walk it also absorbs the scale-factor error χ_g·ω of
/// steady turns, which is ≈ 100× the thesis bias at 0.1 rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadAttitudeFilter {
    x: Option<Vector6<f32>>,
    p: Matrix6<f32>,
    gyro: Option<[f32; 3]>,
    time_us: u64,
}

impl Default for PayloadAttitudeFilter {
    fn default() -> Self {
        Self::new()
    }
}

impl PayloadAttitudeFilter {
    /// Waits for the first attitude sample.
    #[must_use]
    pub fn new() -> Self {
        Self {
            x: None,
            p: Matrix6::zeros(),
            gyro: None,
            time_us: 0,
        }
    }

    /// \[rad\] [φ, θ, ψ] with ψ continuous; `None` before the first attitude sample.
    #[must_use]
    pub fn euler_rad(&self) -> Option<[f32; 3]> {
        self.x.map(|x| [x.x, x.y, x.z])
    }

    /// [rad/s] gyro-bias estimate (zero before the first attitude sample).
    #[must_use]
    pub fn bias_radps(&self) -> [f32; 3] {
        self.x.map_or([0.0; 3], |x| [x.w, x.a, x.b])
    }

    /// Covariance of [φ, θ, ψ, b_p, b_q, b_r].
    #[must_use]
    pub fn covariance(&self) -> Matrix6<f32> {
        self.p
    }

    /// [rad/s] latest bias-compensated gyro rate, `None` before the first gyro sample.
    #[must_use]
    pub fn compensated_rate_radps(&self) -> Option<[f32; 3]> {
        let g = self.gyro?;
        let b = self.bias_radps();
        Some([g[0] - b[0], g[1] - b[1], g[2] - b[2]])
    }

    fn propagate(&mut self, t_us: u64, omega: &[f32; 3], tun: &AttitudeTuning) {
        let dt = dt_s(self.time_us, t_us);
        self.time_us = self.time_us.max(t_us);
        let Some(x) = self.x else {
            return;
        };
        if dt <= 0.0 {
            return;
        }
        let h = dt.min(MAX_PROPAGATION_S);
        let e0 = [x.x, x.y, x.z];
        let w = Vector3::new(omega[0] - x.w, omega[1] - x.a, omega[2] - x.b);
        let mut xn = x;
        let mut f = Matrix6::identity();
        let mut q_angle = [tun.angle_random_walk_rad2ps * dt; 3];
        if let Some(d0) = euler_rates(&e0, &w) {
            let em = add(&e0, &d0, 0.5 * h);
            if let (Some(d), Some(em_mat)) = (euler_rates(&em, &w), euler_rate_matrix(&em)) {
                xn.x += d.x * h;
                xn.y += d.y * h;
                xn.z += d.z * h;
                let (sp, cp) = libm::sincosf(em[0]);
                let (st, ct) = libm::sincosf(em[1]);
                let (a, b) = (sp * w.y + cp * w.z, cp * w.y - sp * w.z);
                let j = Matrix3::new(
                    b * st / ct,
                    a / (ct * ct),
                    0.0,
                    -a,
                    0.0,
                    0.0,
                    b / ct,
                    a * st / (ct * ct),
                    0.0,
                );
                f.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() + j * h));
                f.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-em_mat * h));
                let gv2 = tun.gyro_sigma_v * tun.gyro_sigma_v * dt;
                for (q, row) in q_angle.iter_mut().zip(em_mat.row_iter()) {
                    *q += gv2 * row.norm_squared();
                }
            }
        }
        let qb = tun.gyro_bias_random_walk * tun.gyro_bias_random_walk * dt;
        let q = Matrix6::from_diagonal(&Vector6::new(q_angle[0], q_angle[1], q_angle[2], qb, qb, qb));
        let pn = f * self.p * f.transpose() + q;
        let pn = (pn + pn.transpose()) * 0.5;
        if xn.iter().all(|v| v.is_finite()) && pn.iter().all(|v| v.is_finite()) {
            self.x = Some(xn);
            self.p = pn;
        }
    }

    /// Take a gyro sample ω_m valid at `t_us` (propagates). Non-finite: ignored (`false`).
    pub fn push_gyro(&mut self, t_us: u64, omega_m: &[f32; 3], tun: &AttitudeTuning) -> bool {
        if !finite(omega_m) {
            return false;
        }
        self.propagate(t_us, omega_m, tun);
        self.gyro = Some(*omega_m);
        true
    }

    /// Take the payload angles of an attitude sample valid at `t_us` (the first one
    /// initialises, bias 0). Non-finite input or result: state kept (`false`).
    pub fn push_attitude(&mut self, t_us: u64, euler: &[f32; 3], tun: &AttitudeTuning) -> bool {
        if !finite(euler) {
            return false;
        }
        let r = tun.angle_sigma_rad * tun.angle_sigma_rad;
        let Some(_) = self.x else {
            let b2 = tun.gyro_bias_initial_sigma_radps * tun.gyro_bias_initial_sigma_radps;
            self.x = Some(Vector6::new(euler[0], euler[1], euler[2], 0.0, 0.0, 0.0));
            self.p = Matrix6::from_diagonal(&Vector6::new(r, r, r, b2, b2, b2));
            self.time_us = self.time_us.max(t_us);
            return true;
        };
        if t_us > self.time_us {
            // No gyro sample up to this time: hold the last gyro rate (zero if none).
            let g = self.gyro.unwrap_or([0.0; 3]);
            self.propagate(t_us, &g, tun);
        }
        let Some(x) = self.x else {
            return false;
        };
        let p = self.p;
        let nu = innovation(euler, &[x.x, x.y, x.z]);
        let s = p.fixed_view::<3, 3>(0, 0) + Matrix3::from_diagonal_element(r);
        let Some(s_inv) = s.try_inverse() else {
            return false;
        };
        let pht: Matrix6x3<f32> = p.fixed_view::<6, 3>(0, 0).into_owned();
        let k = pht * s_inv;
        let mut xn = x + k * nu;
        xn.x = wrap_pi(xn.x);
        let mut hm = Matrix3x6::zeros();
        hm.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        let ikh = Matrix6::identity() - k * hm;
        let pn = ikh * p * ikh.transpose() + k * k.transpose() * r;
        let pn = (pn + pn.transpose()) * 0.5;
        if xn.iter().all(|v| v.is_finite()) && pn.iter().all(|v| v.is_finite()) {
            self.x = Some(xn);
            self.p = pn;
            true
        } else {
            false
        }
    }
}
