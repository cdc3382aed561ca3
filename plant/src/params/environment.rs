//! Titan (thesis §2.1) and its winds: the drift wind (eq. 7.1) and the gust bands (Table
//! 12.1).

use interfaces::thesis;
use serde::{Deserialize, Serialize};

/// Titan environment (thesis §2.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Environment {
    /// [m/s²] surface gravity g. Default 1.352, range (0, 30].
    pub gravity_mps2: f64,
    /// \[m\] planet radius. Default 2 575 000, range (0, 1e8].
    pub planet_radius_m: f64,
    /// [kg/m³] surface density ρ0 of ρ(h) = ρ0·e^(−k·h\[km\]). Default 5.43, range (0, 100].
    pub surface_density_kg_m3: f64,
    /// [1/km] density decay k. Default 0.0512, range [0, 10].
    pub density_decay_per_km: f64,
    /// Buoyancy on canopy and payload (Archimedes, see docs/model.md, model notes). Default true.
    pub buoyancy: bool,
    /// Payload gravity moment M_gB = S_rCB·F_gB in B3 as printed (9.28, 9.51, 12.57; model
    /// reading 2 drops it). Default false; the ch. 12 scenarios set it.
    pub payload_gravity_moment: bool,
}

impl Default for Environment {
    fn default() -> Self {
        Self {
            gravity_mps2: thesis::TITAN_GRAVITY_MPS2,
            planet_radius_m: thesis::TITAN_RADIUS_M,
            surface_density_kg_m3: thesis::TITAN_SURFACE_DENSITY_KG_M3,
            density_decay_per_km: thesis::TITAN_DENSITY_DECAY_PER_KM,
            buoyancy: true,
            payload_gravity_moment: false,
        }
    }
}

/// Drift wind w(h) = a1 / (1 + exp((a2 − h\[km\]) / a3)) (thesis eq. 7.1), blowing towards
/// `towards_deg` (0 = towards North, 90 = towards East) between `on_time_s` and `off_time_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriftWind {
    /// Drift wind on. Default false.
    pub enabled: bool,
    /// [m/s] a1. Default 25, range [0, 200].
    pub a1_mps: f64,
    /// \[km\] a2. Default 38, range [-100, 200].
    pub a2_km: f64,
    /// \[km\] a3. Default 11, range (0, 200].
    pub a3_km: f64,
    /// \[deg\] direction the wind blows towards, from North, clockwise. Default 90.
    pub towards_deg: f64,
    /// [m/s] extra vertical component (positive down) scaled by the same profile. Default 0.
    pub vertical_a1_mps: f64,
    /// [m/s] amplitude A of a vertical wind A·sin(2π·h / λ) (positive down; thesis 13.31:
    /// A = 1, λ = 4000 m, "10 periods during the whole descent"). Default 0, range [0, 50].
    pub vertical_sine_amplitude_mps: f64,
    /// \[m\] wavelength λ of the vertical sine in altitude. Default 4000, range (0, 1e6].
    pub vertical_sine_wavelength_m: f64,
    /// \[s\] wind switched on at this time. Default 0, range [0, ∞).
    pub on_time_s: f64,
    /// \[s\] wind switched off at this time (∞ = never). Default ∞.
    pub off_time_s: f64,
    /// \[s\] length of the linear on/off ramps starting at `on_time_s` and `off_time_s` (0 = step). Default 0, range [0, 3600].
    pub ramp_s: f64,
}

impl Default for DriftWind {
    fn default() -> Self {
        Self {
            enabled: false,
            a1_mps: thesis::DRIFT_WIND_A1_MPS,
            a2_km: thesis::DRIFT_WIND_A2_KM,
            a3_km: thesis::DRIFT_WIND_A3_KM,
            towards_deg: thesis::DRIFT_WIND_TOWARDS_DEG,
            vertical_a1_mps: 0.0,
            vertical_sine_amplitude_mps: 0.0,
            vertical_sine_wavelength_m: thesis::VERTICAL_SINE_WIND_WAVELENGTH_M,
            on_time_s: 0.0,
            off_time_s: f64::INFINITY,
            ramp_s: 0.0,
        }
    }
}

/// One height band of the gust model (thesis Table 12.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustBand {
    /// \[m\] reference height of the band.
    pub reference_height_m: f64,
    /// [m/s] standard deviation σ_v of each axis.
    pub sigma_mps: f64,
    /// \[s\] correlation time of the horizontal axes T_vh.
    pub horizontal_correlation_time_s: f64,
    /// \[s\] correlation time of the vertical axis T_vz.
    pub vertical_correlation_time_s: f64,
}

/// First-order Markov gust wind on three axes (thesis eq. 12.1, 12.19–12.20, Table 12.1).
/// σ and the correlation times are interpolated linearly in height between the band
/// reference heights (constant outside), so the process never jumps at a band edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GustWind {
    /// Gust wind on. Default false.
    pub enabled: bool,
    /// \[s\] Markov update step (thesis generates on a time grid and interpolates linearly). Default 0.1, range (0, 10].
    pub update_step_s: f64,
    /// Bands, ordered by decreasing reference height. Default: Table 12.1.
    pub bands: Vec<GustBand>,
}

impl Default for GustWind {
    fn default() -> Self {
        let band = |i: usize| GustBand {
            reference_height_m: thesis::GUST_REFERENCE_HEIGHT_M[i],
            sigma_mps: thesis::GUST_SIGMA_MPS[i],
            horizontal_correlation_time_s: thesis::GUST_HORIZONTAL_CORRELATION_TIME_S[i],
            vertical_correlation_time_s: thesis::GUST_VERTICAL_CORRELATION_TIME_S[i],
        };
        Self {
            enabled: false,
            update_step_s: 0.1,
            bands: (0..thesis::GUST_REFERENCE_HEIGHT_M.len()).map(band).collect(),
        }
    }
}
