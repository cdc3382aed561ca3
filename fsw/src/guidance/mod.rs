//! Guidance: the heading law (NDI, thesis §10.1) and the mode schedule.
//!
//! The NDI law is a plain struct (`NdiHeading::step`); the mode logic that picks its
//! command lives in [`Guidance`]. Both are pure: the same state and time give the same δa.

use heapless::Vec;
use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};
use crate::model::{ModelState, OnboardModel};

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
        }
    }
}

impl GuidanceParams {
    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let w = self.heading_bandwidth_radps;
        check(
            "fsw.guidance.heading_bandwidth_radps",
            w,
            w > 0.0 && w <= 10.0,
            "(0, 10]",
        )?;
        let w = self.yaw_rate_bandwidth_radps;
        check(
            "fsw.guidance.yaw_rate_bandwidth_radps",
            w,
            w > 0.0 && w <= 1000.0,
            "(0, 1000]",
        )?;
        let d = self.max_delta_a_m;
        check("fsw.guidance.max_delta_a_m", d, d > 0.0 && d <= 1.0, "(0, 1]")?;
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
        let k = self.lateral_position_gain;
        check(
            "fsw.guidance.lateral_position_gain",
            k,
            (0.0..=1.0).contains(&k),
            "[0, 1]",
        )?;
        let k = self.lateral_velocity_gain;
        check(
            "fsw.guidance.lateral_velocity_gain",
            k,
            (0.0..=10.0).contains(&k),
            "[0, 10]",
        )?;
        let l = self.crab_lookahead_m;
        check("fsw.guidance.crab_lookahead_m", l, l > 0.0 && l <= 1e6, "(0, 1e6]")?;
        let a = self.crab_max_intercept_deg;
        check(
            "fsw.guidance.crab_max_intercept_deg",
            a,
            (0.0..=90.0).contains(&a),
            "[0, 90]",
        )?;
        let h = self.track_heading_deg;
        check("fsw.guidance.track_heading_deg", h, h.abs() <= 360.0, "[-360, 360]")?;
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

/// Wrap an angle to (−π, π].
#[must_use]
pub fn wrap_pi(a: f32) -> f32 {
    let two_pi = core::f32::consts::TAU;
    let mut w = a % two_pi;
    if w <= -core::f32::consts::PI {
        w += two_pi;
    } else if w > core::f32::consts::PI {
        w -= two_pi;
    }
    w
}

/// Output of the NDI heading law for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdiOutput {
    /// [rad/s] commanded yaw rate r_c (10.11).
    pub yaw_rate_cmd_radps: f32,
    /// \[m\] δa_d before saturation (10.14).
    pub delta_a_desired_m: f32,
    /// \[m\] δa after saturation.
    pub delta_a_m: f32,
    /// |δa_d| > δ_max.
    pub saturated: bool,
}

/// NDI heading law, thesis 10.10–10.14: outer loop ψ_c → r_c by inverting the ψ kinematics,
/// inner loop r_c → δa by inverting the on-board model's ṙ_P equation.
#[derive(Debug, Clone, PartialEq)]
pub struct NdiHeading {
    model: OnboardModel,
}

impl NdiHeading {
    /// Law with its on-board model.
    #[must_use]
    pub fn new(model: OnboardModel) -> Self {
        Self { model }
    }

    /// One tick at state `x` with heading command `heading_cmd_rad` and tick period
    /// `dt_s`. `None` when the model cannot be inverted at this state (no airspeed,
    /// δa without yaw authority): the caller then commands zero.
    #[must_use]
    pub fn step(&self, x: &ModelState, heading_cmd_rad: f32, params: &GuidanceParams, dt_s: f32) -> Option<NdiOutput> {
        let [phi, theta, _] = x.euler_canopy_rad;
        let [_, q, r] = x.omega_canopy_radps;
        // Outer loop, 10.10–10.11, on the continuous heading (as the thesis: 0° → 180° → 0°
        // turns right, then back left).
        let psi_dot_d = params.heading_bandwidth_radps * (heading_cmd_rad - x.heading_continuous_rad);
        let (sf, cf) = libm::sincosf(phi);
        let ct = libm::cosf(theta);
        if cf.abs() < 1e-3 || ct.abs() < 1e-3 {
            return None;
        }
        let r_cmd = (psi_dot_d - q * sf / ct) / (cf / ct);
        // Inner loop, 10.12–10.14, discrete: the bandwidth is capped at 1/Δt (deadbeat).
        let w_r = if dt_s > 0.0 {
            params.yaw_rate_bandwidth_radps.min(1.0 / dt_s)
        } else {
            params.yaw_rate_bandwidth_radps
        };
        let r_dot_d = w_r * (r_cmd - r);
        let affine = self.model.yaw_accel_affine(x)?;
        if affine.r_dot_per_delta_a.abs() < 1e-9 {
            return None;
        }
        let delta_d = (r_dot_d - affine.r_dot_free) / affine.r_dot_per_delta_a;
        if !delta_d.is_finite() {
            return None;
        }
        let max = params.max_delta_a_m;
        let delta = delta_d.clamp(-max, max);
        Some(NdiOutput {
            yaw_rate_cmd_radps: r_cmd,
            delta_a_desired_m: delta_d,
            delta_a_m: delta,
            saturated: delta_d.abs() > max,
        })
    }
}

/// What guidance commands in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceOutput {
    /// \[m\] δa to apply.
    pub delta_a_m: f32,
    /// \[m\] δa the law asked for (NaN when none is active).
    pub delta_a_desired_m: f32,
    /// \[rad\] heading command (NaN when none).
    pub heading_cmd_rad: f32,
    /// [rad/s] yaw-rate command (NaN when none).
    pub yaw_rate_cmd_radps: f32,
    /// Clipped at δ_max.
    pub saturated: bool,
}

impl GuidanceOutput {
    const NONE: Self = Self {
        delta_a_m: 0.0,
        delta_a_desired_m: f32::NAN,
        heading_cmd_rad: f32::NAN,
        yaw_rate_cmd_radps: f32::NAN,
        saturated: false,
    };
}

/// Heading command of `profile` at `time_s`: the latest step that has started.
#[must_use]
pub fn heading_command_rad(profile: &[HeadingStep], time_s: f32) -> Option<f32> {
    profile
        .iter()
        .rev()
        .find(|s| time_s >= s.start_time_s)
        .map(|s| s.heading_deg.to_radians())
}

/// Lateral PD law, thesis 10.16: δa = −k1·(y − y_d) − k2·(v − v_d) with y, v the
/// position and velocity of C across the nominal track (positive to its right) and
/// y_d = v_d = 0. `pos`, `vel`: [North, East].
#[must_use]
pub fn lateral_pd(params: &GuidanceParams, pos: [f32; 2], vel: [f32; 2]) -> f32 {
    let (s, c) = libm::sincosf(params.track_heading_deg.to_radians());
    let y = -s * pos[0] + c * pos[1];
    let v = -s * vel[0] + c * vel[1];
    -params.lateral_position_gain * y - params.lateral_velocity_gain * v
}

/// Heading command of the crab law [rad, from North]: the track heading, plus the crab
/// angle that cancels the estimated cross wind, plus an intercept towards the track.
/// The wind is the ground velocity of C minus the canopy's air velocity (airspeed along
/// the body x axis turned by ψ: the heading, α and β terms are second order here).
#[must_use]
pub fn crab_heading_rad(params: &GuidanceParams, x: &ModelState, pos: [f32; 2], vel: [f32; 2]) -> f32 {
    let chi = params.track_heading_deg.to_radians();
    let (s, c) = libm::sincosf(chi);
    // Horizontal air velocity of P in NED from the body-axis air velocity.
    let r = crate::model::rotation_g_to_body(&x.euler_canopy_rad);
    let v_b = x.air_velocity_canopy_body_mps;
    let v_air_n = r[(0, 0)] * v_b[0] + r[(1, 0)] * v_b[1] + r[(2, 0)] * v_b[2];
    let v_air_e = r[(0, 1)] * v_b[0] + r[(1, 1)] * v_b[1] + r[(2, 1)] * v_b[2];
    let air_h = libm::sqrtf(v_air_n * v_air_n + v_air_e * v_air_e).max(0.1);
    let wind_n = vel[0] - v_air_n;
    let wind_e = vel[1] - v_air_e;
    let cross_wind = -s * wind_n + c * wind_e;
    let crab = -libm::asinf((cross_wind / air_h).clamp(-0.95, 0.95));
    let y = -s * pos[0] + c * pos[1];
    let max = params.crab_max_intercept_deg.to_radians();
    let intercept = (-libm::atanf(y / params.crab_lookahead_m)).clamp(-max, max);
    chi + crab + intercept
}

/// The mode logic around the laws.
#[derive(Debug, Clone, PartialEq)]
pub struct Guidance {
    ndi: NdiHeading,
}

impl Guidance {
    /// Guidance with the on-board model.
    #[must_use]
    pub fn new(model: OnboardModel) -> Self {
        Self {
            ndi: NdiHeading::new(model),
        }
    }

    /// The NDI law towards `psi_c`; zero deflection (command still reported) when the
    /// model cannot be inverted.
    fn fly_heading(&self, x: &ModelState, psi_c: f32, params: &GuidanceParams, dt_s: f32) -> GuidanceOutput {
        match self.ndi.step(x, psi_c, params, dt_s) {
            Some(o) => GuidanceOutput {
                delta_a_m: o.delta_a_m,
                delta_a_desired_m: o.delta_a_desired_m,
                heading_cmd_rad: psi_c,
                yaw_rate_cmd_radps: o.yaw_rate_cmd_radps,
                saturated: o.saturated,
            },
            None => GuidanceOutput {
                heading_cmd_rad: psi_c,
                ..GuidanceOutput::NONE
            },
        }
    }

    /// One tick. `state` is `None` until the vehicle state is known, `track` until a
    /// navigation fix has arrived ([North, East] position and velocity of C): zero is
    /// commanded then.
    #[must_use]
    pub fn step(
        &self,
        params: &GuidanceParams,
        time_s: f32,
        dt_s: f32,
        state: Option<&ModelState>,
        track: Option<([f32; 2], [f32; 2])>,
    ) -> GuidanceOutput {
        match params.mode {
            GuidanceMode::CrabTrackHold => {
                let (Some(x), Some((pos, vel))) = (state, track) else {
                    return GuidanceOutput::NONE;
                };
                let psi_c = x.heading_continuous_rad
                    + wrap_pi(crab_heading_rad(params, x, pos, vel) - x.heading_continuous_rad);
                self.fly_heading(x, psi_c, params, dt_s)
            }
            GuidanceMode::LateralTrackHold => {
                let Some((pos, vel)) = track else {
                    return GuidanceOutput::NONE;
                };
                let d = lateral_pd(params, pos, vel);
                let max = params.max_delta_a_m;
                GuidanceOutput {
                    delta_a_m: d.clamp(-max, max),
                    delta_a_desired_m: d,
                    saturated: d.abs() > max,
                    ..GuidanceOutput::NONE
                }
            }
            GuidanceMode::Ballistic => GuidanceOutput::NONE,
            GuidanceMode::ConstantDeflection => {
                if time_s >= params.constant_start_time_s && time_s < params.constant_end_time_s {
                    let max = params.max_delta_a_m;
                    let d = params.constant_delta_a_m;
                    GuidanceOutput {
                        delta_a_m: d.clamp(-max, max),
                        delta_a_desired_m: d,
                        saturated: d.abs() > max,
                        ..GuidanceOutput::NONE
                    }
                } else {
                    GuidanceOutput {
                        delta_a_desired_m: 0.0,
                        ..GuidanceOutput::NONE
                    }
                }
            }
            GuidanceMode::HeadingProfile => {
                let Some(psi_c) = heading_command_rad(&params.heading_profile, time_s) else {
                    return GuidanceOutput::NONE;
                };
                let Some(x) = state else {
                    return GuidanceOutput {
                        heading_cmd_rad: psi_c,
                        ..GuidanceOutput::NONE
                    };
                };
                self.fly_heading(x, psi_c, params, dt_s)
            }
        }
    }
}
