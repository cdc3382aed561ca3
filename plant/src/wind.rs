//! Wind: deterministic drift profile (thesis eq. 7.1) and first-order Markov gusts
//! (thesis eq. 12.1, 12.19–12.20, Table 12.1).

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::params::{DriftWind, GustWind};

/// Drift-wind speed profile w(h) = a1 / (1 + exp((a2 − h) / a3)), h in km (thesis eq. 7.1),
/// and its derivative dw/dh [1/s] with h in m.
#[must_use]
pub fn drift_profile(a1: f64, a2_km: f64, a3_km: f64, h_m: f64) -> (f64, f64) {
    let h_km = h_m * 1e-3;
    let e = ((a2_km - h_km) / a3_km).exp();
    let w = a1 / (1.0 + e);
    // dw/dh_km = a1·e / (a3·(1+e)²); per metre divide by 1000.
    let dw_dh = a1 * e / (a3_km * (1.0 + e) * (1.0 + e)) * 1e-3;
    (w, dw_dh)
}

/// Drift wind in NED at time `t_s` and altitude `h_m`, with its rate of change along a
/// trajectory descending at `h_dot_mps`: returns (wind, d(wind)/dt).
///
/// The wind is on between `on_time_s` and `off_time_s`, switched by linear ramps of
/// `ramp_s` seconds (a step when `ramp_s = 0`) that start at those instants.
#[must_use]
pub fn drift_wind_ned(p: &DriftWind, t_s: f64, h_m: f64, h_dot_mps: f64) -> (Vector3<f64>, Vector3<f64>) {
    if !p.enabled {
        return (Vector3::zeros(), Vector3::zeros());
    }
    let (gate, gate_rate) = on_off_gate(t_s, p.on_time_s, p.off_time_s, p.ramp_s);
    if gate == 0.0 && gate_rate == 0.0 {
        return (Vector3::zeros(), Vector3::zeros());
    }
    let (w_h, dw_h) = drift_profile(p.a1_mps, p.a2_km, p.a3_km, h_m);
    let (w_v, dw_v) = drift_profile(p.vertical_a1_mps, p.a2_km, p.a3_km, h_m);
    // Vertical sine of thesis 13.31, w_z = A·sin(2πh/λ) (h in m), added to the profile.
    let (w_v, dw_v) = if p.vertical_sine_amplitude_mps > 0.0 {
        let k = core::f64::consts::TAU / p.vertical_sine_wavelength_m;
        let (s, c) = (k * h_m).sin_cos();
        (
            w_v + p.vertical_sine_amplitude_mps * s,
            dw_v + p.vertical_sine_amplitude_mps * k * c,
        )
    } else {
        (w_v, dw_v)
    };
    let chi = p.towards_deg.to_radians();
    let dir = Vector3::new(chi.cos(), chi.sin(), 0.0);
    let down = Vector3::new(0.0, 0.0, 1.0);
    let w = (dir * w_h + down * w_v) * gate;
    let w_dot = (dir * dw_h + down * dw_v) * h_dot_mps * gate + (dir * w_h + down * w_v) * gate_rate;
    (w, w_dot)
}

/// Gate in [0, 1] that rises from `on` to `on + ramp` and falls from `off` to `off + ramp`,
/// and its time derivative.
fn on_off_gate(t: f64, on: f64, off: f64, ramp: f64) -> (f64, f64) {
    let rise = ramp_fraction(t - on, ramp);
    let fall = ramp_fraction(t - off, ramp);
    (rise.0 - fall.0, rise.1 - fall.1)
}

fn ramp_fraction(dt: f64, ramp: f64) -> (f64, f64) {
    if dt < 0.0 || dt.is_nan() {
        (0.0, 0.0)
    } else if ramp <= 0.0 || dt >= ramp {
        (1.0, 0.0)
    } else {
        (dt / ramp, 1.0 / ramp)
    }
}

/// σ and correlation times of the gust model at altitude `h_m`: linear interpolation
/// between the reference heights of Table 12.1, constant above the highest and below the
/// lowest (so the process parameters vary continuously with height).
/// Returns (σ [m/s], T_horizontal \[s\], T_vertical \[s\]).
#[must_use]
pub fn gust_parameters(p: &GustWind, h_m: f64) -> (f64, f64, f64) {
    let bands = &p.bands;
    let first = &bands[0];
    if h_m >= first.reference_height_m || bands.len() == 1 {
        return (
            first.sigma_mps,
            first.horizontal_correlation_time_s,
            first.vertical_correlation_time_s,
        );
    }
    for pair in bands.windows(2) {
        let (hi, lo) = (&pair[0], &pair[1]);
        if h_m >= lo.reference_height_m {
            let f = (h_m - lo.reference_height_m) / (hi.reference_height_m - lo.reference_height_m);
            let lerp = |a: f64, b: f64| b + (a - b) * f;
            return (
                lerp(hi.sigma_mps, lo.sigma_mps),
                lerp(hi.horizontal_correlation_time_s, lo.horizontal_correlation_time_s),
                lerp(hi.vertical_correlation_time_s, lo.vertical_correlation_time_s),
            );
        }
    }
    let last = &bands[bands.len() - 1];
    (
        last.sigma_mps,
        last.horizontal_correlation_time_s,
        last.vertical_correlation_time_s,
    )
}

/// Three-axis first-order Markov gust process on a fixed time grid, linearly interpolated
/// in time between knots (thesis §12.1.2: "computed with the discrete equation; at each
/// integration step … a first-order interpolation").
///
/// The knot update is the exact discretisation of eq. 12.1,
/// x_{k+1} = e^{−Δt/T}·x_k + σ·√(1 − e^{−2Δt/T})·n_k, of which eq. 12.19–12.20 are the
/// first-order (Δt ≪ T) forms; it keeps the variance at σ² for any Δt.
#[derive(Debug, Clone)]
pub struct GustProcess {
    params: GustWind,
    rng: ChaCha8Rng,
    /// Time of knot `prev`.
    t_prev_s: f64,
    prev: Vector3<f64>,
    next: Vector3<f64>,
}

impl GustProcess {
    /// Start the process at t = 0 with a draw from its stationary distribution at `h0_m`.
    pub fn new(params: &GustWind, mut rng: ChaCha8Rng, h0_m: f64) -> Self {
        let (sigma, _, _) = if params.enabled {
            gust_parameters(params, h0_m)
        } else {
            (0.0, 1.0, 1.0)
        };
        let mut draw = || -> f64 { rng.sample::<f64, _>(StandardNormal) };
        let prev = Vector3::new(draw(), draw(), draw()) * sigma;
        let mut g = Self {
            params: params.clone(),
            rng,
            t_prev_s: 0.0,
            prev,
            next: prev,
        };
        g.next = g.advance_knot(prev, h0_m);
        g
    }

    fn advance_knot(&mut self, x: Vector3<f64>, h_m: f64) -> Vector3<f64> {
        if !self.params.enabled {
            return Vector3::zeros();
        }
        let dt = self.params.update_step_s;
        let (sigma, t_h, t_v) = gust_parameters(&self.params, h_m);
        let mut out = Vector3::zeros();
        for (i, t_corr) in [t_h, t_h, t_v].into_iter().enumerate() {
            let phi = (-dt / t_corr).exp();
            let n: f64 = self.rng.sample(StandardNormal);
            out[i] = phi * x[i] + sigma * (1.0 - phi * phi).sqrt() * n;
        }
        out
    }

    /// Make sure the knots bracket [t_s, t_s + horizon_s]; new knots use the parameters at
    /// altitude `h_m` (the vehicle's altitude when the knot is generated).
    pub fn prepare(&mut self, t_s: f64, horizon_s: f64, h_m: f64) {
        let dt = self.params.update_step_s;
        while self.t_prev_s + dt < t_s + horizon_s {
            self.t_prev_s += dt;
            self.prev = self.next;
            self.next = self.advance_knot(self.prev, h_m);
        }
    }

    /// Gust velocity (NED) and its time derivative at `t_s` (must lie within the prepared
    /// knot interval; outside it the value is extrapolated linearly).
    #[must_use]
    pub fn sample(&self, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        if !self.params.enabled {
            return (Vector3::zeros(), Vector3::zeros());
        }
        let dt = self.params.update_step_s;
        let f = (t_s - self.t_prev_s) / dt;
        let slope = (self.next - self.prev) / dt;
        (self.prev + (self.next - self.prev) * f, slope)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn vertical_sine_of_13_31_and_its_rate() {
        let p = DriftWind {
            enabled: true,
            a1_mps: 0.0,
            vertical_sine_amplitude_mps: 1.0,
            ..DriftWind::default()
        };
        // A quarter wavelength up: the full amplitude (positive down), no horizontal part.
        let (w, _) = drift_wind_ned(&p, 10.0, 1000.0, 0.0);
        assert!((w.z - 1.0).abs() < 1e-12 && w.x.abs() < 1e-12 && w.y.abs() < 1e-12);
        // Rate along a descent at ḣ = −3 m/s matches a central difference.
        let h = 1234.0;
        let (_, w_dot) = drift_wind_ned(&p, 10.0, h, -3.0);
        let d = 1e-3;
        let fd =
            (drift_wind_ned(&p, 10.0, h + d, 0.0).0.z - drift_wind_ned(&p, 10.0, h - d, 0.0).0.z) / (2.0 * d) * -3.0;
        assert!((w_dot.z - fd).abs() < 1e-8, "{} vs {fd}", w_dot.z);
    }

    #[test]
    fn drift_profile_matches_eq_7_1() {
        // w(38 km) = a1 / 2 exactly; w → a1 far above.
        let (w, _) = drift_profile(25.0, 38.0, 11.0, 38_000.0);
        assert!((w - 12.5).abs() < 1e-12);
        let (w0, _) = drift_profile(25.0, 38.0, 11.0, 0.0);
        assert!((w0 - 25.0 / (1.0 + (38.0f64 / 11.0).exp())).abs() < 1e-12);
        // derivative by central difference
        let (wp, _) = drift_profile(25.0, 38.0, 11.0, 20_001.0);
        let (wm, _) = drift_profile(25.0, 38.0, 11.0, 19_999.0);
        let (_, d) = drift_profile(25.0, 38.0, 11.0, 20_000.0);
        assert!(((wp - wm) / 2.0 - d).abs() < 1e-9);
    }

    #[test]
    fn gust_parameters_are_continuous_and_hit_table_12_1() {
        let p = GustWind::default();
        let (s, th, tv) = gust_parameters(&p, 28_000.0);
        assert!((s - 0.679).abs() < 1e-12 && (th - 19.029).abs() < 1e-12 && (tv - 12.207).abs() < 1e-12);
        // Band edge at 32 km: continuous across it.
        let a = gust_parameters(&p, 32_000.0 + 1e-6);
        let b = gust_parameters(&p, 32_000.0 - 1e-6);
        assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9);
        assert_eq!(gust_parameters(&p, 45_000.0).0, 0.627);
        assert_eq!(gust_parameters(&p, 100.0).0, 0.867);
    }

    #[test]
    fn gust_parameters_hit_every_band_and_do_not_jump_at_any_band_edge() {
        let p = GustWind::default();
        // Table 12.1 at the five reference heights.
        for (h, s, tvz, tvh) in [
            (36_000.0, 0.627, 9.935, 15.514),
            (28_000.0, 0.679, 12.207, 19.029),
            (20_000.0, 0.733, 14.998, 23.355),
            (12_000.0, 0.786, 18.429, 28.686),
            (4_000.0, 0.867, 22.651, 35.261),
        ] {
            assert_eq!(gust_parameters(&p, h), (s, tvh, tvz), "h = {h}");
        }
        // Band edges of Table 12.1 (and the ends of the table): no jump over ±1 mm (the
        // thesis' switch between per-band models would jump σ by ≥ 0.05 m/s there).
        for edge in [40_000.0, 32_000.0, 24_000.0, 16_000.0, 8_000.0, 0.0] {
            let a = gust_parameters(&p, edge + 1e-3);
            let b = gust_parameters(&p, edge - 1e-3);
            assert!((a.0 - b.0).abs() < 1e-6, "σ jumps at {edge}");
            assert!(
                (a.1 - b.1).abs() < 1e-5 && (a.2 - b.2).abs() < 1e-5,
                "T jumps at {edge}"
            );
        }
    }

    #[test]
    fn gust_process_has_table_variance_and_correlation() {
        let p = GustWind {
            enabled: true,
            bands: vec![crate::params::GustBand {
                reference_height_m: 1000.0,
                sigma_mps: 0.8,
                horizontal_correlation_time_s: 20.0,
                vertical_correlation_time_s: 10.0,
            }],
            ..GustWind::default()
        };
        let mut g = GustProcess::new(&p, ChaCha8Rng::seed_from_u64(7), 1000.0);
        let n = 400_000;
        let (mut s2, mut lag) = ([0.0f64; 3], [0.0f64; 3]);
        let mut prev = g.sample(0.0).0;
        for k in 1..=n {
            let t = k as f64 * p.update_step_s;
            g.prepare(t, 0.0, 1000.0);
            let x = g.sample(t).0;
            for i in 0..3 {
                s2[i] += x[i] * x[i];
                lag[i] += x[i] * prev[i];
            }
            prev = x;
        }
        for i in 0..3 {
            let var = s2[i] / n as f64;
            assert!((var.sqrt() - 0.8).abs() < 0.03, "axis {i}: σ = {}", var.sqrt());
            let rho = lag[i] / s2[i];
            let t_corr = if i < 2 { 20.0 } else { 10.0 };
            let expected = (-p.update_step_s / t_corr).exp();
            assert!(
                (rho - expected).abs() < 2e-3,
                "axis {i}: lag-1 correlation {rho} vs {expected}"
            );
        }
    }
}
