//! NDI heading law, thesis §10.1 eq. 10.10–10.14: an outer loop ψ_c → r_c that inverts the
//! heading kinematics, an inner loop r_c → δa that inverts the on-board model's ṙ_P equation.
//!
//! Signs: ψ from North, clockwise positive; δa > 0 pulls the right line and turns right
//! (positive yaw acceleration on the thesis vehicle); the heading error is taken on the
//! continuous (unwrapped) heading, so a command of ψ + 2π is one full right turn (10.15).

use crate::config::{check, ConfigError};
use crate::guidance::GuidanceParams;
use crate::model::{ModelState, OnboardModel};

/// Gains and limit of the NDI law (the `[fsw.guidance]` keys named in each field).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdiParams {
    /// [rad/s] outer-loop bandwidth ω_ψ (10.10), `heading_bandwidth_radps`. Range (0, 10].
    pub heading_bandwidth_radps: f32,
    /// [rad/s] inner-loop bandwidth ω_r (10.12), `yaw_rate_bandwidth_radps`. Range
    /// (0, 1000]; the discrete loop uses min(ω_r, 1/Δt) (deadbeat at ω_r·Δt ≥ 1).
    pub yaw_rate_bandwidth_radps: f32,
    /// \[m\] saturation |δa| ≤ δ_max, `max_delta_a_m`. Range (0, 1].
    pub max_delta_a_m: f32,
}

impl NdiParams {
    /// The NDI law's share of the guidance parameters.
    #[must_use]
    pub fn from_guidance(p: &GuidanceParams) -> Self {
        Self {
            heading_bandwidth_radps: p.heading_bandwidth_radps,
            yaw_rate_bandwidth_radps: p.yaw_rate_bandwidth_radps,
            max_delta_a_m: p.max_delta_a_m,
        }
    }

    /// Check every parameter (the keys and ranges of [`GuidanceParams::validate`]).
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
        check("fsw.guidance.max_delta_a_m", d, d > 0.0 && d <= 1.0, "(0, 1]")
    }
}

/// Input of one NDI step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdiInput<'a> {
    /// The vehicle state as known on board.
    pub state: &'a ModelState,
    /// \[rad\] heading command ψ_c on the continuous heading of `state`.
    pub heading_cmd_rad: f32,
    /// \[s\] tick period Δt (> 0; 0 leaves ω_r uncapped).
    pub dt_s: f32,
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

/// The NDI heading law with its on-board model. Stateless: each step depends on its input
/// alone (the first step is like any other), [`NdiHeading::reset`] has nothing to clear.
#[derive(Debug, Clone, PartialEq)]
pub struct NdiHeading {
    params: NdiParams,
    model: OnboardModel,
}

impl NdiHeading {
    /// The law with its parameters (checked) and on-board model.
    pub fn new(params: &NdiParams, model: OnboardModel) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params, model))
    }

    /// [`NdiHeading::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &NdiParams, model: OnboardModel) -> Self {
        Self { params: *params, model }
    }

    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &NdiParams {
        &self.params
    }

    /// The on-board model the law inverts.
    #[must_use]
    pub fn model(&self) -> &OnboardModel {
        &self.model
    }

    /// Back to the state after `new` (the law holds no state).
    pub fn reset(&mut self) {}

    /// One tick. `None` when the model cannot be inverted at this state (bank or pitch
    /// near ±90°, no airspeed, δa without yaw authority): the caller then commands zero.
    #[must_use]
    pub fn step(&self, input: &NdiInput<'_>) -> Option<NdiOutput> {
        let x = input.state;
        let p = &self.params;
        let [phi, theta, _] = x.euler_canopy_rad;
        let [_, q, r] = x.omega_canopy_radps;
        // Outer loop, 10.10–10.11, on the continuous heading (as the thesis: 0° → 180° → 0°
        // turns right, then back left).
        let psi_dot_d = p.heading_bandwidth_radps * (input.heading_cmd_rad - x.heading_continuous_rad);
        let (sf, cf) = libm::sincosf(phi);
        let ct = libm::cosf(theta);
        if cf.abs() < 1e-3 || ct.abs() < 1e-3 {
            return None;
        }
        let r_cmd = (psi_dot_d - q * sf / ct) / (cf / ct);
        // Inner loop, 10.12–10.14, discrete: the bandwidth is capped at 1/Δt (deadbeat).
        let w_r = if input.dt_s > 0.0 {
            p.yaw_rate_bandwidth_radps.min(1.0 / input.dt_s)
        } else {
            p.yaw_rate_bandwidth_radps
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
        let max = p.max_delta_a_m;
        let delta = delta_d.clamp(-max, max);
        Some(NdiOutput {
            yaw_rate_cmd_radps: r_cmd,
            delta_a_desired_m: delta_d,
            delta_a_m: delta,
            saturated: delta_d.abs() > max,
        })
    }
}
