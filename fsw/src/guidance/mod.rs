//! Guidance: the mode schedule around the laws (thesis ch. 10).
//!
//! The laws are components of their own, each with its parameters, `new`, `reset` and a
//! `step` on named inputs: the NDI heading law ([`ndi`], §10.1), the lateral PD law and the
//! crab law ([`lateral`], §10.2.3). [`Guidance`] picks what the configured mode flies on
//! this tick's navigation estimate. All of it is pure: the same state and time give the
//! same δa.

pub mod landing;
pub mod lateral;
pub mod ndi;
pub mod params;

pub use lateral::{CrabInput, CrabLaw, CrabParams, LateralPd, LateralPdOutput, LateralPdParams, TrackState};
pub use ndi::{NdiHeading, NdiInput, NdiOutput, NdiParams};
pub use params::{GuidanceMode, GuidanceParams, HeadingStep, MAX_HEADING_STEPS};

use crate::config::ConfigError;
use crate::math::wrap_pi;
use crate::model::{ModelState, OnboardModel};

/// Heading command of `profile` at `time_s`: the latest step that has started; `None`
/// before the first.
#[must_use]
pub fn heading_command_rad(profile: &[HeadingStep], time_s: f32) -> Option<f32> {
    profile
        .iter()
        .rev()
        .find(|s| time_s >= s.start_time_s)
        .map(|s| s.heading_deg.to_radians())
}

/// What guidance knows in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceInput<'a> {
    /// \[s\] time of the tick.
    pub time_s: f32,
    /// \[s\] tick period.
    pub dt_s: f32,
    /// The vehicle state for the on-board model; `None` until it is known.
    pub state: Option<&'a ModelState>,
    /// Position and velocity of C; `None` until a navigation fix has arrived.
    pub track: Option<TrackState>,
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
    /// No law active: zero deflection, no commands.
    pub const NONE: Self = Self {
        delta_a_m: 0.0,
        delta_a_desired_m: f32::NAN,
        heading_cmd_rad: f32::NAN,
        yaw_rate_cmd_radps: f32::NAN,
        saturated: false,
    };

    /// A deflection asked for directly (not through the NDI loop), clipped to ±`max_m`.
    fn deflection(delta_a_desired_m: f32, max_m: f32) -> Self {
        Self {
            delta_a_m: delta_a_desired_m.clamp(-max_m, max_m),
            delta_a_desired_m,
            saturated: delta_a_desired_m.abs() > max_m,
            ..Self::NONE
        }
    }
}

/// The mode logic around the laws. Stateless: [`Guidance::reset`] has nothing to clear;
/// without a state or a fix the mode commands zero (first step included).
#[derive(Debug, Clone, PartialEq)]
pub struct Guidance {
    params: GuidanceParams,
    ndi: NdiHeading,
    lateral: LateralPd,
    crab: CrabLaw,
}

impl Guidance {
    /// Guidance for the parameters (checked) with the on-board model.
    pub fn new(params: &GuidanceParams, model: OnboardModel) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params, model))
    }

    /// [`Guidance::new`] for parameters already checked.
    #[must_use]
    #[inline(always)]
    pub(crate) fn from_checked(params: &GuidanceParams, model: OnboardModel) -> Self {
        Self {
            params: params.clone(),
            ndi: NdiHeading::from_checked(&NdiParams::from_guidance(params), model),
            lateral: LateralPd::from_checked(&LateralPdParams::from_guidance(params)),
            crab: CrabLaw::from_checked(&CrabParams::from_guidance(params)),
        }
    }

    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &GuidanceParams {
        &self.params
    }

    /// Back to the state after `new` (the laws hold no state).
    pub fn reset(&mut self) {
        self.ndi.reset();
        self.lateral.reset();
        self.crab.reset();
    }

    /// The NDI law towards `heading_cmd_rad`; zero deflection (command still reported) when
    /// the model cannot be inverted.
    fn fly_heading(&self, state: &ModelState, heading_cmd_rad: f32, dt_s: f32) -> GuidanceOutput {
        let input = NdiInput {
            state,
            heading_cmd_rad,
            dt_s,
        };
        match self.ndi.step(&input) {
            Some(o) => GuidanceOutput {
                delta_a_m: o.delta_a_m,
                delta_a_desired_m: o.delta_a_desired_m,
                heading_cmd_rad,
                yaw_rate_cmd_radps: o.yaw_rate_cmd_radps,
                saturated: o.saturated,
            },
            None => GuidanceOutput {
                heading_cmd_rad,
                ..GuidanceOutput::NONE
            },
        }
    }

    /// One tick of the configured mode.
    #[must_use]
    pub fn step(&self, input: &GuidanceInput<'_>) -> GuidanceOutput {
        let p = &self.params;
        match p.mode {
            GuidanceMode::Ballistic => GuidanceOutput::NONE,
            GuidanceMode::CrabTrackHold => {
                let (Some(state), Some(track)) = (input.state, input.track) else {
                    return GuidanceOutput::NONE;
                };
                // The command on the continuous heading, at most half a turn from it.
                let psi = state.heading_continuous_rad;
                let psi_c = psi + wrap_pi(self.crab.step(&CrabInput { state, track }) - psi);
                self.fly_heading(state, psi_c, input.dt_s)
            }
            GuidanceMode::LateralTrackHold => {
                let Some(track) = input.track else {
                    return GuidanceOutput::NONE;
                };
                let o = self.lateral.step(&track);
                GuidanceOutput {
                    delta_a_m: o.delta_a_m,
                    delta_a_desired_m: o.delta_a_desired_m,
                    saturated: o.saturated,
                    ..GuidanceOutput::NONE
                }
            }
            GuidanceMode::ConstantDeflection => {
                if input.time_s >= p.constant_start_time_s && input.time_s < p.constant_end_time_s {
                    GuidanceOutput::deflection(p.constant_delta_a_m, p.max_delta_a_m)
                } else {
                    GuidanceOutput {
                        delta_a_desired_m: 0.0,
                        ..GuidanceOutput::NONE
                    }
                }
            }
            GuidanceMode::HeadingProfile => {
                let Some(psi_c) = heading_command_rad(&p.heading_profile, input.time_s) else {
                    return GuidanceOutput::NONE;
                };
                let Some(state) = input.state else {
                    return GuidanceOutput {
                        heading_cmd_rad: psi_c,
                        ..GuidanceOutput::NONE
                    };
                };
                self.fly_heading(state, psi_c, input.dt_s)
            }
        }
    }
}
