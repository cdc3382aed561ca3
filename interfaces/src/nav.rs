//! Navigation fix and air data (plant → fsw).

use serde::{Deserialize, Serialize};

use crate::Header;

/// Navigation fix of the joint C (thesis Table 13.1: ground speed σ = 0.1 m/s).
/// On Titan there is no GNSS: the thesis assumes the fix comes from the orbiter link.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NavFix {
    /// Header.
    pub header: Header,
    /// \[m\] NED position of joint C relative to the release point's surface projection.
    pub position_ned_m: [f32; 3],
    /// [m/s] NED velocity of joint C over ground.
    pub velocity_ned_mps: [f32; 3],
    /// \[rad\] geodetic latitude λ of C (thesis 9.57), spherical Titan.
    pub latitude_rad: f64,
    /// \[rad\] longitude l of C (thesis 9.56).
    pub longitude_rad: f64,
    /// \[m\] 1-σ position accuracy claimed by the source.
    pub position_sigma_m: f32,
    /// [m/s] 1-σ velocity accuracy claimed by the source.
    pub velocity_sigma_mps: f32,
    /// Fix is usable.
    pub valid: bool,
}

/// Air data of the canopy (thesis Table 13.1: σ_Va = 0.2 m/s, σ_γa = σ_χa = 1 deg).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AirData {
    /// Header.
    pub header: Header,
    /// [m/s] airspeed V_a of the canopy mass centre P (thesis 9.35).
    pub airspeed_mps: f32,
    /// \[rad\] air-relative flight-path angle γa (positive climbing, thesis §2.4).
    pub flight_path_angle_rad: f32,
    /// \[rad\] air-relative heading χa from North, in (-π, π].
    pub heading_angle_rad: f32,
    /// \[rad\] canopy angle of attack α (thesis 9.46).
    pub angle_of_attack_rad: f32,
    /// \[rad\] canopy sideslip angle β (thesis 9.47).
    pub sideslip_rad: f32,
    /// Sample is usable.
    pub valid: bool,
}
