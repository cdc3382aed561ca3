//! Density extended Kalman filter (thesis §13.2, eq. 13.36–13.55, Table 13.2).
//!
//! **Model.** The state is the density x = ρ [kg/m³]. With ρ(h) = a·e^(−b·h) (13.36, 13.37)
//! and ḣ = Va·sin γa (13.41, γa positive climbing, so ḣ < 0 in the descent) the state
//! equation is ρ̇ = A_c·ρ with A_c = −b·Va·sin γa (13.42–13.43): the density grows in the
//! descent. The measurement is the first line of the 3-DOF model (3.9) rearranged as
//! V̇a = H0 + H1·ρ with H0 = −g·sin γa and H1 = −Va²·S·C_D/(2m) (13.44–13.47), so the
//! "measurement" entering the filter is the airspeed rate V̇a_m (13.48). The discrete
//! quantities follow the thesis list under 13.47: Φ = e^(A_c·Δt), Q_d = Γc·Qc·Γcᵀ·Δt with
//! Γc = −Bc, R_d = Rc/Δt; Δt is the filter step, here the spacing of two airspeed-rate
//! estimates (one per air-data sample, 0.02 s at 50 Hz; the thesis used 0.1 s: since
//! Q_d and R_d scale with Δt the continuous-time tuning Qc, Rc of Table 13.2 carries over).
//!
//! **Reading of w and ρ0 in 13.50.** x̄_k = Φ·x̂_{k−1} + B_d·ρ0·w with "w: Gaussian random
//! number" and "ρ0: model input variance" (0.1 in Table 13.2, while Qc = 0.01 = 0.1²):
//! ρ0·w is a realisation of the process noise (standard deviation ρ0 = √Qc, entering
//! through B_d as Γc = −Bc does), i.e. the simulated truth input of the thesis' reference
//! \[4\], not something an estimator can know. The filter propagates the expectation,
//! E\[w\] = 0, so the prediction is x̄_k = Φ·x̂_{k−1}, and the noise is accounted for by Q_d
//! in 13.49. (A "random number between 0 and 1" with mean ½ would instead add a constant
//! bias B_d·ρ0/2 per step that no model term justifies; and the fsw must be deterministic.)
//! ρ0 therefore is not a parameter here; Qc is.
//!
//! **Airspeed rate (13.48).** 13.48 is a *first* derivative by a second-order-accurate
//! central difference, V̇a(t_{k−1}) = (Va_k − Va_{k−2})/(2Δt), aligned to the middle
//! sample. We generalise it to a least-squares straight-line fit over the last N air-data
//! samples (a centred Savitzky–Golay derivative), using the samples' own time stamps:
//! V̇a = Σ(t_i − t̄)(Va_i − V̄a)/Σ(t_i − t̄)², valid at the window centre t̄, where the fit
//! also gives the smoothed airspeed V̄a and flight-path angle γ̄a used in H0, H1 and A_c
//! (so all terms of 13.52 refer to the same instant and the noise of Va in H1 is not
//! correlated with the noise of the slope at the centre for N = 3, nearly so for large N).
//! With N = 3 the fit is exactly 13.48. Why a fit: the slope of a centred fit over a
//! symmetric window has no bias from the curvature of Va(t), and its noise is
//! σ_Va·√(12/(N(N²−1)))/Δt: at 50 Hz, σ_Va = 0.2 m/s, the raw central difference has
//! σ ≈ 7 m/s² per sample against a signal |H1·ρ| ≈ 0.5 m/s², the 2 s fit (N = 101, default)
//! 0.035 m/s². The price is a 1 s lag of the estimate, which is removed by propagating the
//! state from t̄ to the newest sample with Φ (a 2.5·10⁻⁴ relative correction at most).
//! On the synthetic descent in the tests the fit brings the mean error over 100–1000 s
//! from about 4 % (N = 3) to about 0.6 %.
//!
//! **First step and timing.** Call [`DensityEkf::step`] every fsw tick with the latest
//! air data; a sample whose time of validity is not newer than the last one used changes
//! nothing (the 100 Hz tick sees each 50 Hz sample twice). Until N samples have filled the
//! window no correction is made and the estimate is x(0) = 0 (Table 13.2). A gap longer than
//! `max_sample_gap_s` restarts the window, keeping the filter state. The estimate is flagged
//! valid once corrections have run for `settle_time_s`.
//!
//! The density estimate scales as 1/(S·C_D/m): an error in the on-board drag model maps one
//! to one into the density (the thesis assumes the aerodynamics exactly known).

use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};

/// Largest airspeed-fit window, samples.
pub const MAX_WINDOW_SAMPLES: usize = 128;

/// Parameters of the density filter. Defaults: thesis Table 13.2 and the 3-DOF vehicle of §5.1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DensityEkfParams {
    /// \[kg\] system mass m of 13.47 (payload 200 + canopy 0.45·3.14). Default 201.413, range (0, 10000].
    pub mass_kg: f32,
    /// \[m²\] canopy area S of 13.47. Default 3.14, range (0, 1000].
    pub canopy_area_m2: f32,
    /// Drag coefficient C_D of the whole vehicle on the canopy area: the canopy's trim
    /// C_D of thesis §5.1 (0.2783 at α = 27.8°) plus the payload's C_DB·S_B/S (Table 9.1:
    /// 0.4 · 0.25 m² / 3.14 m² = 0.0318), since the 9-DOF vehicle decelerates under both.
    /// Default 0.3101, range (0, 10].
    pub drag_coefficient: f32,
    /// [m/s²] gravity g of 13.46. Default 1.352, range (0, 30].
    pub gravity_mps2: f32,
    /// [1/m] density decay b of 13.37. Default 5.12e-5, range [0, 1e-2].
    pub density_decay_per_m: f32,
    /// Bc, estimator input distribution (Table 13.2; Γc = −Bc). Default 1, range (0, 100].
    pub input_distribution: f32,
    /// [(kg/m³)²/s] Qc, input noise covariance (Table 13.2). Default 0.01, range (0, 1000].
    pub process_noise_density: f32,
    /// [(m/s²)²·s] Rc, measurement noise covariance (Table 13.2, "0.1"). Default 0.1, range (0, 1000].
    pub measurement_noise_density: f32,
    /// [kg/m³] x(t = 0) (Table 13.2). Default 0, range [0, 100].
    pub initial_density_kg_m3: f32,
    /// [(kg/m³)²] P(t = 0) (Table 13.2). Default 0, range [0, 1e4].
    pub initial_variance_kg2_m6: f32,
    /// Samples N of the airspeed line fit (3 = thesis 13.48). Default 101 (2 s at 50 Hz), range [3, 128].
    pub derivative_window_samples: u16,
    /// \[s\] a gap between air-data samples longer than this restarts the fit window. Default 0.1, range (0, 10].
    pub max_sample_gap_s: f32,
    /// \[s\] corrections needed before the estimate is flagged valid. Default 60, range [0, 1e5].
    pub settle_time_s: f32,
}

impl Default for DensityEkfParams {
    #[allow(clippy::approx_constant)] // S = 3.14 m² (Table 9.1), not π
    fn default() -> Self {
        Self {
            mass_kg: 201.413,
            canopy_area_m2: 3.14,
            drag_coefficient: 0.3101,
            gravity_mps2: 1.352,
            density_decay_per_m: 5.12e-5,
            input_distribution: 1.0,
            process_noise_density: 0.01,
            measurement_noise_density: 0.1,
            initial_density_kg_m3: 0.0,
            initial_variance_kg2_m6: 0.0,
            derivative_window_samples: 101,
            max_sample_gap_s: 0.1,
            settle_time_s: 60.0,
        }
    }
}

impl DensityEkfParams {
    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let oc = |v: f32, hi: f32| v > 0.0 && v <= hi;
        check("fsw.density.mass_kg", self.mass_kg, oc(self.mass_kg, 1e4), "(0, 10000]")?;
        let v = self.canopy_area_m2;
        check("fsw.density.canopy_area_m2", v, oc(v, 1000.0), "(0, 1000]")?;
        let v = self.drag_coefficient;
        check("fsw.density.drag_coefficient", v, oc(v, 10.0), "(0, 10]")?;
        let v = self.gravity_mps2;
        check("fsw.density.gravity_mps2", v, oc(v, 30.0), "(0, 30]")?;
        let v = self.density_decay_per_m;
        check(
            "fsw.density.density_decay_per_m",
            v,
            (0.0..=1e-2).contains(&v),
            "[0, 1e-2]",
        )?;
        let v = self.input_distribution;
        check("fsw.density.input_distribution", v, oc(v, 100.0), "(0, 100]")?;
        let v = self.process_noise_density;
        check("fsw.density.process_noise_density", v, oc(v, 1000.0), "(0, 1000]")?;
        let v = self.measurement_noise_density;
        check("fsw.density.measurement_noise_density", v, oc(v, 1000.0), "(0, 1000]")?;
        let v = self.initial_density_kg_m3;
        check(
            "fsw.density.initial_density_kg_m3",
            v,
            (0.0..=100.0).contains(&v),
            "[0, 100]",
        )?;
        let v = self.initial_variance_kg2_m6;
        check(
            "fsw.density.initial_variance_kg2_m6",
            v,
            (0.0..=1e4).contains(&v),
            "[0, 1e4]",
        )?;
        let n = self.derivative_window_samples;
        check(
            "fsw.density.derivative_window_samples",
            f32::from(n),
            (3..=MAX_WINDOW_SAMPLES as u16).contains(&n),
            "[3, 128]",
        )?;
        let v = self.max_sample_gap_s;
        check("fsw.density.max_sample_gap_s", v, oc(v, 10.0), "(0, 10]")?;
        let v = self.settle_time_s;
        check("fsw.density.settle_time_s", v, (0.0..=1e5).contains(&v), "[0, 1e5]")?;
        Ok(())
    }
}

/// One air-data sample for the filter.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DensityMeasurement {
    /// \[µs\] time of validity since release.
    pub time_us: u64,
    /// [m/s] measured airspeed Va_m (13.19). Invalid: NaN or ≤ 0.
    pub airspeed_mps: f32,
    /// \[rad\] air-relative flight-path angle γa, positive climbing (13.41). Invalid: NaN or |γa| ≥ π/2.
    pub flight_path_angle_rad: f32,
    /// Sample is usable.
    pub valid: bool,
}

impl From<&interfaces::AirData> for DensityMeasurement {
    fn from(a: &interfaces::AirData) -> Self {
        Self {
            time_us: a.header.time_us,
            airspeed_mps: a.airspeed_mps,
            flight_path_angle_rad: a.flight_path_angle_rad,
            valid: a.valid,
        }
    }
}

/// Output of the density filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityEstimate {
    /// \[µs\] time of validity: the newest sample used (0 before any).
    pub time_us: u64,
    /// [kg/m³] density estimate at `time_us` (x̂ propagated from the fit centre).
    pub density_kg_m3: f32,
    /// [kg/m³] filter standard deviation √P (P(0) = 0 in the thesis: small early values
    /// do not mean convergence, see `valid`).
    pub sigma_kg_m3: f32,
    /// [m/s²] airspeed rate V̇a_m of the last correction (13.48, line fit). NaN before any.
    pub airspeed_rate_mps2: f32,
    /// [m/s²] innovation v_k of the last correction (13.53). NaN before any.
    pub innovation_mps2: f32,
    /// The filter has made corrections for at least `settle_time_s`.
    pub valid: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sample {
    time_us: u64,
    airspeed_mps: f32,
    gamma_rad: f32,
}

/// The density EKF and its airspeed history.
#[derive(Debug, Clone, PartialEq)]
pub struct DensityEkf {
    params: DensityEkfParams,
    window: [Sample; MAX_WINDOW_SAMPLES],
    /// Next slot to write.
    head: usize,
    /// Samples in the window.
    len: usize,
    last_sample_us: Option<u64>,
    /// \[µs\] time of x, P (fit centre of the last correction).
    state_time_us: Option<i64>,
    x: f32,
    p: f32,
    /// [1/s] A_c of the last step (to propagate the output to the newest sample).
    a_c: f32,
    /// \[s\] newest sample time minus state time.
    output_lag_s: f32,
    corrected_s: f32,
    last_rate: f32,
    last_innovation: f32,
}

impl DensityEkf {
    /// A filter at its initial conditions (Table 13.2: x = x(0), P = P(0)).
    pub fn new(params: &DensityEkfParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// [`DensityEkf::new`] for parameters already checked (part of a validated
    /// [`crate::FswConfig`]): the filter at its initial conditions.
    #[inline(always)]
    pub(crate) fn from_checked(params: &DensityEkfParams) -> Self {
        Self {
            params: *params,
            window: [Sample::default(); MAX_WINDOW_SAMPLES],
            head: 0,
            len: 0,
            last_sample_us: None,
            state_time_us: None,
            x: params.initial_density_kg_m3,
            p: params.initial_variance_kg2_m6,
            a_c: 0.0,
            output_lag_s: 0.0,
            corrected_s: 0.0,
            last_rate: f32::NAN,
            last_innovation: f32::NAN,
        }
    }

    /// Back to the state right after [`DensityEkf::new`].
    pub fn reset(&mut self) {
        let params = self.params;
        *self = Self::from_checked(&params);
    }

    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &DensityEkfParams {
        &self.params
    }

    /// The current estimate, without a new sample.
    #[must_use]
    pub fn telemetry(&self) -> DensityEstimate {
        let params = &self.params;
        let grow = libm::expf(self.a_c * self.output_lag_s);
        DensityEstimate {
            time_us: self.last_sample_us.unwrap_or(0),
            density_kg_m3: self.x * grow,
            sigma_kg_m3: libm::sqrtf(self.p.max(0.0)) * grow,
            airspeed_rate_mps2: self.last_rate,
            innovation_mps2: self.last_innovation,
            valid: self.state_time_us.is_some() && self.corrected_s >= params.settle_time_s && self.x > 0.0,
        }
    }

    /// Feed one air-data sample (the latest one; repeats and invalid samples change nothing)
    /// and return the estimate.
    pub fn step(&mut self, m: &DensityMeasurement) -> DensityEstimate {
        let params = self.params;
        let usable = m.valid
            && m.airspeed_mps.is_finite()
            && m.airspeed_mps > 0.0
            && m.flight_path_angle_rad.is_finite()
            && m.flight_path_angle_rad.abs() < core::f32::consts::FRAC_PI_2;
        let newer = self.last_sample_us.is_none_or(|t| m.time_us > t);
        if !(usable && newer) {
            return self.telemetry();
        }
        if let Some(t) = self.last_sample_us {
            if (m.time_us - t) as f32 * 1e-6 > params.max_sample_gap_s {
                self.len = 0;
            }
        }
        self.push(Sample {
            time_us: m.time_us,
            airspeed_mps: m.airspeed_mps,
            gamma_rad: m.flight_path_angle_rad,
        });
        self.last_sample_us = Some(m.time_us);
        let n = usize::from(params.derivative_window_samples).clamp(3, MAX_WINDOW_SAMPLES);
        if self.len >= n {
            if let Some(fit) = self.fit(n, m.time_us) {
                self.correct(&params, &fit, m.time_us);
            }
        } else if let Some(ts) = self.state_time_us {
            self.output_lag_s = (m.time_us as i64 - ts) as f32 * 1e-6;
        }
        self.telemetry()
    }

    fn push(&mut self, s: Sample) {
        if let Some(slot) = self.window.get_mut(self.head) {
            *slot = s;
        }
        self.head = (self.head + 1) % MAX_WINDOW_SAMPLES;
        self.len = (self.len + 1).min(MAX_WINDOW_SAMPLES);
    }

    /// Least-squares line through the newest `n` samples (13.48 generalised): centre time
    /// offset \[s\] from the newest sample, mean airspeed, slope, mean flight-path angle.
    fn fit(&self, n: usize, newest_us: u64) -> Option<Fit> {
        let mut st = 0.0f32;
        let mut sv = 0.0f32;
        let mut sg = 0.0f32;
        for i in 0..n {
            let s = self
                .window
                .get((self.head + MAX_WINDOW_SAMPLES - 1 - i) % MAX_WINDOW_SAMPLES)?;
            st += (s.time_us as i64 - newest_us as i64) as f32 * 1e-6;
            sv += s.airspeed_mps;
            sg += s.gamma_rad;
        }
        let nf = n as f32;
        let (tc, vc, gc) = (st / nf, sv / nf, sg / nf);
        let mut sxx = 0.0f32;
        let mut sxy = 0.0f32;
        for i in 0..n {
            let s = self
                .window
                .get((self.head + MAX_WINDOW_SAMPLES - 1 - i) % MAX_WINDOW_SAMPLES)?;
            let dt = (s.time_us as i64 - newest_us as i64) as f32 * 1e-6 - tc;
            sxx += dt * dt;
            sxy += dt * (s.airspeed_mps - vc);
        }
        if sxx.is_nan() || sxx <= 0.0 {
            return None;
        }
        let fit = Fit {
            centre_offset_s: tc,
            airspeed_mps: vc,
            airspeed_rate_mps2: sxy / sxx,
            gamma_rad: gc,
        };
        fit.airspeed_rate_mps2.is_finite().then_some(fit)
    }

    /// One prediction (13.49–13.50) and correction (13.51–13.55) at the fit centre.
    fn correct(&mut self, params: &DensityEkfParams, fit: &Fit, newest_us: u64) {
        let centre_us = newest_us as i64 + libm::roundf(fit.centre_offset_s * 1e6) as i64;
        let nominal_dt = params.max_sample_gap_s.min(0.02);
        let dt = match self.state_time_us {
            Some(t) => (centre_us - t) as f32 * 1e-6,
            None => nominal_dt,
        };
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let (sin_g, va) = (libm::sinf(fit.gamma_rad), fit.airspeed_mps);
        // 13.43: A_c = −b·Va·sin γa.
        let a_c = -params.density_decay_per_m * va * sin_g;
        let phi = libm::expf(a_c * dt);
        // Q_d = Γc·Qc·Γcᵀ·Δt with Γc = −Bc; R_d = Rc/Δt (list under 13.47).
        let q_d = params.input_distribution * params.input_distribution * params.process_noise_density * dt;
        let r_d = params.measurement_noise_density / dt;
        // 13.49 and 13.50 with E[w] = 0 (see module doc).
        let p_pred = phi * self.p * phi + q_d;
        let x_pred = phi * self.x;
        // 13.46, 13.47: H0 = −g·sin γa, H1 = −Va²·S·C_D/(2m).
        let h0 = -params.gravity_mps2 * sin_g;
        let h1 = -va * va * params.canopy_area_m2 * params.drag_coefficient / (2.0 * params.mass_kg);
        // 13.51: K = P·H1ᵀ·(H1·P·H1ᵀ + R_d)⁻¹.
        let k = p_pred * h1 / (h1 * p_pred * h1 + r_d);
        // 13.52, 13.53: z = H1·x + H0, v = V̇a_m − z.
        let v = fit.airspeed_rate_mps2 - (h1 * x_pred + h0);
        // 13.54 and the Joseph form 13.55.
        let x_new = x_pred + k * v;
        let one_kh = 1.0 - k * h1;
        let p_new = one_kh * p_pred * one_kh + k * r_d * k;
        if !(x_new.is_finite() && p_new.is_finite() && a_c.is_finite()) {
            return;
        }
        self.x = x_new;
        self.p = p_new;
        self.a_c = a_c;
        self.output_lag_s = -fit.centre_offset_s;
        self.state_time_us = Some(centre_us);
        self.corrected_s += dt;
        self.last_rate = fit.airspeed_rate_mps2;
        self.last_innovation = v;
    }
}

#[derive(Debug, Clone, Copy)]
struct Fit {
    centre_offset_s: f32,
    airspeed_mps: f32,
    airspeed_rate_mps2: f32,
    gamma_rad: f32,
}

#[cfg(test)]
mod tests;
