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
    /// [m] asymmetric deflection commanded.
    pub delta_a_cmd_m: f32,
    /// Messages accepted since start.
    pub messages_accepted: u32,
    /// Messages rejected (invalid flag, non-finite field, out-of-order time) since start.
    pub messages_rejected: u32,
    /// Ticks at which no navigation fix had arrived within its expected period.
    pub nav_fix_stale_ticks: u32,
}
