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

use interfaces::AtmosphereTelemetry;

use crate::config::ConfigError;
use crate::guidance::landing::{LandingPlanner, PlannerInput, PlannerOutput};
use crate::math::wrap_pi;
use crate::model::{ModelState, OnboardModel, VehicleParams};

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
    /// This tick's atmosphere estimates (wind, its profile fit, density), for the landing
    /// planner; `None`: not known.
    pub atmosphere: Option<&'a AtmosphereTelemetry>,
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
    /// The landing planner's output (mode `landing_site`, once state and fix are known).
    pub landing: Option<PlannerOutput>,
}

impl GuidanceOutput {
    /// No law active: zero deflection, no commands.
    pub const NONE: Self = Self {
        delta_a_m: 0.0,
        delta_a_desired_m: f32::NAN,
        heading_cmd_rad: f32::NAN,
        yaw_rate_cmd_radps: f32::NAN,
        saturated: false,
        landing: None,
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

/// The mode logic around the laws. The laws hold no state; the landing planner does
/// (phase, plan), cleared by [`Guidance::reset`]. Without a state or a fix the mode
/// commands zero (first step included).
#[derive(Debug, Clone, PartialEq)]
pub struct Guidance {
    params: GuidanceParams,
    ndi: NdiHeading,
    lateral: LateralPd,
    crab: CrabLaw,
    landing: LandingPlanner,
}

impl Guidance {
    /// Guidance for the parameters (checked) with the on-board vehicle model.
    pub fn new(params: &GuidanceParams, vehicle: &VehicleParams) -> Result<Self, ConfigError> {
        params.validate()?;
        vehicle.validate()?;
        Ok(Self::from_checked(params, vehicle))
    }

    /// [`Guidance::new`] for parameters already checked.
    #[must_use]
    #[inline(always)]
    pub(crate) fn from_checked(params: &GuidanceParams, vehicle: &VehicleParams) -> Self {
        let model = OnboardModel::new(vehicle);
        Self {
            params: params.clone(),
            ndi: NdiHeading::from_checked(&NdiParams::from_guidance(params), model),
            lateral: LateralPd::from_checked(&LateralPdParams::from_guidance(params)),
            crab: CrabLaw::from_checked(&CrabParams::from_guidance(params)),
            landing: LandingPlanner::from_checked(&params.landing, vehicle),
        }
    }

    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &GuidanceParams {
        &self.params
    }

    /// Back to the state after `new`.
    pub fn reset(&mut self) {
        self.ndi.reset();
        self.lateral.reset();
        self.crab.reset();
        self.landing.reset();
    }

    /// What the landing planner is given this tick: the navigation estimate of C, the
    /// air velocity of P in NED (from the measured airspeed, α, β and the canopy attitude),
    /// the canopy yaw rate, and the atmosphere estimates (the density as a scale of the
    /// on-board model's).
    fn planner_input(
        &self,
        time_s: f32,
        dt_s: f32,
        state: &ModelState,
        track: &TrackState,
        atmosphere: Option<&AtmosphereTelemetry>,
    ) -> PlannerInput {
        let v = crate::math::rotation_g_to_body(&state.euler_canopy_rad).transpose()
            * nalgebra::Vector3::from(state.air_velocity_canopy_body_mps);
        let (wind_ne_mps, wind_down_mps, wind_profile_fit, density_scale) = match atmosphere {
            Some(a) => (
                [a.wind_filtered_ned_mps[0], a.wind_filtered_ned_mps[1]],
                a.wind_filtered_ned_mps[2],
                a.wind_profile_fit,
                a.density_est_kg_m3 / self.ndi.model().density(state.altitude_m),
            ),
            None => ([f32::NAN; 2], f32::NAN, [f32::NAN; 4], f32::NAN),
        };
        PlannerInput {
            time_s,
            dt_s,
            position_ne_m: track.position_ne_m,
            altitude_m: state.altitude_m,
            heading_rad: state.heading_continuous_rad,
            yaw_rate_radps: state.omega_canopy_radps[2],
            airspeed_horizontal_mps: libm::hypotf(v.x, v.y),
            sink_rate_mps: v.z,
            density_scale,
            wind_ne_mps,
            wind_down_mps,
            wind_profile_fit,
        }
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
                landing: None,
            },
            None => GuidanceOutput {
                heading_cmd_rad,
                ..GuidanceOutput::NONE
            },
        }
    }

    /// One tick of the configured mode.
    #[must_use]
    pub fn step(&mut self, input: &GuidanceInput<'_>) -> GuidanceOutput {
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
            GuidanceMode::LandingSite => {
                let (Some(state), Some(track)) = (input.state, input.track) else {
                    return GuidanceOutput::NONE;
                };
                let x = self.planner_input(input.time_s, input.dt_s, state, &track, input.atmosphere);
                let plan = self.landing.step(&x);
                let out = if plan.heading_cmd_rad.is_finite() {
                    self.fly_heading(state, plan.heading_cmd_rad, input.dt_s)
                } else {
                    GuidanceOutput::NONE
                };
                GuidanceOutput {
                    landing: Some(plan),
                    ..out
                }
            }
        }
    }
}
