//! Plant parameters: one struct, thesis defaults, checked once by [`PlantParams::validate`].
//!
//! Keys are stable: scenario files set them under `[plant]` (unknown keys are errors).

use interfaces::thesis;
use serde::{Deserialize, Serialize};

/// Every parameter of the truth model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[derive(Default)]
pub struct PlantParams {
    /// Canopy and payload geometry and mass (thesis Table 9.1).
    pub geometry: Geometry,
    /// Canopy aerodynamic coefficients (thesis §5.1).
    pub aero: AeroCoefficients,
    /// Titan environment (thesis §2.1).
    pub environment: Environment,
    /// Deterministic drift wind (thesis eq. 7.1).
    pub drift_wind: DriftWind,
    /// Stochastic gust wind (thesis §12.1, Table 12.1).
    pub gust_wind: GustWind,
    /// Sensor noise (thesis Table 13.1, eq. 12.23–12.24).
    pub sensors: SensorParams,
    /// Motors, pulleys and lines (thesis ch. 11, Table 11.1).
    pub actuators: crate::actuators::ActuatorParams,
    /// How the wind acts on the vehicle. Default `aerodynamic`.
    pub wind_application: WindApplication,
    /// Payload attitude actuator (thesis §12.5–12.6). Default `kind = "none"`.
    pub attitude_actuator: crate::attitude::AttitudeActuatorParams,
    /// Payload camera geometry and pointing reference (thesis §12.3).
    pub camera: crate::camera::CameraParams,
    /// Which equations of motion fly. Default `nine_dof`.
    pub dynamics: Dynamics,
    /// The point mass of `dynamics = "point_mass"` (thesis 3.9–3.10).
    pub point_mass: PointMassParams,
}

/// Which equations of motion the plant integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// The 9-DOF canopy + payload model of ch. 9 (every scenario but the point-mass ones).
    #[default]
    NineDof,
    /// The thesis' 3-DOF point mass in wind axes (3.9–3.10), which its ch. 13 wind
    /// estimation campaigns fly: state V_a, γ_a, χ_a, the bank angle φ_a imposed by
    /// `point_mass.bank_profile`, total C_L and C_D, no inertia, apparent mass or
    /// buoyancy; the wind only advects the position (3.10). Body and wind axes coincide
    /// (R_BW = I, §3.2.2): the attitude reported is [φ_a, γ_a, χ_a] for canopy and payload,
    /// α = β = 0. Deflections, motors and attitude actuators have no effect.
    PointMass,
}

/// Maximum number of steps in a point-mass bank profile.
pub const MAX_BANK_STEPS: usize = 16;

/// One step of the imposed bank history: from `start_time_s` on, φ_a = `bank_deg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BankStep {
    /// \[s\] time the step takes effect.
    pub start_time_s: f64,
    /// \[deg\] bank angle φ_a, positive right wing down (a right turn).
    pub bank_deg: f64,
}

/// The 3-DOF point mass (thesis 3.9–3.10, coefficients of §5.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PointMassParams {
    /// Total lift coefficient C_L (thesis §5.1 for the 3-DOF model: 0.5825). Range (0, 10].
    pub lift_coefficient: f64,
    /// Total drag coefficient C_D (thesis §5.1: 0.2783). Range (0, 10].
    pub drag_coefficient: f64,
    /// Imposed bank history φ_a(t) (thesis 13.32 is 0°, then 50° from 500 s to 1500 s, then
    /// 0°): at most 16 steps, start times increasing, each |φ_a| < 90°. φ_a = 0 before the
    /// first step.
    pub bank_profile: Vec<BankStep>,
}

impl Default for PointMassParams {
    fn default() -> Self {
        Self {
            lift_coefficient: thesis::POINT_MASS_LIFT_COEFFICIENT,
            drag_coefficient: thesis::POINT_MASS_DRAG_COEFFICIENT,
            bank_profile: Vec::new(),
        }
    }
}

impl PointMassParams {
    /// \[rad\] imposed bank angle φ_a at `time_s`: the latest step that has started.
    #[must_use]
    pub fn bank_rad(&self, time_s: f64) -> f64 {
        self.bank_profile
            .iter()
            .rev()
            .find(|s| time_s >= s.start_time_s)
            .map_or(0.0, |s| s.bank_deg.to_radians())
    }
}

/// How the wind (drift and gust) acts on the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindApplication {
    /// The wind enters the air-relative velocities of canopy and payload (9.34, 9.36):
    /// the physical case. V_C is the velocity over ground.
    #[default]
    Aerodynamic,
    /// The wind only advects the position (as in eq. 3.10; the thesis' §10.4 figures are
    /// consistent with this): the aerodynamics see still air, V_C is air-relative and the
    /// ground velocity is V_C + W.
    Advective,
}

/// Geometry and mass (thesis Table 9.1, eq. 9.65–9.68).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Geometry {
    /// \[m²\] canopy area S. Default 3.14, range (0, 1000].
    pub canopy_area_m2: f64,
    /// \[m\] canopy span b. Default 3.07, range (0, 100].
    pub span_m: f64,
    /// \[m\] canopy chord c. Default 1.02, range (0, 100].
    pub chord_m: f64,
    /// \[m\] canopy thickness t. Default 0.075, range (0, chord).
    pub thickness_m: f64,
    /// \[m\] canopy arc height a. Default 0.164, range [0, span).
    pub arc_height_m: f64,
    /// \[m\] suspension line length R. Default 1.84, range (0, 100].
    pub line_length_m: f64,
    /// \[deg\] rigging angle μ. Default −12, range [−45, 45].
    pub rigging_angle_deg: f64,
    /// [kg/m²] canopy areal density σ. Default 0.45, range (0, 10].
    pub areal_density_kg_m2: f64,
    /// Ratio R_P / R_B of the joint-to-canopy and joint-to-payload distances (thesis 9.67). Default 4, range (0, 100].
    pub payload_distance_ratio: f64,
    /// Aerodynamic-centre offset x_pa as a fraction of the chord, aft of P (thesis 9.68). Default 0.25, range [0, 1].
    pub aero_centre_chord_fraction: f64,
    /// \[kg\] payload mass m_B. Default 200, range (0, 10000].
    pub payload_mass_kg: f64,
    /// \[m\] payload box [W, D, H] (width y, depth x, height z). Default [0.5, 0.5, 0.5], each in (0, 10].
    pub payload_box_m: [f64; 3],
    /// Payload drag coefficient C_DB. Default 0.4, range [0, 10].
    pub payload_drag_coefficient: f64,
    /// \[m²\] payload reference area S_B. Default 0.25, range [0, 100].
    pub payload_reference_area_m2: f64,
}

impl Default for Geometry {
    fn default() -> Self {
        Self {
            canopy_area_m2: thesis::CANOPY_AREA_M2,
            span_m: thesis::CANOPY_SPAN_M,
            chord_m: thesis::CANOPY_CHORD_M,
            thickness_m: thesis::CANOPY_THICKNESS_M,
            arc_height_m: thesis::CANOPY_ARC_HEIGHT_M,
            line_length_m: thesis::LINE_LENGTH_M,
            rigging_angle_deg: thesis::RIGGING_ANGLE_DEG,
            areal_density_kg_m2: thesis::CANOPY_AREAL_DENSITY_KG_M2,
            payload_distance_ratio: thesis::PAYLOAD_DISTANCE_RATIO,
            aero_centre_chord_fraction: thesis::AERO_CENTRE_CHORD_FRACTION,
            payload_mass_kg: thesis::PAYLOAD_MASS_KG,
            payload_box_m: thesis::PAYLOAD_BOX_M,
            payload_drag_coefficient: thesis::PAYLOAD_DRAG_COEFFICIENT,
            payload_reference_area_m2: thesis::PAYLOAD_REFERENCE_AREA_M2,
        }
    }
}

impl Geometry {
    /// \[kg\] canopy fabric mass σ·S (§9.2): what moves with the canopy besides the enclosed
    /// air (eq. 9.15), and with the payload the mass of the point mass (3.9).
    #[must_use]
    pub fn canopy_fabric_mass_kg(&self) -> f64 {
        self.areal_density_kg_m2 * self.canopy_area_m2
    }
}

/// Canopy aerodynamic coefficients (thesis §5.1, from its ref. \[2\] Table 5.3). Angles in rad,
/// rates non-dimensional (b/2V, c/2V), deflections in m as the thesis uses them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct AeroCoefficients {
    pub cd0: f64,
    pub cd_alpha2: f64,
    pub cd_delta_s: f64,
    pub cy_beta: f64,
    pub cl0: f64,
    pub cl_alpha: f64,
    pub cl_delta_s: f64,
    pub cm0: f64,
    pub cm_alpha: f64,
    pub cm_q: f64,
    pub cl_roll_beta: f64,
    pub cl_roll_p: f64,
    pub cl_roll_r: f64,
    pub cl_roll_delta_a: f64,
    pub cn_beta: f64,
    pub cn_p: f64,
    pub cn_r: f64,
    pub cn_delta_a: f64,
}

impl Default for AeroCoefficients {
    fn default() -> Self {
        Self {
            cd0: thesis::AERO_CD0,
            cd_alpha2: thesis::AERO_CD_ALPHA2_PER_RAD2,
            cd_delta_s: thesis::AERO_CD_DELTA_S_PER_M,
            cy_beta: thesis::AERO_CY_BETA_PER_RAD,
            cl0: thesis::AERO_CL0,
            cl_alpha: thesis::AERO_CL_ALPHA_PER_RAD,
            cl_delta_s: thesis::AERO_CL_DELTA_S_PER_M,
            cm0: thesis::AERO_CM0,
            cm_alpha: thesis::AERO_CM_ALPHA_PER_RAD,
            cm_q: thesis::AERO_CM_Q,
            cl_roll_beta: thesis::AERO_CL_ROLL_BETA_PER_RAD,
            cl_roll_p: thesis::AERO_CL_ROLL_P,
            cl_roll_r: thesis::AERO_CL_ROLL_R,
            cl_roll_delta_a: thesis::AERO_CL_ROLL_DELTA_A_PER_M,
            cn_beta: thesis::AERO_CN_BETA_PER_RAD,
            cn_p: thesis::AERO_CN_P,
            cn_r: thesis::AERO_CN_R,
            cn_delta_a: thesis::AERO_CN_DELTA_A_PER_M,
        }
    }
}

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
    /// Buoyancy on canopy and payload (Archimedes, see the README's model notes). Default true.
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

/// Sensor noise. With `perfect_sensors` every sensor reports the truth exactly (thesis' idealised
/// knowledge, "all states known").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorParams {
    /// Report truth without noise. Default false.
    pub perfect_sensors: bool,
    /// \[m\] navigation-fix position noise σ per axis. Default 1.0 (thesis gives none; see README).
    pub nav_position_sigma_m: f64,
    /// [m/s] navigation-fix ground-velocity noise σ per axis (Table 13.1). Default 0.1.
    pub nav_velocity_sigma_mps: f64,
    /// [m/s] airspeed noise σ_Va (Table 13.1). Default 0.2.
    pub airspeed_sigma_mps: f64,
    /// \[deg\] flight-path and heading angle noise σ_γa = σ_χa (Table 13.1). Default 1.
    pub air_angle_sigma_deg: f64,
    /// \[deg\] attitude (Euler angle) noise σ, canopy and payload (Table 13.1 "orientation"). Default 1.
    pub attitude_sigma_deg: f64,
    /// [deg/s] canopy and payload rate noise σ of the attitude sample. Default 0.1.
    pub rate_sigma_dps: f64,
    /// [rad/s^0.5] gyro rate-noise density σ_gv (eq. 12.23). Default √10·1e-7.
    pub gyro_sigma_v: f64,
    /// [rad/s^1.5] gyro bias random-walk density σ_gu (eq. 12.24). Default √10·1e-10.
    pub gyro_sigma_u: f64,
    /// Gyro scale-factor error χ_g (eq. 12.23). Default 0.005.
    pub gyro_scale_factor: f64,
    /// [deg/h] initial gyro bias β_g(0), each axis (eq. 12.24). Default 1.
    pub gyro_initial_bias_dph: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            perfect_sensors: false,
            nav_position_sigma_m: 1.0,
            nav_velocity_sigma_mps: thesis::GROUND_VELOCITY_SIGMA_MPS,
            airspeed_sigma_mps: thesis::AIRSPEED_SIGMA_MPS,
            air_angle_sigma_deg: thesis::ORIENTATION_SIGMA_DEG,
            attitude_sigma_deg: thesis::ORIENTATION_SIGMA_DEG,
            rate_sigma_dps: 0.1,
            gyro_sigma_v: thesis::GYRO_SIGMA_V_RAD_PER_SQRT_S,
            gyro_sigma_u: thesis::GYRO_SIGMA_U_RAD_PER_S_SQRT_S,
            gyro_scale_factor: thesis::GYRO_SCALE_FACTOR,
            gyro_initial_bias_dph: thesis::GYRO_INITIAL_BIAS_DEG_PER_H,
        }
    }
}

/// Initial state of the descent (thesis §5.1: h = 40 km, V_C = [10, 0, 3] m/s, the rest 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialState {
    /// \[m\] altitude of joint C above the surface. Default 40 000, range (0, 500 000].
    pub altitude_m: f64,
    /// [m/s] NED ground velocity of joint C. Default [10, 0, 3].
    pub velocity_ned_mps: [f64; 3],
    /// \[deg\] canopy Euler angles [φ, θ, ψ]. Default 0.
    pub canopy_euler_deg: [f64; 3],
    /// \[deg\] payload Euler angles [φ, θ, ψ]. Default 0.
    pub payload_euler_deg: [f64; 3],
    /// [deg/s] canopy body rates [p, q, r]. Default 0.
    pub canopy_rates_dps: [f64; 3],
    /// [deg/s] payload body rates [p, q, r]. Default 0.
    pub payload_rates_dps: [f64; 3],
    /// \[deg\] latitude of the release point. Default 0.
    pub latitude_deg: f64,
    /// \[deg\] longitude of the release point. Default 0.
    pub longitude_deg: f64,
}

impl Default for InitialState {
    fn default() -> Self {
        Self {
            altitude_m: thesis::RELEASE_ALTITUDE_M,
            velocity_ned_mps: thesis::RELEASE_VELOCITY_NED_MPS,
            canopy_euler_deg: [0.0; 3],
            payload_euler_deg: [0.0; 3],
            canopy_rates_dps: [0.0; 3],
            payload_rates_dps: [0.0; 3],
            latitude_deg: 0.0,
            longitude_deg: 0.0,
        }
    }
}

/// A parameter outside its range: the dotted key and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// Dotted key, e.g. `plant.geometry.span_m`.
    pub key: &'static str,
    /// The allowed range or rule.
    pub expected: &'static str,
    /// The value given.
    pub value: f64,
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} = {} is out of range: expected {}",
            self.key, self.value, self.expected
        )
    }
}

impl std::error::Error for ParamError {}

fn check(key: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<(), ParamError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(ParamError { key, expected, value })
    }
}

fn in_open_closed(v: f64, lo: f64, hi: f64) -> bool {
    v > lo && v <= hi
}

impl PlantParams {
    /// Check every parameter against its range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let g = &self.geometry;
        check(
            "plant.geometry.canopy_area_m2",
            g.canopy_area_m2,
            in_open_closed(g.canopy_area_m2, 0.0, 1000.0),
            "(0, 1000]",
        )?;
        check(
            "plant.geometry.span_m",
            g.span_m,
            in_open_closed(g.span_m, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.geometry.chord_m",
            g.chord_m,
            in_open_closed(g.chord_m, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.geometry.thickness_m",
            g.thickness_m,
            g.thickness_m > 0.0 && g.thickness_m < g.chord_m,
            "(0, chord_m)",
        )?;
        check(
            "plant.geometry.arc_height_m",
            g.arc_height_m,
            g.arc_height_m >= 0.0 && g.arc_height_m < g.span_m,
            "[0, span_m)",
        )?;
        check(
            "plant.geometry.line_length_m",
            g.line_length_m,
            in_open_closed(g.line_length_m, 0.0, 100.0)
                && g.span_m / (2.0 * g.line_length_m) < core::f64::consts::FRAC_PI_2,
            "(0, 100] and span_m / (2 line_length_m) < π/2",
        )?;
        check(
            "plant.geometry.rigging_angle_deg",
            g.rigging_angle_deg,
            (-45.0..=45.0).contains(&g.rigging_angle_deg),
            "[-45, 45]",
        )?;
        check(
            "plant.geometry.areal_density_kg_m2",
            g.areal_density_kg_m2,
            in_open_closed(g.areal_density_kg_m2, 0.0, 10.0),
            "(0, 10]",
        )?;
        check(
            "plant.geometry.payload_distance_ratio",
            g.payload_distance_ratio,
            in_open_closed(g.payload_distance_ratio, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.geometry.aero_centre_chord_fraction",
            g.aero_centre_chord_fraction,
            (0.0..=1.0).contains(&g.aero_centre_chord_fraction),
            "[0, 1]",
        )?;
        check(
            "plant.geometry.payload_mass_kg",
            g.payload_mass_kg,
            in_open_closed(g.payload_mass_kg, 0.0, 10_000.0),
            "(0, 10000]",
        )?;
        for d in g.payload_box_m {
            check(
                "plant.geometry.payload_box_m",
                d,
                in_open_closed(d, 0.0, 10.0),
                "each in (0, 10]",
            )?;
        }
        check(
            "plant.geometry.payload_drag_coefficient",
            g.payload_drag_coefficient,
            (0.0..=10.0).contains(&g.payload_drag_coefficient),
            "[0, 10]",
        )?;
        check(
            "plant.geometry.payload_reference_area_m2",
            g.payload_reference_area_m2,
            (0.0..=100.0).contains(&g.payload_reference_area_m2),
            "[0, 100]",
        )?;
        let a = &self.aero;
        for (k, v) in [
            ("plant.aero.*", a.cd0),
            ("plant.aero.*", a.cd_alpha2),
            ("plant.aero.*", a.cd_delta_s),
            ("plant.aero.*", a.cy_beta),
            ("plant.aero.*", a.cl0),
            ("plant.aero.*", a.cl_alpha),
            ("plant.aero.*", a.cl_delta_s),
            ("plant.aero.*", a.cm0),
            ("plant.aero.*", a.cm_alpha),
            ("plant.aero.*", a.cm_q),
            ("plant.aero.*", a.cl_roll_beta),
            ("plant.aero.*", a.cl_roll_p),
            ("plant.aero.*", a.cl_roll_r),
            ("plant.aero.*", a.cl_roll_delta_a),
            ("plant.aero.*", a.cn_beta),
            ("plant.aero.*", a.cn_p),
            ("plant.aero.*", a.cn_r),
            ("plant.aero.*", a.cn_delta_a),
        ] {
            check(k, v, v.is_finite() && v.abs() <= 100.0, "finite, |value| <= 100")?;
        }
        let e = &self.environment;
        check(
            "plant.environment.gravity_mps2",
            e.gravity_mps2,
            in_open_closed(e.gravity_mps2, 0.0, 30.0),
            "(0, 30]",
        )?;
        check(
            "plant.environment.planet_radius_m",
            e.planet_radius_m,
            in_open_closed(e.planet_radius_m, 0.0, 1e8),
            "(0, 1e8]",
        )?;
        check(
            "plant.environment.surface_density_kg_m3",
            e.surface_density_kg_m3,
            in_open_closed(e.surface_density_kg_m3, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.environment.density_decay_per_km",
            e.density_decay_per_km,
            (0.0..=10.0).contains(&e.density_decay_per_km),
            "[0, 10]",
        )?;
        let w = &self.drift_wind;
        check(
            "plant.drift_wind.a1_mps",
            w.a1_mps,
            (0.0..=200.0).contains(&w.a1_mps),
            "[0, 200]",
        )?;
        check(
            "plant.drift_wind.a2_km",
            w.a2_km,
            (-100.0..=200.0).contains(&w.a2_km),
            "[-100, 200]",
        )?;
        check(
            "plant.drift_wind.a3_km",
            w.a3_km,
            in_open_closed(w.a3_km, 0.0, 200.0),
            "(0, 200]",
        )?;
        check(
            "plant.drift_wind.towards_deg",
            w.towards_deg,
            w.towards_deg.is_finite(),
            "finite",
        )?;
        check(
            "plant.drift_wind.vertical_a1_mps",
            w.vertical_a1_mps,
            w.vertical_a1_mps.abs() <= 50.0,
            "[-50, 50]",
        )?;
        check(
            "plant.drift_wind.vertical_sine_amplitude_mps",
            w.vertical_sine_amplitude_mps,
            (0.0..=50.0).contains(&w.vertical_sine_amplitude_mps),
            "[0, 50]",
        )?;
        check(
            "plant.drift_wind.vertical_sine_wavelength_m",
            w.vertical_sine_wavelength_m,
            w.vertical_sine_wavelength_m > 0.0 && w.vertical_sine_wavelength_m <= 1e6,
            "(0, 1e6]",
        )?;
        check(
            "plant.drift_wind.on_time_s",
            w.on_time_s,
            w.on_time_s >= 0.0 && w.on_time_s.is_finite(),
            "[0, ∞)",
        )?;
        check(
            "plant.drift_wind.off_time_s",
            w.off_time_s,
            w.off_time_s >= w.on_time_s,
            ">= on_time_s",
        )?;
        check(
            "plant.drift_wind.ramp_s",
            w.ramp_s,
            (0.0..=3600.0).contains(&w.ramp_s),
            "[0, 3600]",
        )?;
        let gw = &self.gust_wind;
        check(
            "plant.gust_wind.update_step_s",
            gw.update_step_s,
            in_open_closed(gw.update_step_s, 0.0, 10.0),
            "(0, 10]",
        )?;
        check(
            "plant.gust_wind.bands",
            gw.bands.len() as f64,
            !gw.bands.is_empty(),
            "at least one band",
        )?;
        for pair in gw.bands.windows(2) {
            check(
                "plant.gust_wind.bands.reference_height_m",
                pair[1].reference_height_m,
                pair[1].reference_height_m < pair[0].reference_height_m,
                "strictly decreasing from band to band",
            )?;
        }
        for b in &gw.bands {
            check(
                "plant.gust_wind.bands.sigma_mps",
                b.sigma_mps,
                (0.0..=50.0).contains(&b.sigma_mps),
                "[0, 50]",
            )?;
            check(
                "plant.gust_wind.bands.horizontal_correlation_time_s",
                b.horizontal_correlation_time_s,
                in_open_closed(b.horizontal_correlation_time_s, 0.0, 1e4),
                "(0, 1e4]",
            )?;
            check(
                "plant.gust_wind.bands.vertical_correlation_time_s",
                b.vertical_correlation_time_s,
                in_open_closed(b.vertical_correlation_time_s, 0.0, 1e4),
                "(0, 1e4]",
            )?;
        }
        let ac = &self.actuators;
        for (k, v, hi) in [
            ("plant.actuators.pulley_radius_m", ac.pulley_radius_m, 1.0),
            ("plant.actuators.inertia_kg_m2", ac.inertia_kg_m2, 10.0),
            ("plant.actuators.motor_constant", ac.motor_constant, 10.0),
            ("plant.actuators.resistance_ohm", ac.resistance_ohm, 100.0),
            ("plant.actuators.inductance_h", ac.inductance_h, 1.0),
            ("plant.actuators.max_supply_voltage_v", ac.max_supply_voltage_v, 100.0),
            ("plant.actuators.max_line_travel_m", ac.max_line_travel_m, 1.0),
        ] {
            check(
                k,
                v,
                in_open_closed(v, 0.0, hi),
                "(0, upper bound] (see the parameter's doc)",
            )?;
        }
        check(
            "plant.actuators.damping_nms_per_rad",
            ac.damping_nms_per_rad,
            (0.0..=100.0).contains(&ac.damping_nms_per_rad),
            "[0, 100]",
        )?;
        let s = &self.sensors;
        for (k, v) in [
            ("plant.sensors.nav_position_sigma_m", s.nav_position_sigma_m),
            ("plant.sensors.nav_velocity_sigma_mps", s.nav_velocity_sigma_mps),
            ("plant.sensors.airspeed_sigma_mps", s.airspeed_sigma_mps),
            ("plant.sensors.air_angle_sigma_deg", s.air_angle_sigma_deg),
            ("plant.sensors.attitude_sigma_deg", s.attitude_sigma_deg),
            ("plant.sensors.rate_sigma_dps", s.rate_sigma_dps),
            ("plant.sensors.gyro_sigma_v", s.gyro_sigma_v),
            ("plant.sensors.gyro_sigma_u", s.gyro_sigma_u),
            ("plant.sensors.gyro_scale_factor", s.gyro_scale_factor),
            ("plant.sensors.gyro_initial_bias_dph", s.gyro_initial_bias_dph),
        ] {
            check(k, v, (0.0..=1000.0).contains(&v), "[0, 1000]")?;
        }
        let aa = &self.attitude_actuator;
        check(
            "plant.attitude_actuator.wheel_inertia_kg_m2",
            aa.wheel_inertia_kg_m2,
            in_open_closed(aa.wheel_inertia_kg_m2, 0.0, 100.0),
            "(0, 100]",
        )?;
        check(
            "plant.attitude_actuator.wheel_max_torque_nm",
            aa.wheel_max_torque_nm,
            in_open_closed(aa.wheel_max_torque_nm, 0.0, 1000.0),
            "(0, 1000]",
        )?;
        check(
            "plant.attitude_actuator.wheel_max_momentum_nms",
            aa.wheel_max_momentum_nms,
            in_open_closed(aa.wheel_max_momentum_nms, 0.0, 1e5),
            "(0, 1e5]",
        )?;
        let cam = &self.camera;
        for v in cam.position_from_joint_m {
            check(
                "plant.camera.position_from_joint_m",
                v,
                (-10.0..=10.0).contains(&v),
                "each in [-10, 10]",
            )?;
        }
        let [px, py, pz] = cam.position_from_joint_m;
        check(
            "plant.camera.position_from_joint_m",
            (px * px + pz * pz).min(py * py + pz * pz),
            px * px + pz * pz > 0.0 && py * py + pz * pz > 0.0,
            "x²+z² > 0 and y²+z² > 0 (the radii of eq. 12.32-12.33)",
        )?;
        for v in cam.reference_payload_euler_rad {
            check(
                "plant.camera.reference_payload_euler_rad",
                v,
                v.is_finite() && v.abs() <= core::f64::consts::PI,
                "each in [-π, π]",
            )?;
        }
        let pitch = cam.reference_payload_euler_rad[1];
        check(
            "plant.camera.reference_payload_euler_rad[pitch]",
            pitch,
            pitch.abs() < core::f64::consts::FRAC_PI_2,
            "(-π/2, π/2)",
        )?;
        self.point_mass.validate()
    }
}

impl PointMassParams {
    fn validate(&self) -> Result<(), ParamError> {
        check(
            "plant.point_mass.lift_coefficient",
            self.lift_coefficient,
            in_open_closed(self.lift_coefficient, 0.0, 10.0),
            "(0, 10]",
        )?;
        check(
            "plant.point_mass.drag_coefficient",
            self.drag_coefficient,
            in_open_closed(self.drag_coefficient, 0.0, 10.0),
            "(0, 10]",
        )?;
        check(
            "plant.point_mass.bank_profile",
            self.bank_profile.len() as f64,
            self.bank_profile.len() <= MAX_BANK_STEPS,
            "at most 16 steps",
        )?;
        let mut previous = f64::NEG_INFINITY;
        for step in &self.bank_profile {
            check(
                "plant.point_mass.bank_profile.start_time_s",
                step.start_time_s,
                step.start_time_s >= 0.0 && step.start_time_s.is_finite() && step.start_time_s > previous,
                "finite, ≥ 0 and increasing from step to step",
            )?;
            check(
                "plant.point_mass.bank_profile.bank_deg",
                step.bank_deg,
                step.bank_deg.abs() < 90.0,
                "(-90, 90)",
            )?;
            previous = step.start_time_s;
        }
        Ok(())
    }
}

impl InitialState {
    /// Check the initial state.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "initial.altitude_m",
            self.altitude_m,
            in_open_closed(self.altitude_m, 0.0, 500_000.0),
            "(0, 500000]",
        )?;
        for v in self.velocity_ned_mps {
            check(
                "initial.velocity_ned_mps",
                v,
                v.abs() <= 1000.0,
                "each in [-1000, 1000]",
            )?;
        }
        for v in self.canopy_euler_deg.iter().chain(self.payload_euler_deg.iter()) {
            check(
                "initial.*_euler_deg",
                *v,
                v.abs() <= 180.0,
                "each in [-180, 180]; pitch within ±89",
            )?;
        }
        for v in [self.canopy_euler_deg[1], self.payload_euler_deg[1]] {
            check("initial.*_euler_deg[pitch]", v, v.abs() < 89.0, "(-89, 89)")?;
        }
        for v in self.canopy_rates_dps.iter().chain(self.payload_rates_dps.iter()) {
            check("initial.*_rates_dps", *v, v.abs() <= 3600.0, "each in [-3600, 3600]")?;
        }
        check(
            "initial.latitude_deg",
            self.latitude_deg,
            self.latitude_deg.abs() < 89.0,
            "(-89, 89)",
        )?;
        check(
            "initial.longitude_deg",
            self.longitude_deg,
            self.longitude_deg.abs() <= 180.0,
            "[-180, 180]",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thesis prints σ_gv = √10·10⁻⁷ and σ_gu = √10·10⁻¹⁰ (12.23–12.24); the defaults
    /// were computed so before they came from `interfaces::thesis` as literals.
    #[test]
    fn gyro_noise_densities_are_root_ten_times_the_printed_powers_bit_for_bit() {
        let s = SensorParams::default();
        assert_eq!(s.gyro_sigma_v.to_bits(), (10f64.sqrt() * 1e-7).to_bits());
        assert_eq!(s.gyro_sigma_u.to_bits(), (10f64.sqrt() * 1e-10).to_bits());
    }

    #[test]
    fn defaults_are_valid() {
        assert_eq!(PlantParams::default().validate(), Ok(()));
        assert_eq!(InitialState::default().validate(), Ok(()));
    }
}
