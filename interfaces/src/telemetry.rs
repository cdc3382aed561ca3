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
}

/// Flight-software telemetry, one per tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FswTelemetry {
    /// Header.
    pub header: Header,
    /// Current mode.
    pub mode: FswMode,
    /// [m] NED position of C as known on board. Invalid: NaN.
    pub position_ned_m: [f32; 3],
    /// [m/s] NED ground velocity of C as known on board. Invalid: NaN.
    pub velocity_ned_mps: [f32; 3],
    /// [rad] canopy heading ψ as known on board. Invalid: NaN.
    pub heading_rad: f32,
    /// [m/s] airspeed as known on board. Invalid: NaN.
    pub airspeed_mps: f32,
    /// [m] asymmetric deflection commanded (after saturation).
    pub delta_a_cmd_m: f32,
    /// [m] asymmetric deflection the guidance law asked for, before saturation (δa_d, 10.14).
    /// Invalid: NaN (no law active or state unknown).
    pub delta_a_desired_m: f32,
    /// [rad] commanded canopy heading ψ_c. Invalid: NaN (no heading law active).
    pub heading_cmd_rad: f32,
    /// [rad/s] commanded canopy yaw rate r_c (outer-loop output, 10.11). Invalid: NaN.
    pub yaw_rate_cmd_radps: f32,
    /// The demanded δa exceeded ±δ_max and was clipped this tick.
    pub saturated: bool,
    /// [m] desired left, right line deflection (index 0 = left), from δa (eq. 3.12).
    pub line_deflection_desired_m: [f32; 2],
    /// Messages accepted since start.
    pub messages_accepted: u32,
    /// Messages rejected (invalid flag, non-finite field, out-of-order time) since start.
    pub messages_rejected: u32,
    /// Ticks at which no navigation fix had arrived within its expected period.
    pub nav_fix_stale_ticks: u32,
}
