//! The on-board estimation against the truth: navigation, wind, forward prediction and density.

/// Chi-square(6) two-sided 95 % bounds of the NEES of a 6-state estimate, one sample.
pub const NEES_6_BOUNDS_95: (f64, f64) = (1.237_344, 14.449_375);

/// \[s\] attitude figures (camera pointing, payload rates, control torque) are counted
/// from this time on: the first seconds acquire θ_d from the level release attitude.
pub const ATTITUDE_SETTLE_S: f64 = 20.0;

/// [m/s] floor of the true wind speed in the forward-prediction percentage error.
pub const PREDICTION_ERROR_FLOOR_MPS: f64 = 1.0;

/// Density-error windows (issue 4): early = mean |error| over [100, 1000] s; final =
/// mean over the last 1000 s of the flight.
pub const DENSITY_EARLY_WINDOW_S: (f64, f64) = (100.0, 1000.0);
/// \[s\] length of the final density-error window.
pub const DENSITY_FINAL_WINDOW_S: f64 = 1000.0;

/// Running statistics of the on-board estimation, against the truth, once per tick.
#[derive(Debug, Clone, Default)]
pub struct EstimationStats {
    nav_position_error_max_m: Option<f64>,
    nav_velocity_error_max_mps: Option<f64>,
    nav_heading_error_max_deg: Option<f64>,
    nees_sum: f64,
    nees_samples: u64,
    nees_inside: u64,
    wind_error_sum: f64,
    wind_error_predicted_sum: f64,
    wind_samples: u64,
    wind_error_max_mps: Option<f64>,
    wind_prediction_error_max_pct: Option<f64>,
    /// (time \[s\], |density error| [%]) at every tick with an estimate.
    density_errors: Vec<(f64, f64)>,
    /// The last tick's values (NaN where not available), for the run's series.
    pub last: EstimationSample,
}

/// One tick's estimation errors (NaN where not available).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimationSample {
    /// \[m\] |position error|.
    pub nav_position_error_m: f64,
    /// [m/s] |velocity error|.
    pub nav_velocity_error_mps: f64,
    /// \[deg\] |heading error|.
    pub nav_heading_error_deg: f64,
    /// [m/s] |wind error| (raw estimate).
    pub wind_error_mps: f64,
    /// [m/s] predicted wind error (13.14).
    pub wind_error_predicted_mps: f64,
    /// [%] forward-prediction error of the horizontal wind.
    pub wind_prediction_error_pct: f64,
    /// [%] |density error|.
    pub density_error_pct: f64,
}

impl Default for EstimationSample {
    fn default() -> Self {
        Self {
            nav_position_error_m: f64::NAN,
            nav_velocity_error_mps: f64::NAN,
            nav_heading_error_deg: f64::NAN,
            wind_error_mps: f64::NAN,
            wind_error_predicted_mps: f64::NAN,
            wind_prediction_error_pct: f64::NAN,
            density_error_pct: f64::NAN,
        }
    }
}

fn max_opt(m: &mut Option<f64>, v: f64) {
    if v.is_finite() {
        *m = Some(m.map_or(v, |x| x.max(v)));
    }
}

/// Logistic wind profile 13.33 with a2, a3 in km and h in m: a1 / (1 + e^((a2 − h)/a3)).
#[must_use]
pub fn logistic_wind_mps(a1_mps: f64, a2_km: f64, a3_km: f64, altitude_m: f64) -> f64 {
    a1_mps / (1.0 + ((a2_km - altitude_m * 1e-3) / a3_km).exp())
}

/// NEES eᵀP⁻¹e of a 6-vector against a covariance given as its upper triangle (row by
/// row); `None` when P is not positive definite or holds NaN.
#[must_use]
#[allow(clippy::needless_range_loop)] // the index form mirrors the matrix algebra
pub fn nees6(error: &[f64; 6], upper: &[f32; 21]) -> Option<f64> {
    let mut p = [[0.0f64; 6]; 6];
    let mut k = 0;
    for i in 0..6 {
        for j in i..6 {
            let v = f64::from(upper[k]);
            p[i][j] = v;
            p[j][i] = v;
            k += 1;
        }
    }
    // Cholesky P = L·Lᵀ, then NEES = |L⁻¹e|².
    let mut l = [[0.0f64; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let s: f64 = (0..j).map(|m| l[i][m] * l[j][m]).sum();
            if i == j {
                let d = p[i][i] - s;
                #[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must fail too
                if !(d > 0.0) {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (p[i][j] - s) / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; 6];
    for i in 0..6 {
        let s: f64 = (0..i).map(|m| l[i][m] * y[m]).sum();
        y[i] = (error[i] - s) / l[i][i];
    }
    let v: f64 = y.iter().map(|x| x * x).sum();
    v.is_finite().then_some(v)
}

impl EstimationStats {
    /// Take one tick: the fsw telemetry, nav and atmosphere telemetry of the tick and the
    /// truth at the same instant.
    pub fn add(
        &mut self,
        t: &interfaces::FswTelemetry,
        nav: Option<&interfaces::NavTelemetry>,
        atm: Option<&interfaces::AtmosphereTelemetry>,
        truth: &plant::Truth,
    ) {
        let mut e = [0.0f64; 6];
        for i in 0..3 {
            e[i] = f64::from(t.position_ned_m[i]) - truth.position_ned_m[i];
            e[i + 3] = f64::from(t.velocity_ned_mps[i]) - truth.velocity_ned_mps[i];
        }
        let pos_err = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        let vel_err = (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt();
        max_opt(&mut self.nav_position_error_max_m, pos_err);
        max_opt(&mut self.nav_velocity_error_max_mps, vel_err);
        let heading_err = crate::summary::wrap_deg(f64::from(t.heading_rad).to_degrees() - truth.euler_canopy_deg[2]);
        max_opt(&mut self.nav_heading_error_max_deg, heading_err.abs());
        self.last = EstimationSample {
            nav_position_error_m: pos_err,
            nav_velocity_error_mps: vel_err,
            nav_heading_error_deg: heading_err.abs(),
            ..EstimationSample::default()
        };
        if let Some(n) = nav.filter(|n| n.filtering) {
            if let Some(v) = nees6(&e, &n.position_velocity_covariance) {
                self.nees_sum += v;
                self.nees_samples += 1;
                if v >= NEES_6_BOUNDS_95.0 && v <= NEES_6_BOUNDS_95.1 {
                    self.nees_inside += 1;
                }
            }
        }
        let Some(a) = atm else { return };
        let w = truth.wind_ned_mps;
        let raw = a.wind_raw_ned_mps.map(f64::from);
        let err = ((raw[0] - w[0]).powi(2) + (raw[1] - w[1]).powi(2) + (raw[2] - w[2]).powi(2)).sqrt();
        let predicted = f64::from(a.wind_predicted_error_mps);
        if err.is_finite() && predicted.is_finite() {
            self.wind_error_sum += err;
            self.wind_error_predicted_sum += predicted;
            self.wind_samples += 1;
            max_opt(&mut self.wind_error_max_mps, err);
            self.last.wind_error_mps = err;
            self.last.wind_error_predicted_mps = predicted;
        }
        if a.wind_profile_updates > 0 {
            let f = a.wind_profile_fit.map(f64::from);
            let h = truth.altitude_m;
            let speed = logistic_wind_mps(f[0], f[1], f[2], h);
            let pred = [speed * f[3].cos(), speed * f[3].sin()];
            // Relative to the true horizontal wind, floored at 1 m/s so that the calm
            // layers near the ground (0.77 m/s at h = 0 for 13.34) do not turn a few
            // cm/s into hundreds of per cent.
            let true_h = w[0].hypot(w[1]).max(PREDICTION_ERROR_FLOOR_MPS);
            let pct = 100.0 * (pred[0] - w[0]).hypot(pred[1] - w[1]) / true_h;
            max_opt(&mut self.wind_prediction_error_max_pct, pct);
            self.last.wind_prediction_error_pct = pct;
        }
        let rho = f64::from(a.density_est_kg_m3);
        if rho.is_finite() && truth.density_kg_m3 > 0.0 {
            let pct = 100.0 * (rho - truth.density_kg_m3).abs() / truth.density_kg_m3;
            self.density_errors.push((truth.time_s, pct));
            self.last.density_error_pct = pct;
        }
    }

    /// [m, m/s, deg] largest position, velocity and heading estimate errors.
    #[must_use]
    pub fn nav_error_max(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        (
            self.nav_position_error_max_m,
            self.nav_velocity_error_max_mps,
            self.nav_heading_error_max_deg,
        )
    }

    /// (mean NEES, share of samples inside [`NEES_6_BOUNDS_95`]); `None` without a filter.
    #[must_use]
    pub fn nees(&self) -> (Option<f64>, Option<f64>) {
        if self.nees_samples == 0 {
            return (None, None);
        }
        let n = self.nees_samples as f64;
        (Some(self.nees_sum / n), Some(self.nees_inside as f64 / n))
    }

    /// [m/s] (mean error, max error, mean predicted error) of the raw wind estimate.
    #[must_use]
    pub fn wind(&self) -> (Option<f64>, Option<f64>, Option<f64>) {
        if self.wind_samples == 0 {
            return (None, None, None);
        }
        let n = self.wind_samples as f64;
        (
            Some(self.wind_error_sum / n),
            self.wind_error_max_mps,
            Some(self.wind_error_predicted_sum / n),
        )
    }

    /// [%] largest error of the forward-predicted wind after the first profile fit.
    #[must_use]
    pub fn wind_prediction_error_max_pct(&self) -> Option<f64> {
        self.wind_prediction_error_max_pct
    }

    /// [%] (early, final) mean |density error| (see [`DENSITY_EARLY_WINDOW_S`]), for a
    /// flight ending at `end_time_s`.
    #[must_use]
    pub fn density_errors_pct(&self, end_time_s: f64) -> (Option<f64>, Option<f64>) {
        let mean = |lo: f64, hi: f64| {
            let (sum, n) = self
                .density_errors
                .iter()
                .filter(|(t, _)| *t >= lo && *t <= hi)
                .fold((0.0, 0u64), |(s, n), (_, e)| (s + e, n + 1));
            (n > 0).then(|| sum / n as f64)
        };
        (
            mean(DENSITY_EARLY_WINDOW_S.0, DENSITY_EARLY_WINDOW_S.1),
            mean(end_time_s - DENSITY_FINAL_WINDOW_S, end_time_s),
        )
    }
}
