//! Navigation parameters: one documented struct, checked once (keys under `[fsw.nav]`).

use interfaces::thesis;
use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};

/// What the navigator hands to guidance and control.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NavMode {
    /// Kalman filters on position/velocity, canopy and payload attitude, filtered air data.
    #[default]
    Filter,
    /// The latest measurements, held until the next sample (the thesis' idealised "all
    /// states known" case when the plant runs with perfect sensors). Bit-identical to the
    /// former `MeasuredState`.
    PassThrough,
}

/// Parameters of the navigator. Measurement σ's default to the plant's sensor defaults
/// (`plant::params::SensorParams`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NavParams {
    /// Filter or pass-through. Default `filter`. Meant to stay fixed for a run.
    pub mode: NavMode,
    /// \[m\] nav-fix position noise σ per axis. Default 1.0, range (0, 1000].
    pub fix_position_sigma_m: f32,
    /// [m/s] nav-fix ground-velocity noise σ per axis. Default 0.1, range (0, 100].
    pub fix_velocity_sigma_mps: f32,
    /// [m/s²] Singer model: RMS horizontal (N, E) acceleration of C. Default 0.5, range (0, 50].
    pub accel_sigma_horizontal_mps2: f32,
    /// [m/s²] Singer model: RMS vertical (D) acceleration of C. Default 0.2, range (0, 50].
    pub accel_sigma_vertical_mps2: f32,
    /// \[s\] Singer model: correlation time of the acceleration. Default 5, range [0.1, 1000].
    pub accel_time_constant_s: f32,
    /// \[deg\] attitude-sample Euler angle noise σ (canopy and payload). Default 1.0, range (0, 90].
    pub attitude_sigma_deg: f32,
    /// [deg/s] attitude-sample body-rate noise σ (canopy). Default 0.1, range [0, 100].
    pub rate_sigma_dps: f32,
    /// [deg/√s] extra angle random walk of the attitude filters (covers rate
    /// discretisation, the gyro scale factor and timing). Default 0.05, range [0, 100].
    pub attitude_random_walk_deg_rts: f32,
    /// \[Hz\] optional first-order low-pass cut-off on the canopy body rates handed to the
    /// NDI law; 0 passes the measured rates through without lag. Default 0, range [0, 1000].
    pub canopy_rate_cutoff_hz: f32,
    /// \[Hz\] payload gyro low-pass cut-off f_cut of thesis eq. 12.25 (ω_c = 2π·f_cut).
    /// Default 10, range (0, 1000].
    pub gyro_cutoff_hz: f32,
    /// [rad/√s] gyro rate-noise density σ_gv (eq. 12.23). Default √10·1e-7, range [0, 1].
    pub gyro_sigma_v: f32,
    /// [deg/h] initial gyro-bias σ per axis of the payload attitude filter. Default 10,
    /// range [0, 36000].
    pub gyro_bias_initial_sigma_dph: f32,
    /// [rad/s^1.5] gyro-bias random-walk density of the payload attitude filter (the
    /// thesis' σ_gu = √10·1e-10 inflated so the bias state also absorbs the scale-factor
    /// error χ_g·ω of slow manoeuvres). Default 1e-6, range [0, 1].
    pub gyro_bias_random_walk: f32,
    /// [m/s] airspeed noise σ. Default 0.2, range (0, 100].
    pub airspeed_sigma_mps: f32,
    /// \[deg\] α, β noise σ. Default 1.0, range (0, 90].
    pub air_angle_sigma_deg: f32,
    /// \[Hz\] first-order low-pass cut-off on airspeed, α, β; 0 holds the latest sample
    /// unfiltered. Default 1, range [0, 1000].
    pub air_data_cutoff_hz: f32,
}

impl Default for NavParams {
    fn default() -> Self {
        Self {
            mode: NavMode::Filter,
            fix_position_sigma_m: 1.0,
            fix_velocity_sigma_mps: thesis::GROUND_VELOCITY_SIGMA_MPS as f32,
            accel_sigma_horizontal_mps2: 0.5,
            accel_sigma_vertical_mps2: 0.2,
            accel_time_constant_s: 5.0,
            attitude_sigma_deg: thesis::ORIENTATION_SIGMA_DEG as f32,
            rate_sigma_dps: 0.1,
            attitude_random_walk_deg_rts: 0.05,
            canopy_rate_cutoff_hz: 0.0,
            gyro_cutoff_hz: 10.0,
            // √10·1e-7 (thesis 12.23, `thesis::GYRO_SIGMA_V_RAD_PER_SQRT_S`) written to 8
            // digits: one ulp above the f32 of the exact value; kept, so logs stay identical.
            gyro_sigma_v: 3.162_277_7e-7,
            gyro_bias_initial_sigma_dph: 10.0,
            gyro_bias_random_walk: 1.0e-6,
            airspeed_sigma_mps: thesis::AIRSPEED_SIGMA_MPS as f32,
            air_angle_sigma_deg: 1.0,
            air_data_cutoff_hz: 1.0,
        }
    }
}

impl NavParams {
    /// Check every parameter against its range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let oc = |v: f32, hi: f32| v > 0.0 && v <= hi;
        let cc = |v: f32, lo: f32, hi: f32| v >= lo && v <= hi;
        let v = self.fix_position_sigma_m;
        check("fsw.nav.fix_position_sigma_m", v, oc(v, 1000.0), "(0, 1000]")?;
        let v = self.fix_velocity_sigma_mps;
        check("fsw.nav.fix_velocity_sigma_mps", v, oc(v, 100.0), "(0, 100]")?;
        let v = self.accel_sigma_horizontal_mps2;
        check("fsw.nav.accel_sigma_horizontal_mps2", v, oc(v, 50.0), "(0, 50]")?;
        let v = self.accel_sigma_vertical_mps2;
        check("fsw.nav.accel_sigma_vertical_mps2", v, oc(v, 50.0), "(0, 50]")?;
        let v = self.accel_time_constant_s;
        check("fsw.nav.accel_time_constant_s", v, cc(v, 0.1, 1000.0), "[0.1, 1000]")?;
        let v = self.attitude_sigma_deg;
        check("fsw.nav.attitude_sigma_deg", v, oc(v, 90.0), "(0, 90]")?;
        let v = self.rate_sigma_dps;
        check("fsw.nav.rate_sigma_dps", v, cc(v, 0.0, 100.0), "[0, 100]")?;
        let v = self.attitude_random_walk_deg_rts;
        check("fsw.nav.attitude_random_walk_deg_rts", v, cc(v, 0.0, 100.0), "[0, 100]")?;
        let v = self.canopy_rate_cutoff_hz;
        check("fsw.nav.canopy_rate_cutoff_hz", v, cc(v, 0.0, 1000.0), "[0, 1000]")?;
        let v = self.gyro_cutoff_hz;
        check("fsw.nav.gyro_cutoff_hz", v, oc(v, 1000.0), "(0, 1000]")?;
        let v = self.gyro_sigma_v;
        check("fsw.nav.gyro_sigma_v", v, cc(v, 0.0, 1.0), "[0, 1]")?;
        let v = self.gyro_bias_initial_sigma_dph;
        check(
            "fsw.nav.gyro_bias_initial_sigma_dph",
            v,
            cc(v, 0.0, 36_000.0),
            "[0, 36000]",
        )?;
        let v = self.gyro_bias_random_walk;
        check("fsw.nav.gyro_bias_random_walk", v, cc(v, 0.0, 1.0), "[0, 1]")?;
        let v = self.airspeed_sigma_mps;
        check("fsw.nav.airspeed_sigma_mps", v, oc(v, 100.0), "(0, 100]")?;
        let v = self.air_angle_sigma_deg;
        check("fsw.nav.air_angle_sigma_deg", v, oc(v, 90.0), "(0, 90]")?;
        let v = self.air_data_cutoff_hz;
        check("fsw.nav.air_data_cutoff_hz", v, cc(v, 0.0, 1000.0), "[0, 1000]")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_out_of_range_is_named() {
        assert!(NavParams::default().validate().is_ok());
        let p = NavParams {
            gyro_cutoff_hz: 0.0,
            ..NavParams::default()
        };
        assert_eq!(p.validate().map_err(|e| e.key), Err("fsw.nav.gyro_cutoff_hz"));
        let p = NavParams {
            fix_position_sigma_m: f32::NAN,
            ..NavParams::default()
        };
        assert_eq!(p.validate().map_err(|e| e.key), Err("fsw.nav.fix_position_sigma_m"));
    }
}
