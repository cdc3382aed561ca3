//! Flight-software telemetry (fsw → ground/log).

use serde::{Deserialize, Serialize};

use crate::Header;

/// Flight-software mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FswMode {
    /// No valid inputs seen yet.
    #[default]
    Init,
    /// Unactuated flight: zero deflection commanded.
    Ballistic,
    /// NDI heading control following the configured heading profile (thesis 10.1).
    HeadingProfile,
    /// Constant asymmetric deflection after a start time (thesis 10.2.2 spiral).
    ConstantDeflection,
    /// Lateral PD law on the nominal ground track (thesis 10.16).
    LateralTrackHold,
    /// Crab-and-intercept heading law on the nominal ground track, through the NDI loop.
    CrabTrackHold,
    /// Landing at a chosen site: homing, energy management, final approach into the wind
    /// (`LandingTelemetry` says which phase).
    LandingSite,
}

/// Flight-software telemetry, one per tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FswTelemetry {
    /// Header.
    pub header: Header,
    /// Current mode.
    pub mode: FswMode,
    /// \[m\] NED position of C as known on board. Invalid: NaN.
    pub position_ned_m: [f32; 3],
    /// [m/s] NED ground velocity of C as known on board. Invalid: NaN.
    pub velocity_ned_mps: [f32; 3],
    /// \[rad\] canopy heading ψ as known on board. Invalid: NaN.
    pub heading_rad: f32,
    /// [m/s] airspeed as known on board. Invalid: NaN.
    pub airspeed_mps: f32,
    /// \[m\] asymmetric deflection commanded (after saturation).
    pub delta_a_cmd_m: f32,
    /// \[m\] asymmetric deflection the guidance law asked for, before saturation (δa_d, 10.14).
    /// Invalid: NaN (no law active or state unknown).
    pub delta_a_desired_m: f32,
    /// \[rad\] commanded canopy heading ψ_c. Invalid: NaN (no heading law active).
    pub heading_cmd_rad: f32,
    /// [rad/s] commanded canopy yaw rate r_c (outer-loop output, 10.11). Invalid: NaN.
    pub yaw_rate_cmd_radps: f32,
    /// The demanded δa exceeded ±δ_max and was clipped this tick.
    pub saturated: bool,
    /// \[m\] desired left, right line deflection (index 0 = left), from δa (eq. 3.12).
    pub line_deflection_desired_m: [f32; 2],
    /// Messages accepted since start.
    pub messages_accepted: u32,
    /// Messages rejected (invalid flag, non-finite field, out-of-order time) since start.
    pub messages_rejected: u32,
    /// Ticks at which no navigation fix had arrived within its expected period.
    pub nav_fix_stale_ticks: u32,
}

/// Navigation-filter telemetry, one per tick: what the on-board filter believes and how
/// sure it is (the SIL compares it with the truth: errors and NEES).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NavTelemetry {
    /// Header.
    pub header: Header,
    /// [m, m/s] covariance of the estimate x = [position NED of C; ground velocity NED of
    /// C] (6 × 6, units m², m²/s, m²/s²), upper triangle row by row:
    /// P00 P01 … P05 P11 … P55. Invalid: NaN.
    pub position_velocity_covariance: [f32; 21],
    /// \[rad\] 1-σ of the canopy heading estimate. Invalid: NaN.
    pub heading_sigma_rad: f32,
    /// \[rad\] payload Euler angles [φ, θ, ψ] estimate (3-2-1, G → payload). Invalid: NaN.
    pub euler_payload_est_rad: [f32; 3],
    /// [rad/s] payload body frame, low-pass-filtered gyro rate (thesis 12.25). Invalid: NaN.
    pub omega_payload_filtered_radps: [f32; 3],
    /// [rad/s] payload body frame, estimated gyro bias. Invalid: NaN (not estimated).
    pub gyro_bias_est_radps: [f32; 3],
    /// The filter is running on measurements (false: pass-through of the measurements,
    /// the thesis' "every state known").
    pub filtering: bool,
    /// Normalised innovation squared of the last fused navigation fix (6 dof: χ² with 6
    /// degrees of freedom when the filter is consistent; a fault monitor's input).
    /// Invalid: NaN (before the second fix, or in pass-through).
    pub fix_nis: f32,
    /// Samples the navigator refused since start: a non-finite field, or a filter step
    /// that would have made the state non-finite.
    pub samples_rejected: u32,
}

/// Atmosphere-estimation telemetry, one per tick (thesis ch. 13).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AtmosphereTelemetry {
    /// Header.
    pub header: Header,
    /// [m/s] NED wind by direct computation (13.2, 13.22–13.24), unfiltered. Invalid: NaN.
    pub wind_raw_ned_mps: [f32; 3],
    /// [m/s] NED wind after the 13.35 low-pass. Invalid: NaN.
    pub wind_filtered_ned_mps: [f32; 3],
    /// [m/s] predicted 1-σ error of the wind estimate (13.14), norm over the axes.
    /// Invalid: NaN.
    pub wind_predicted_error_mps: f32,
    /// Fitted logistic profile 13.33 of the horizontal wind (13.1.4):
    /// [a1 [m/s], a2 \[km\], a3 \[km\], direction the wind blows towards [rad from North]];
    /// the predicted wind at altitude h is a1 / (1 + e^((a2 − h)/a3)) along that
    /// direction. Invalid: NaN (no fit yet).
    pub wind_profile_fit: [f32; 4],
    /// Profile re-fits done so far (13.1.4).
    pub wind_profile_updates: u32,
    /// Profile re-fits refused so far (too few samples, no convergence, a non-finite
    /// result): the previous fit stays in force.
    pub wind_profile_failed_fits: u32,
    /// (altitude, wind) samples the profile fit refused so far (non-finite, or older than
    /// the last one).
    pub wind_profile_samples_rejected: u32,
    /// Wind-estimator inputs refused so far (non-finite, Va < 0, |γa| > π/2).
    pub wind_samples_rejected: u32,
    /// [kg/m³] density estimate of the EKF (13.36–13.55). Invalid: NaN.
    pub density_est_kg_m3: f32,
    /// [kg/m³] 1-σ of the density estimate. Invalid: NaN.
    pub density_sigma_kg_m3: f32,
}

/// Phase of a landing at a chosen site.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LandingPhase {
    /// Towards the energy-management point (or the retargeted aim point).
    #[default]
    Homing,
    /// Burning altitude in the pattern about the energy-management point.
    EnergyManagement,
    /// On the approach line into the wind, to touchdown.
    Final,
}

/// Why the landing planner flies somewhere else than the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum RetargetReason {
    /// Not retargeted: the target is reachable.
    #[default]
    None,
    /// The target is outside the reachable footprint of the last plan: the aim point is
    /// the reachable point nearest the target.
    OutsideFootprint,
}

/// Landing-planner telemetry (guidance mode `landing_site`), at `LANDING_TELEMETRY_RATE_HZ`;
/// sent only in that mode. Positions [North, East] from the release point's surface
/// projection, headings from North.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LandingTelemetry {
    /// Header.
    pub header: Header,
    /// Phase after this tick.
    pub phase: LandingPhase,
    /// The aim point is not the target.
    pub retargeted: bool,
    /// Why.
    pub retarget_reason: RetargetReason,
    /// \[m\] [North, East] target of the scenario.
    pub target_ne_m: [f32; 2],
    /// \[m\] [North, East] point flown to: the energy-management point (homing), the
    /// target (final), the nearest reachable point (retargeted).
    pub aim_point_ne_m: [f32; 2],
    /// \[m\] [North, East] touchdown of a straight glide on the heading of the last plan.
    /// Invalid: NaN (no plan yet).
    pub predicted_touchdown_ne_m: [f32; 2],
    /// \[s\] time to go of that glide. Invalid: NaN.
    pub time_to_go_s: f32,
    /// \[m\] horizontal distance to the aim point. Invalid: NaN.
    pub distance_to_go_m: f32,
    /// \[rad\] approach heading χ of final (into the estimated ground wind; frozen on
    /// final). Invalid: NaN.
    pub approach_heading_rad: f32,
    /// \[m\] along-line overshoot of a straight glide on χ: positive beyond the target.
    /// Invalid: NaN.
    pub along_track_error_m: f32,
    /// \[m\] offset from the approach line, right of χ positive. Invalid: NaN.
    pub cross_track_error_m: f32,
    /// \[m\] [North, East] centre of the energy-management pattern.
    pub pattern_center_ne_m: [f32; 2],
    /// \[m\] radius of the pattern. Invalid: NaN (no plan yet).
    pub pattern_radius_m: f32,
    /// \[m/s\] horizontal airspeed of straight flight here, as the planner believes it
    /// (measured, low-passed in straight flight). Invalid: NaN.
    pub trim_airspeed_horizontal_mps: f32,
    /// \[m/s\] sink rate of straight flight here, positive down. Invalid: NaN.
    pub trim_sink_rate_mps: f32,
    /// \[m/s\] [North, East] wind the last plan expects at the ground (the approach
    /// heading is into it). Invalid: NaN.
    pub ground_wind_ne_mps: [f32; 2],
    /// Plans completed so far.
    pub plans_done: u32,
}
