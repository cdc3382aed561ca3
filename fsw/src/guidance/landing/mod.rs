//! Landing at a chosen site (issue 20): the planner's core, pure components on what the fsw
//! knows.
//!
//! * [`glide`]: the glide and turn performance at any altitude, scaled from the airspeed and
//!   sink rate measured now by the on-board exponential density (steady gliding, thesis
//!   §3.1.1 eq. 3.4–3.7).
//! * [`wind`]: the wind below, the profile fit of 13.33 tied to the current estimate.
//! * [`predict`]: the touchdown of a straight glide (32 altitude steps) and the reachable
//!   footprint (16 headings).
//! * [`planner`]: homing, energy management and final approach into the wind, replanned
//!   at a fixed rate with bounded work per tick.
//!
//! Frames: positions [North, East] in metres from the release point (`_ne_m`), altitudes
//! above the ground, headings from North, clockwise positive. Not yet wired into the fsw
//! (config, telemetry, scenarios come later): [`LandingParams`] holds the keys the
//! `[fsw.guidance.landing]` table will carry.

pub mod glide;
pub mod planner;
pub mod predict;
pub mod wind;

pub use glide::{Glide, GlideInput, GlideParams, GlidePerformance, GlidePoint, GlideTrim, TrimInput};
pub use planner::{LandingPhase, LandingPlanner, PlannerInput, PlannerOutput, RetargetReason, MAX_WORK_PER_TICK};
pub use predict::{predict_touchdown, Footprint, Touchdown, FOOTPRINT_HEADINGS, PREDICTION_STEPS};
pub use wind::{WindBelow, WindBlend, WindBlendParams, WindInput};

use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};

/// Parameters of the landing planner, the `[fsw.guidance.landing]` keys (flat, stable).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LandingParams {
    /// \[m\] target North of the release point. Default 0, range [−1e6, 1e6].
    pub target_north_m: f32,
    /// \[m\] target East of the release point. Default 0, range [−1e6, 1e6].
    pub target_east_m: f32,
    /// \[deg\] target latitude, the alternative to `target_north_m` / `target_east_m`: the
    /// ground (the SIL's scenario loader) converts it to them before the upload, and
    /// refuses a table that gives both. The fsw flies `target_north_m` / `target_east_m`
    /// only. Default: not given, range [−90, 90].
    pub target_latitude_deg: Option<f64>,
    /// \[deg\] target longitude, with `target_latitude_deg`. Default: not given, range
    /// [−360, 360].
    pub target_longitude_deg: Option<f64>,
    /// \[deg/s\] turn rate the heading loop reaches at full deflection (δ_max) at
    /// `turn_rate_ref_altitude_m`, in the on-board model atmosphere. Default 1.3: the rate
    /// of the 120° turn onto final at 1.7 km in `landing_site` (NDI through the motors and
    /// the command low-pass; issue 20 quotes ≈ 1.5 below 5 km, the thesis Fig. 10.30
    /// "< 5 deg/s" and "about 2 deg/s at zero altitude" in its conclusions), range (0, 90].
    pub turn_rate_ref_dps: f32,
    /// \[m\] altitude of `turn_rate_ref_dps`. Default 0 (taken at the surface: the rate
    /// measured below 5 km is the band's largest, so the planner's radius is ≤ 14 % small,
    /// on the safe side for the pattern), range [0, 1e5].
    pub turn_rate_ref_altitude_m: f32,
    /// \[m\] altitude band over which the residual (estimate − profile fit) at the current
    /// altitude fades to zero. Default 2000, range (0, 1e5].
    pub wind_residual_band_m: f32,
    /// \[s\] time constant of the wind residual's slow part ([`wind`]). Default 3000 (the
    /// descent of ≈ 11 km: the slow part is the fit's lasting bias, not the gust), range
    /// [0, 1e4] (0: the whole residual is held down the band, as before session 17).
    pub wind_residual_time_constant_s: f32,
    /// \[s\] correlation time of the gust split off the residual ([`wind`]). Default
    /// 35.261 (T_vh, Table 12.1's lowest band), range (0, 1e4].
    pub wind_gust_time_constant_s: f32,
    /// \[s\] correlation time of the vertical gust ([`wind`]): the vertical wind estimated
    /// now decays over the glide as eq. 12.22's Gauss–Markov process and shortens (down) or
    /// stretches (up) the time to the ground. Default 22.651 (T_vz, Table 12.1's lowest
    /// band), range [0, 1e4] (0: the vertical wind is not predicted).
    pub wind_vertical_gust_time_constant_s: f32,
    /// \[m\] final-approach length: the energy-management point lies this far from the
    /// target, downwind of it. Default 2000, range [100, 1e5].
    pub final_length_m: f32,
    /// \[1\] pattern radius / turn radius R(h). Default 1.5 (turns at 2/3 of the full rate
    /// leave authority for the wind), range [1, 10].
    pub pattern_radius_factor: f32,
    /// \[m\] along-track reach surplus kept when leaving the pattern (burnt on final by
    /// weaving). Default 40, range [0, 1e4].
    pub final_margin_m: f32,
    /// \[1\] reach surplus kept when leaving the pattern, as a fraction of the air distance
    /// of the glide from there (added to `final_margin_m`): the glide prediction's error
    /// grows with the distance, and a surplus can be burnt on final where a deficit cannot
    /// be made up. Default 0.1, range [0, 1].
    pub final_margin_fraction: f32,
    /// \[deg\] largest ground-track offset from the approach line on final (weave and
    /// intercept). Default 80 (at 60 the weave burnt at most a quarter of A, too little
    /// for a final entered with a large surplus), range [0, 90].
    pub final_max_offset_deg: f32,
    /// \[m\] look-ahead L of the final's intercept angle −atan(y / L). Default 300, range
    /// (0, 1e6].
    pub final_lookahead_m: f32,
    /// \[m\] largest cross-track half-width of the weave on final (it narrows to a tenth of
    /// the distance to go, at least 20 m). Default 150, range (0, 1e4].
    pub final_weave_half_width_m: f32,
    /// \[s\] replanning period. Default 1, range [0.1, 60].
    pub replan_period_s: f32,
}

impl Default for LandingParams {
    fn default() -> Self {
        Self {
            target_north_m: 0.0,
            target_east_m: 0.0,
            target_latitude_deg: None,
            target_longitude_deg: None,
            turn_rate_ref_dps: 1.3,
            turn_rate_ref_altitude_m: 0.0,
            wind_residual_band_m: 2000.0,
            wind_residual_time_constant_s: 3000.0,
            wind_gust_time_constant_s: interfaces::thesis::GUST_HORIZONTAL_CORRELATION_TIME_S[4] as f32,
            wind_vertical_gust_time_constant_s: interfaces::thesis::GUST_VERTICAL_CORRELATION_TIME_S[4] as f32,
            final_length_m: 2000.0,
            pattern_radius_factor: 1.5,
            final_margin_m: 40.0,
            final_margin_fraction: 0.1,
            final_max_offset_deg: 80.0,
            final_lookahead_m: 300.0,
            final_weave_half_width_m: 150.0,
            replan_period_s: 1.0,
        }
    }
}

impl LandingParams {
    /// Check every parameter (keys `fsw.guidance.landing.<field>`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let t = self.target_north_m;
        check("fsw.guidance.landing.target_north_m", t, t.abs() <= 1e6, "[-1e6, 1e6]")?;
        let t = self.target_east_m;
        check("fsw.guidance.landing.target_east_m", t, t.abs() <= 1e6, "[-1e6, 1e6]")?;
        if let Some(lat) = self.target_latitude_deg {
            check(
                "fsw.guidance.landing.target_latitude_deg",
                lat as f32,
                lat.abs() <= 90.0 && self.target_longitude_deg.is_some(),
                "[-90, 90], given with target_longitude_deg",
            )?;
        }
        if let Some(lon) = self.target_longitude_deg {
            check(
                "fsw.guidance.landing.target_longitude_deg",
                lon as f32,
                lon.abs() <= 360.0 && self.target_latitude_deg.is_some(),
                "[-360, 360], given with target_latitude_deg",
            )?;
        }
        glide::check_turn(self.turn_rate_ref_dps, self.turn_rate_ref_altitude_m)?;
        WindBlendParams::from_landing(self).validate()?;
        let v = self.final_length_m;
        check(
            "fsw.guidance.landing.final_length_m",
            v,
            (100.0..=1e5).contains(&v),
            "[100, 1e5]",
        )?;
        let v = self.pattern_radius_factor;
        check(
            "fsw.guidance.landing.pattern_radius_factor",
            v,
            (1.0..=10.0).contains(&v),
            "[1, 10]",
        )?;
        let v = self.final_margin_m;
        check(
            "fsw.guidance.landing.final_margin_m",
            v,
            (0.0..=1e4).contains(&v),
            "[0, 1e4]",
        )?;
        let v = self.final_margin_fraction;
        check(
            "fsw.guidance.landing.final_margin_fraction",
            v,
            (0.0..=1.0).contains(&v),
            "[0, 1]",
        )?;
        let v = self.final_max_offset_deg;
        check(
            "fsw.guidance.landing.final_max_offset_deg",
            v,
            (0.0..=90.0).contains(&v),
            "[0, 90]",
        )?;
        let v = self.final_lookahead_m;
        check(
            "fsw.guidance.landing.final_lookahead_m",
            v,
            v > 0.0 && v <= 1e6,
            "(0, 1e6]",
        )?;
        let v = self.final_weave_half_width_m;
        check(
            "fsw.guidance.landing.final_weave_half_width_m",
            v,
            v > 0.0 && v <= 1e4,
            "(0, 1e4]",
        )?;
        let v = self.replan_period_s;
        check(
            "fsw.guidance.landing.replan_period_s",
            v,
            (0.1..=60.0).contains(&v),
            "[0.1, 60]",
        )
    }
}
