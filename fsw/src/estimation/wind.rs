//! Wind by direct computation, its low-pass filter and its predicted error (thesis §13.1.1–13.1.3).
//!
//! Readings of the (garbled) thesis equations, NED frame (x North, y East, z Down), γa positive
//! climbing (a descending parafoil has γa < 0), χa from North towards East:
//!
//! * 13.1: ṙ = Va·[cos γa cos χa, cos γa sin χa, −sin γa] + w, so the air-relative velocity is
//!   v_air = Va·[cos γa cos χa, cos γa sin χa, −sin γa] (its Down component −Va sin γa > 0 when
//!   descending).
//! * 13.2 / 13.22–13.24: w = v_ground − v_air, i.e. wx = ẋ − Va cos γa cos χa,
//!   wy = ẏ − Va cos γa sin χa, wz = ż + Va sin γa.
//! * 13.5–13.7: Σw = Hw Σx Hwᵀ with Σx = diag(σx², σy², σz², σVa², σγa², σχa²) (13.6 prints σ on
//!   the diagonal; it must be variances for 13.8–13.13 to follow) and, columns (ẋ, ẏ, ż, Va, γa, χa),
//!
//!   ```text
//!   Hw = | 1 0 0  −cγ cχ   Va sγ cχ    Va cγ sχ |
//!        | 0 1 0  −cγ sχ   Va sγ sχ   −Va cγ cχ |
//!        | 0 0 1    sγ     Va cγ        0       |
//!   ```
//!
//!   Its entries are 13.8–13.13 (checked against the product in the tests).
//! * 13.14: e² = tr Σw = σx² + σy² + σz² + σVa² + Va²(σγa² + σχa² cos² γa); with the Table 13.1
//!   noises (σ_ground = 0.1 m/s, σVa = 0.2 m/s, σγa = σχa = 1°) this is 13.15,
//!   e² = 0.07 + 0.0003·Va²(1 + cos² γa) (0.0003 ≈ (π/180)²).
//! * 13.35: ẇf = ωc (wm − wf). The thesis writes the gain as its "cut frequency" fc = 0.1 Hz; we
//!   read it as a first-order low-pass with −3 dB frequency fc, ωc = 2π fc (τ = 1.59 s). (The
//!   literal reading, gain fc in 1/s, τ = 10 s, is `cutoff_hz = 0.1 / 2π`.) Discretised exactly
//!   for a measurement held over the step (zero-order hold): wf ← wf + α (wm − wf),
//!   α = 1 − exp(−2π fc Δt).
//!
//! The thesis gives the error of the raw estimate only. For the filtered estimate we add (our
//! extension) the covariance of the same filter driven by white, sample-independent noise:
//! Pf ← (1 − α)² Pf + α² Σw. It ignores the filter's lag behind a changing wind (≈ τ·dw/dt) and
//! is only right if every call brings new, independent samples (call once per new fix).
//!
//! One point or two: the thesis treats the parafoil as a point (3 DOF). In the simulator the
//! navigation fix gives the ground velocity of the joint C and the air data the airspeed, γa, χa
//! of the canopy mass centre P, which moves relative to C by T_Pᵀ(ω_P × r_CP) (|r_CP| ≈ 1.3 m).
//! In a steady glide that is ≈ 0, but the canopy pitches at up to 130 °/s in the release
//! transient and swings in gusts: taken as one point, the raw wind is then off by up to 3 m/s.
//! With `lever_arm_compensation` (default) the caller passes the ground velocity of P,
//! v_C + T_Pᵀ(ω_P × r_CP), from the canopy attitude and rates and the on-board geometry
//! ([`crate::Fsw`] does); off, 13.22–13.24 take v_C as printed (the thesis' point).

use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};

/// Parameters of the wind estimator (keys under `fsw.wind_estimation`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindEstimatorParams {
    /// \[Hz\] cut-off frequency fc of the low-pass 13.35 (ωc = 2π fc). Thesis 0.1, range (0, 100].
    pub cutoff_hz: f32,
    /// [m/s] 1-σ airspeed error σVa (Table 13.1). Thesis 0.2, range [0, 100].
    pub airspeed_sigma_mps: f32,
    /// \[rad\] 1-σ error of γa and of χa, σγa = σχa (Table 13.1). Thesis 1° = 0.017453, range [0, 1].
    pub air_angle_sigma_rad: f32,
    /// [m/s] 1-σ error of each ground-velocity component σx = σy = σz (Table 13.1). Thesis 0.1,
    /// range [0, 100].
    pub ground_velocity_sigma_mps: f32,
    /// Use the ground velocity of the air-data point P, not of the fix's point C (module doc).
    /// Default true; false is the thesis' point-mass reading.
    pub lever_arm_compensation: bool,
}

impl Default for WindEstimatorParams {
    fn default() -> Self {
        Self {
            cutoff_hz: 0.1,
            airspeed_sigma_mps: 0.2,
            air_angle_sigma_rad: core::f32::consts::PI / 180.0,
            ground_velocity_sigma_mps: 0.1,
            lever_arm_compensation: true,
        }
    }
}

impl WindEstimatorParams {
    /// Check every parameter against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = self.cutoff_hz;
        check("fsw.wind_estimation.cutoff_hz", f, f > 0.0 && f <= 100.0, "(0, 100]")?;
        let s = self.airspeed_sigma_mps;
        check(
            "fsw.wind_estimation.airspeed_sigma_mps",
            s,
            (0.0..=100.0).contains(&s),
            "[0, 100]",
        )?;
        let s = self.air_angle_sigma_rad;
        check(
            "fsw.wind_estimation.air_angle_sigma_rad",
            s,
            (0.0..=1.0).contains(&s),
            "[0, 1]",
        )?;
        let s = self.ground_velocity_sigma_mps;
        check(
            "fsw.wind_estimation.ground_velocity_sigma_mps",
            s,
            (0.0..=100.0).contains(&s),
            "[0, 100]",
        )?;
        Ok(())
    }
}

/// One set of measurements for the direct computation 13.2 (same time of validity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindMeasurement {
    /// [m/s] NED ground velocity (in the SIL: of joint C, from the navigation fix). Invalid: NaN.
    pub ground_velocity_ned_mps: [f32; 3],
    /// [m/s] airspeed Va (in the SIL: of the canopy mass centre P), ≥ 0. Invalid: NaN.
    pub airspeed_mps: f32,
    /// \[rad\] air-relative flight-path angle γa, positive climbing, in [−π/2, π/2]. Invalid: NaN.
    pub flight_path_angle_rad: f32,
    /// \[rad\] air-relative heading χa from North towards East (any finite value). Invalid: NaN.
    pub heading_angle_rad: f32,
}

/// Output of one [`WindEstimator::step`]. When `valid` is false every number is NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindEstimate {
    /// [m/s] NED wind from this step's measurements alone (13.22–13.24). Invalid: NaN.
    pub wind_raw_ned_mps: [f32; 3],
    /// [m/s] NED wind after the low-pass 13.35. Invalid: NaN.
    pub wind_filtered_ned_mps: [f32; 3],
    /// [m/s] predicted 1-σ error of the raw wind per NED axis, √diag Σw (13.8–13.10). Invalid: NaN.
    pub predicted_error_sigma_ned_mps: [f32; 3],
    /// [m/s] predicted total error of the raw wind e = √tr Σw (13.14). Invalid: NaN.
    pub predicted_error_mps: f32,
    /// [m/s] predicted 1-σ error of the filtered wind per NED axis (white-noise propagation
    /// through the filter; our extension, see the module doc). Invalid: NaN.
    pub filtered_error_sigma_ned_mps: [f32; 3],
    /// [m/s] predicted total error of the filtered wind, √tr Pf. Invalid: NaN.
    pub filtered_error_mps: f32,
    /// The inputs were usable and the numbers above are set.
    pub valid: bool,
}

impl WindEstimate {
    /// The output of a step whose inputs were unusable.
    pub const INVALID: Self = Self {
        wind_raw_ned_mps: [f32::NAN; 3],
        wind_filtered_ned_mps: [f32::NAN; 3],
        predicted_error_sigma_ned_mps: [f32::NAN; 3],
        predicted_error_mps: f32::NAN,
        filtered_error_sigma_ned_mps: [f32::NAN; 3],
        filtered_error_mps: f32::NAN,
        valid: false,
    };
}

/// Air-relative velocity in NED from Va, γa, χa (13.1): Va·[cos γa cos χa, cos γa sin χa, −sin γa].
#[must_use]
pub fn air_velocity_ned_mps(airspeed_mps: f32, flight_path_angle_rad: f32, heading_angle_rad: f32) -> [f32; 3] {
    let (sg, cg) = (libm::sinf(flight_path_angle_rad), libm::cosf(flight_path_angle_rad));
    let (sc, cc) = (libm::sinf(heading_angle_rad), libm::cosf(heading_angle_rad));
    [airspeed_mps * cg * cc, airspeed_mps * cg * sc, -airspeed_mps * sg]
}

/// Wind by direct computation, w = v_ground − v_air (13.2, 13.22–13.24), NED [m/s].
#[must_use]
pub fn wind_direct_ned_mps(m: &WindMeasurement) -> [f32; 3] {
    let a = air_velocity_ned_mps(m.airspeed_mps, m.flight_path_angle_rad, m.heading_angle_rad);
    let g = m.ground_velocity_ned_mps;
    [g[0] - a[0], g[1] - a[1], g[2] - a[2]]
}

/// Covariance Σw = Hw Σx Hwᵀ of the direct wind (13.5–13.13) [m²/s²], NED, for the noises of
/// `params` at the flight condition (Va, γa, χa).
#[must_use]
pub fn wind_error_covariance(
    params: &WindEstimatorParams,
    airspeed_mps: f32,
    flight_path_angle_rad: f32,
    heading_angle_rad: f32,
) -> [[f32; 3]; 3] {
    let (sg, cg) = (libm::sinf(flight_path_angle_rad), libm::cosf(flight_path_angle_rad));
    let (sc, cc) = (libm::sinf(heading_angle_rad), libm::cosf(heading_angle_rad));
    let va = airspeed_mps;
    let sx2 = params.ground_velocity_sigma_mps * params.ground_velocity_sigma_mps;
    let sv2 = params.airspeed_sigma_mps * params.airspeed_sigma_mps;
    let sa2 = params.air_angle_sigma_rad * params.air_angle_sigma_rad;
    let (sgam2, schi2) = (sa2, sa2);
    let va2 = va * va;
    // 13.8–13.10
    let c11 = sx2 + sv2 * cg * cg * cc * cc + sgam2 * va2 * sg * sg * cc * cc + schi2 * va2 * cg * cg * sc * sc;
    let c22 = sx2 + sv2 * cg * cg * sc * sc + sgam2 * va2 * sg * sg * sc * sc + schi2 * va2 * cg * cg * cc * cc;
    let c33 = sx2 + sv2 * sg * sg + sgam2 * va2 * cg * cg;
    // 13.11–13.13
    let c12 = sc * cc * (sv2 * cg * cg + sgam2 * va2 * sg * sg - schi2 * va2 * cg * cg);
    let c13 = cg * sg * cc * (-sv2 + sgam2 * va2);
    let c23 = cg * sg * sc * (-sv2 + sgam2 * va2);
    [[c11, c12, c13], [c12, c22, c23], [c13, c23, c33]]
}

/// Predicted total error e = √(3σ_ground² + σVa² + Va²(σγa² + σχa² cos² γa)) [m/s] (13.14).
#[must_use]
pub fn predicted_error_mps(params: &WindEstimatorParams, airspeed_mps: f32, flight_path_angle_rad: f32) -> f32 {
    let sx2 = params.ground_velocity_sigma_mps * params.ground_velocity_sigma_mps;
    let sv2 = params.airspeed_sigma_mps * params.airspeed_sigma_mps;
    let sa2 = params.air_angle_sigma_rad * params.air_angle_sigma_rad;
    let cg = libm::cosf(flight_path_angle_rad);
    libm::sqrtf(3.0 * sx2 + sv2 + airspeed_mps * airspeed_mps * (sa2 + sa2 * cg * cg))
}

/// Low-pass gain of one step of 13.35, α = 1 − exp(−2π fc Δt), in [0, 1).
#[must_use]
pub fn lowpass_gain(cutoff_hz: f32, dt_s: f32) -> f32 {
    let a = 1.0 - libm::expf(-core::f32::consts::TAU * cutoff_hz * dt_s);
    a.clamp(0.0, 1.0)
}

fn diag_sqrt(c: &[[f32; 3]; 3]) -> [f32; 3] {
    [
        libm::sqrtf(c[0][0].max(0.0)),
        libm::sqrtf(c[1][1].max(0.0)),
        libm::sqrtf(c[2][2].max(0.0)),
    ]
}

fn trace_sqrt(c: &[[f32; 3]; 3]) -> f32 {
    libm::sqrtf((c[0][0] + c[1][1] + c[2][2]).max(0.0))
}

/// Filter state: the filtered wind and its covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FilterState {
    wind_ned_mps: [f32; 3],
    covariance: [[f32; 3]; 3],
}

/// Direct wind computation with low-pass filter and on-board predicted error.
///
/// First step: the first valid measurement seeds the filter (filtered = raw, its covariance =
/// Σw) and its `dt_s` is ignored. Later steps advance the filter by the time since the last
/// accepted measurement: `dt_s` of rejected calls is added to the next accepted one.
/// An unusable input (non-finite, Va < 0, |γa| > π/2, dt < 0) gives [`WindEstimate::INVALID`],
/// is counted, and leaves the filter as it was.
#[derive(Debug, Clone)]
pub struct WindEstimator {
    params: WindEstimatorParams,
    state: Option<FilterState>,
    pending_dt_s: f32,
    rejected: u32,
    last: WindEstimate,
}

impl WindEstimator {
    /// Build the estimator, checking the parameters first.
    pub fn new(params: &WindEstimatorParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::with_checked_params(params))
    }

    /// [`WindEstimator::new`] for parameters already checked (part of a validated
    /// [`crate::FswConfig`]).
    pub(crate) fn with_checked_params(params: &WindEstimatorParams) -> Self {
        Self {
            params: *params,
            state: None,
            pending_dt_s: 0.0,
            rejected: 0,
            last: WindEstimate::INVALID,
        }
    }

    /// Back to the state right after [`WindEstimator::new`].
    pub fn reset(&mut self) {
        self.state = None;
        self.pending_dt_s = 0.0;
        self.rejected = 0;
        self.last = WindEstimate::INVALID;
    }

    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &WindEstimatorParams {
        &self.params
    }

    /// Output of the last [`WindEstimator::step`] ([`WindEstimate::INVALID`] before any).
    #[must_use]
    pub fn telemetry(&self) -> WindEstimate {
        self.last
    }

    /// [m/s] filtered NED wind held by the filter, `None` before the first valid measurement.
    #[must_use]
    pub fn filtered_wind_ned_mps(&self) -> Option<[f32; 3]> {
        self.state.map(|s| s.wind_ned_mps)
    }

    /// Number of calls whose inputs were rejected since `new`/`reset`.
    #[must_use]
    pub fn rejected_count(&self) -> u32 {
        self.rejected
    }

    /// One step: direct wind (13.2), low-pass (13.35), predicted errors (13.5–13.14).
    /// `dt_s` \[s\] is the time since the previous call (≥ 0).
    pub fn step(&mut self, m: &WindMeasurement, dt_s: f32) -> WindEstimate {
        let dt_ok = dt_s.is_finite() && dt_s >= 0.0;
        let inputs_ok = m.ground_velocity_ned_mps.iter().all(|v| v.is_finite())
            && m.airspeed_mps.is_finite()
            && m.airspeed_mps >= 0.0
            && m.flight_path_angle_rad.is_finite()
            && m.flight_path_angle_rad.abs() <= core::f32::consts::FRAC_PI_2
            && m.heading_angle_rad.is_finite();
        if dt_ok {
            self.pending_dt_s += dt_s;
        }
        if !(dt_ok && inputs_ok) {
            self.rejected = self.rejected.saturating_add(1);
            self.last = WindEstimate::INVALID;
            return self.last;
        }
        let raw = wind_direct_ned_mps(m);
        let cov = wind_error_covariance(
            &self.params,
            m.airspeed_mps,
            m.flight_path_angle_rad,
            m.heading_angle_rad,
        );
        let next = match self.state {
            None => FilterState {
                wind_ned_mps: raw,
                covariance: cov,
            },
            Some(s) => {
                let a = lowpass_gain(self.params.cutoff_hz, self.pending_dt_s);
                let (k_old, k_new) = ((1.0 - a) * (1.0 - a), a * a);
                let mut w = s.wind_ned_mps;
                let mut p = s.covariance;
                for i in 0..3 {
                    w[i] += a * (raw[i] - w[i]);
                    for j in 0..3 {
                        p[i][j] = k_old * p[i][j] + k_new * cov[i][j];
                    }
                }
                FilterState {
                    wind_ned_mps: w,
                    covariance: p,
                }
            }
        };
        if !next.wind_ned_mps.iter().all(|v| v.is_finite()) {
            // Cannot happen with finite inputs; keep the old state rather than store garbage.
            self.rejected = self.rejected.saturating_add(1);
            self.last = WindEstimate::INVALID;
            return self.last;
        }
        self.state = Some(next);
        self.pending_dt_s = 0.0;
        self.last = WindEstimate {
            wind_raw_ned_mps: raw,
            wind_filtered_ned_mps: next.wind_ned_mps,
            predicted_error_sigma_ned_mps: diag_sqrt(&cov),
            predicted_error_mps: trace_sqrt(&cov),
            filtered_error_sigma_ned_mps: diag_sqrt(&next.covariance),
            filtered_error_mps: trace_sqrt(&next.covariance),
            valid: true,
        };
        self.last
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn meas(g: [f32; 3], va: f32, gamma: f32, chi: f32) -> WindMeasurement {
        WindMeasurement {
            ground_velocity_ned_mps: g,
            airspeed_mps: va,
            flight_path_angle_rad: gamma,
            heading_angle_rad: chi,
        }
    }

    #[test]
    fn defaults_are_table_13_1_and_valid() {
        let p = WindEstimatorParams::default();
        assert!(p.validate().is_ok());
        assert_eq!(p.cutoff_hz, 0.1);
        assert_eq!(p.airspeed_sigma_mps, 0.2);
        assert!((p.air_angle_sigma_rad - 0.017_453_3).abs() < 1e-6);
        assert_eq!(p.ground_velocity_sigma_mps, 0.1);
        let bad = WindEstimatorParams { cutoff_hz: 0.0, ..p };
        assert_eq!(bad.validate().map_err(|e| e.key), Err("fsw.wind_estimation.cutoff_hz"));
        let bad = WindEstimatorParams {
            air_angle_sigma_rad: f32::NAN,
            ..p
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn descending_air_velocity_points_down() {
        // γa = −30° (descending), χa = 90° (East): v_air = 10·[0, cos30°, +sin30°].
        let v = air_velocity_ned_mps(10.0, -30f32.to_radians(), 90f32.to_radians());
        assert!(v[0].abs() < 1e-5);
        assert!((v[1] - 8.660_254).abs() < 1e-4);
        assert!((v[2] - 5.0).abs() < 1e-5);
    }

    #[test]
    fn covariance_matches_jacobian_product_and_trace_matches_13_14() {
        let p = WindEstimatorParams::default();
        let (va, g, c) = (18.0f32, -0.45f32, 2.2f32);
        let cov = wind_error_covariance(&p, va, g, c);
        // Hw of 13.7 and Σx of 13.6 (variances), product in f64.
        let (va, g, c) = (f64::from(va), f64::from(g), f64::from(c));
        let h = [
            [
                1.0,
                0.0,
                0.0,
                -g.cos() * c.cos(),
                va * g.sin() * c.cos(),
                va * g.cos() * c.sin(),
            ],
            [
                0.0,
                1.0,
                0.0,
                -g.cos() * c.sin(),
                va * g.sin() * c.sin(),
                -va * g.cos() * c.cos(),
            ],
            [0.0, 0.0, 1.0, g.sin(), va * g.cos(), 0.0],
        ];
        let sa = f64::from(p.air_angle_sigma_rad);
        let sx = [0.01, 0.01, 0.01, 0.04, sa * sa, sa * sa];
        for i in 0..3 {
            for j in 0..3 {
                let r: f64 = (0..6).map(|k| h[i][k] * sx[k] * h[j][k]).sum();
                assert!(
                    (f64::from(cov[i][j]) - r).abs() < 1e-6,
                    "Σw({i},{j}) = {} vs {r}",
                    cov[i][j]
                );
            }
        }
        let e = predicted_error_mps(&p, 18.0, -0.45);
        let tr = cov[0][0] + cov[1][1] + cov[2][2];
        assert!((e * e - tr).abs() < 1e-6);
        // 13.15 with the thesis' rounded numbers: e² = 0.07 + 0.0003·Va²(1 + cos²γa); the
        // thesis rounds (π/180)² = 3.046e-4 to 0.0003, hence 1.1 % here.
        let e15 = 0.07 + 0.0003 * 18.0f64 * 18.0 * (1.0 + (-0.45f64).cos().powi(2));
        assert!((f64::from(e * e) - e15).abs() / e15 < 0.015, "{} vs {e15}", e * e);
    }

    #[test]
    fn first_step_seeds_filter_with_raw_wind() {
        let mut w = WindEstimator::new(&WindEstimatorParams::default()).unwrap();
        let est = w.step(&meas([13.0, 4.0, 6.0], 10.0, -0.5, 0.3), 123.0);
        assert!(est.valid);
        assert_eq!(est.wind_raw_ned_mps, est.wind_filtered_ned_mps);
        assert_eq!(est.predicted_error_sigma_ned_mps, est.filtered_error_sigma_ned_mps);
    }

    #[test]
    fn invalid_input_is_flagged_counted_and_keeps_state() {
        let mut w = WindEstimator::new(&WindEstimatorParams::default()).unwrap();
        let good = meas([13.0, 4.0, 6.0], 10.0, -0.5, 0.3);
        let e0 = w.step(&good, 0.0);
        for bad in [
            meas([f32::NAN, 4.0, 6.0], 10.0, -0.5, 0.3),
            meas([13.0, 4.0, 6.0], -1.0, -0.5, 0.3),
            meas([13.0, 4.0, 6.0], 10.0, 2.0, 0.3),
            meas([13.0, 4.0, 6.0], 10.0, -0.5, f32::INFINITY),
        ] {
            let e = w.step(&bad, 0.1);
            assert!(!e.valid);
            assert!(e.wind_filtered_ned_mps[0].is_nan() && e.predicted_error_mps.is_nan());
        }
        assert!(!w.step(&good, f32::NAN).valid);
        assert!(!w.step(&good, -0.1).valid);
        assert_eq!(w.rejected_count(), 6);
        assert_eq!(w.filtered_wind_ned_mps(), Some(e0.wind_filtered_ned_mps));
        w.reset();
        assert_eq!(w.filtered_wind_ned_mps(), None);
        assert_eq!(w.rejected_count(), 0);
    }
}
