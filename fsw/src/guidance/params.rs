//! Guidance parameters: the mode and every law's gains under `[fsw.guidance]` (flat keys,
//! stable for scenario files), checked once by [`GuidanceParams::validate`].

use heapless::Vec;
use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};
use crate::guidance::landing::LandingParams;
use crate::guidance::{CrabParams, LateralPdParams, NdiParams};

/// Maximum number of steps in a heading profile.
pub const MAX_HEADING_STEPS: usize = 8;

/// Guidance mode, chosen by the scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GuidanceMode {
    /// Zero deflection (unactuated flight).
    #[default]
    Ballistic,
    /// NDI heading control following `heading_profile`.
    HeadingProfile,
    /// δa = `constant_delta_a_m` from `constant_start_time_s` on (spiral, §10.2.2).
    ConstantDeflection,
    /// Hold the nominal ground track against lateral wind with the PD law 10.16.
    LateralTrackHold,
    /// Hold the nominal ground track by a heading command fed to the NDI loop: crab into
    /// the estimated cross wind, plus an intercept angle towards the track (our law).
    CrabTrackHold,
    /// Land at the target of `[fsw.guidance.landing]`: homing, energy management, final
    /// approach into the wind ([`crate::guidance::landing`]), through the NDI loop.
    LandingSite,
}

impl GuidanceMode {
    /// The fsw mode that flies this guidance mode (after `Init`).
    #[must_use]
    pub fn fsw_mode(self) -> interfaces::FswMode {
        use interfaces::FswMode;
        match self {
            Self::Ballistic => FswMode::Ballistic,
            Self::HeadingProfile => FswMode::HeadingProfile,
            Self::ConstantDeflection => FswMode::ConstantDeflection,
            Self::LateralTrackHold => FswMode::LateralTrackHold,
            Self::CrabTrackHold => FswMode::CrabTrackHold,
            Self::LandingSite => FswMode::LandingSite,
        }
    }
}

/// One step of a heading profile: from `start_time_s` on, command `heading_deg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadingStep {
    /// \[s\] time the step takes effect.
    pub start_time_s: f32,
    /// \[deg\] commanded canopy heading ψ_c, from North.
    pub heading_deg: f32,
}

/// Guidance parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuidanceParams {
    /// Mode. Default `ballistic`.
    pub mode: GuidanceMode,
    /// [rad/s] outer-loop (heading) bandwidth ω_ψ (10.10). Thesis: 1. Range (0, 10].
    pub heading_bandwidth_radps: f32,
    /// [rad/s] inner-loop (yaw-rate) bandwidth ω_r (10.12). Thesis: 100. Range (0, 1000].
    /// The discrete loop uses min(ω_r, 1/Δt): at the 100 Hz tick, ω_r = 100 is deadbeat.
    pub yaw_rate_bandwidth_radps: f32,
    /// \[m\] saturation |δa| ≤ δ_max (§10.2). Default 0.1, range (0, 1].
    pub max_delta_a_m: f32,
    /// Heading profile for `heading_profile` (at most 8 steps, times increasing). Headings
    /// are continuous (unwrapped), as in thesis 10.15: from 0°, a step to 180° turns right
    /// and a later step back to 0° turns left; 360° is one full right turn. Before the
    /// first step no deflection is commanded.
    pub heading_profile: Vec<HeadingStep, MAX_HEADING_STEPS>,
    /// \[m\] deflection of `constant_deflection`. Default 0.1, range [−1, 1].
    pub constant_delta_a_m: f32,
    /// \[s\] start of `constant_deflection`. Default 300, range [0, ∞).
    pub constant_start_time_s: f32,
    /// \[s\] end of `constant_deflection` (zero deflection from then on). Default ∞ (held to
    /// touchdown), range (`constant_start_time_s`, ∞].
    pub constant_end_time_s: f32,
    /// [m/m] k1 of the lateral law 10.16 (δa per metre off track). Thesis 5e-5, range [0, 1].
    pub lateral_position_gain: f32,
    /// [m/(m/s)] k2 of 10.16 (δa per m/s of lateral velocity). Thesis 1e-2, range [0, 10].
    pub lateral_velocity_gain: f32,
    /// \[deg\] direction of the nominal ground track through the release point, from North.
    /// Default 0, range [−360, 360].
    pub track_heading_deg: f32,
    /// \[m\] look-ahead distance of the crab law's intercept: intercept angle
    /// −atan(y / L). Default 1000, range (0, 1e6].
    pub crab_lookahead_m: f32,
    /// \[deg\] largest intercept angle of the crab law. Default 30, range [0, 90].
    pub crab_max_intercept_deg: f32,
    /// The landing planner of `landing_site` (`[fsw.guidance.landing]`).
    pub landing: LandingParams,
}

impl Default for GuidanceParams {
    fn default() -> Self {
        Self {
            mode: GuidanceMode::Ballistic,
            heading_bandwidth_radps: 1.0,
            yaw_rate_bandwidth_radps: 100.0,
            max_delta_a_m: 0.1,
            heading_profile: Vec::new(),
            constant_delta_a_m: 0.1,
            constant_start_time_s: 300.0,
            constant_end_time_s: f32::INFINITY,
            lateral_position_gain: 5e-5,
            lateral_velocity_gain: 1e-2,
            track_heading_deg: 0.0,
            crab_lookahead_m: 1000.0,
            crab_max_intercept_deg: 30.0,
            landing: LandingParams::default(),
        }
    }
}

impl GuidanceParams {
    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        // The laws' own parameters, checked by each law's rule.
        NdiParams::from_guidance(self).validate()?;
        LateralPdParams::from_guidance(self).validate()?;
        CrabParams::from_guidance(self).validate()?;
        self.landing.validate()?;
        let d = self.constant_delta_a_m;
        check("fsw.guidance.constant_delta_a_m", d, d.abs() <= 1.0, "[-1, 1]")?;
        let t = self.constant_start_time_s;
        check(
            "fsw.guidance.constant_start_time_s",
            t,
            t >= 0.0 && t.is_finite(),
            "[0, ∞)",
        )?;
        let e = self.constant_end_time_s;
        check(
            "fsw.guidance.constant_end_time_s",
            e,
            e > t,
            "greater than fsw.guidance.constant_start_time_s",
        )?;
        let mut last = f32::NEG_INFINITY;
        for s in &self.heading_profile {
            check(
                "fsw.guidance.heading_profile.start_time_s",
                s.start_time_s,
                s.start_time_s >= 0.0 && s.start_time_s > last && s.start_time_s.is_finite(),
                ">= 0 and strictly increasing",
            )?;
            check(
                "fsw.guidance.heading_profile.heading_deg",
                s.heading_deg,
                s.heading_deg.is_finite(),
                "finite",
            )?;
            last = s.start_time_s;
        }
        if self.mode == GuidanceMode::HeadingProfile {
            check(
                "fsw.guidance.heading_profile",
                0.0,
                !self.heading_profile.is_empty(),
                "at least one step in heading_profile mode",
            )?;
        }
        Ok(())
    }
}
