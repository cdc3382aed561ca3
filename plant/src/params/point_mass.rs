//! The 3-DOF point mass of `dynamics = "point_mass"` (thesis 3.9–3.10, §5.1).

use interfaces::thesis;
use serde::{Deserialize, Serialize};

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
