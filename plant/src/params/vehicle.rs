//! The vehicle: canopy and payload geometry and mass (thesis Table 9.1) and the canopy's
//! aerodynamic coefficients (§5.1).

use interfaces::thesis;
use serde::{Deserialize, Serialize};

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
