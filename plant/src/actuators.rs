//! Actuation (thesis ch. 11): two DC motors with pulleys reel the left and right control
//! lines in; the effective deflection follows the pulley angle (11.24), the line tension
//! follows the line geometry and the aerodynamic moment of the deflection (11.3–11.14).
//!
//! Readings (also in docs/model.md, model notes):
//! - Sign of δa: eq. 3.12 defines δa = δr − δl, and with C_nδa > 0 a positive δa turns the
//!   canopy right, as pulling the right line does; 11.1–11.2 as printed assign δa > 0 to
//!   the left line. We keep 3.12: δa > 0 ⇒ δr = δa, δl = 0; δa < 0 ⇒ δl = −δa, δr = 0.
//! - 11.5 as printed has the law of cosines with the wrong sign and a factor 2; the angle
//!   at P between the lever R_P and the half span in the shortened triangle is
//!   cos β1 = (R_P² + (b/2)² − (d2 − δ)²) / (R_P·b), which is 90° at δ = 0 (Fig. 11.1).
//! - 11.21 as printed has +c·ω, which feeds energy in: the damping torque is −c·ω.
//! - A line cannot push: the effective deflection is clamped to [0, max_line_travel_m].
//! - The line power is f·δ̇ with the exact line speed δ̇ = R_m·ω (the thesis differentiates
//!   δ numerically, 11.15–11.16).

use interfaces::thesis;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Motor, pulley and driver parameters (thesis Table 11.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorParams {
    /// δa (and δs) reach the aerodynamics directly, no motors (thesis ch. 10 set-up). Default false.
    pub ideal_actuators: bool,
    /// \[m\] pulley radius R_m. Default 0.04775, range (0, 1].
    pub pulley_radius_m: f64,
    /// [kg·m²] motor + pulley inertia J. Default 0.05, range (0, 10].
    pub inertia_kg_m2: f64,
    /// [N·m·s/rad] viscous damping c. Default 0.1, range [0, 100].
    pub damping_nms_per_rad: f64,
    /// [N·m/A = V·s/rad] motor constant k (11.19–11.20). Default 0.1, range (0, 10].
    pub motor_constant: f64,
    /// \[Ω\] armature resistance R_a. Default 0.01, range (0, 100].
    pub resistance_ohm: f64,
    /// \[H\] armature inductance L_a. Default 1e-4, range (0, 1].
    pub inductance_h: f64,
    /// \[V\] largest supply voltage the driver delivers, |e_a| ≤ e_a,max. Default 0.1, range (0, 100].
    pub max_supply_voltage_v: f64,
    /// \[m\] largest line shortening (pulley end stop). Default 0.1, range (0, 1].
    pub max_line_travel_m: f64,
}

impl Default for ActuatorParams {
    fn default() -> Self {
        Self {
            ideal_actuators: false,
            pulley_radius_m: thesis::PULLEY_RADIUS_M,
            inertia_kg_m2: thesis::MOTOR_INERTIA_KG_M2,
            damping_nms_per_rad: thesis::MOTOR_DAMPING_NMS_PER_RAD,
            motor_constant: thesis::MOTOR_CONSTANT_NM_PER_A,
            resistance_ohm: thesis::ARMATURE_RESISTANCE_OHM,
            inductance_h: thesis::ARMATURE_INDUCTANCE_H,
            max_supply_voltage_v: thesis::MAX_SUPPLY_VOLTAGE_V,
            max_line_travel_m: thesis::MAX_DEFLECTION_M,
        }
    }
}

/// Index of the left and right motor.
pub const LEFT: usize = 0;
/// Index of the right motor.
pub const RIGHT: usize = 1;

impl ActuatorParams {
    /// \[m\] effective line deflection of a pulley at angle `theta_rad` (11.24), clamped to
    /// the line's travel (a line cannot push).
    #[must_use]
    pub fn effective_deflection_m(&self, theta_rad: f64) -> f64 {
        (theta_rad * self.pulley_radius_m).clamp(0.0, self.max_line_travel_m)
    }

    /// \[V\] supply voltage the driver applies for a commanded `volts` (saturated).
    #[must_use]
    pub fn applied_voltage_v(&self, volts: f64) -> f64 {
        if volts.is_finite() {
            volts.clamp(-self.max_supply_voltage_v, self.max_supply_voltage_v)
        } else {
            0.0
        }
    }

    /// Motor state derivatives (11.17–11.21, damping sign read as −c·ω):
    /// returns (di/dt [A/s], dω/dt [rad/s²], dθ/dt [rad/s]).
    #[must_use]
    pub fn motor_derivatives(&self, current_a: f64, rate_radps: f64, supply_v: f64, tension_n: f64) -> (f64, f64, f64) {
        let di = (supply_v - self.motor_constant * rate_radps - self.resistance_ohm * current_a) / self.inductance_h;
        let dw = (-self.pulley_radius_m * tension_n + self.motor_constant * current_a
            - self.damping_nms_per_rad * rate_radps)
            / self.inertia_kg_m2;
        (di, dw, rate_radps)
    }
}

/// Geometry needed for the line tension, with the constants of 11.4–11.6 that depend on
/// it alone (computed once, by the same expressions, so the tension has the same bits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineGeometry {
    /// \[m\] |R_P|.
    r_p_m: f64,
    /// \[m\] |R_B|.
    r_b_m: f64,
    /// \[m\] span b.
    span_m: f64,
    /// \[rad\] rigging angle μ.
    rigging_rad: f64,
    /// \[m\] b/2.
    half_span_m: f64,
    /// \[m²\] |R_P|² + (b/2)².
    sum_sq_m2: f64,
    /// \[m\] d2 of 11.4, the line length C → tip at rest.
    rest_length_m: f64,
    /// sin μ, cos μ.
    sin_cos_rigging: (f64, f64),
}

impl LineGeometry {
    /// From |R_P| and |R_B| \[m\], the span b \[m\] and the rigging angle μ \[rad\].
    #[must_use]
    pub fn new(r_p_m: f64, r_b_m: f64, span_m: f64, rigging_rad: f64) -> Self {
        let half_span_m = 0.5 * span_m;
        let sum_sq_m2 = r_p_m * r_p_m + half_span_m * half_span_m;
        Self {
            r_p_m,
            r_b_m,
            span_m,
            rigging_rad,
            half_span_m,
            sum_sq_m2,
            rest_length_m: sum_sq_m2.sqrt(),
            sin_cos_rigging: rigging_rad.sin_cos(),
        }
    }
}

/// \[N\] tension of one control line and its NED direction (11.3–11.14), for a deflection
/// `delta_m` of that line (`side` = [`LEFT`] or [`RIGHT`]) at dynamic pressure × area
/// `q_s`, canopy and payload attitudes `t_p`, `t_b` (G → body).
#[must_use]
#[allow(clippy::too_many_arguments)] // each is one quantity of 11.3–11.14
pub fn line_tension(
    geo: &LineGeometry,
    cl_delta_a: f64,
    cn_delta_a: f64,
    q_s: f64,
    delta_m: f64,
    side: usize,
    t_p: &Matrix3<f64>,
    t_b: &Matrix3<f64>,
) -> (f64, Vector3<f64>) {
    if delta_m <= 0.0 {
        return (0.0, Vector3::zeros());
    }
    let half_b = geo.half_span_m;
    // 11.4: line length C → tip at rest; 11.5 (law of cosines, see the module notes).
    let shortened = geo.rest_length_m - delta_m;
    let cos_b1 = ((geo.sum_sq_m2 - shortened * shortened) / (geo.r_p_m * geo.span_m)).clamp(-1.0, 1.0);
    let beta1 = cos_b1.acos();
    // 11.6: the line C → tip in canopy axes (the left line mirrors y).
    let y_sign = if side == LEFT { -1.0 } else { 1.0 };
    let (smu, cmu) = geo.sin_cos_rigging;
    let d2p = Vector3::new(
        -geo.r_p_m * smu,
        y_sign * half_b * beta1.sin(),
        -geo.r_p_m * cmu + half_b * beta1.cos(),
    );
    // 11.3: the moment of this line's deflection (δr enters with +, δl with −).
    let s = if side == RIGHT { delta_m } else { -delta_m };
    let tau_p = Vector3::new(geo.span_m * cl_delta_a * s, 0.0, geo.span_m * cn_delta_a * s) * q_s;
    // 11.7–11.10: to NED; the system mass centre is taken at the payload's.
    let tau_n = t_p.transpose() * tau_p;
    let d2n = t_p.transpose() * d2p;
    let d_cm_n = t_b.transpose() * Vector3::new(0.0, 0.0, -geo.r_b_m);
    // 11.12–11.14.
    let cos_b2 = (d2n.dot(&d_cm_n) / (d2n.norm() * d_cm_n.norm())).clamp(-1.0, 1.0);
    let sin_b2 = (1.0 - cos_b2 * cos_b2).sqrt();
    if sin_b2 < 1e-6 {
        return (0.0, Vector3::zeros());
    }
    let f = tau_n.norm() / (d_cm_n.norm() * sin_b2);
    (f, d2n * (f / d2n.norm()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_removes_energy_and_back_emf_brakes() {
        let p = ActuatorParams::default();
        // Free pulley spinning, no current, no tension: it decelerates.
        let (_, dw, _) = p.motor_derivatives(0.0, 1.0, 0.0, 0.0);
        assert!(dw < 0.0);
        // Spinning with zero supply: the back-EMF drives a braking current.
        let (di, _, _) = p.motor_derivatives(0.0, 1.0, 0.0, 0.0);
        assert!(di < 0.0);
        // Steady state at constant voltage and no load: ω = k·e / (k² + R·c).
        let e = 0.1;
        let w = p.motor_constant * e / (p.motor_constant.powi(2) + p.resistance_ohm * p.damping_nms_per_rad);
        let i = (e - p.motor_constant * w) / p.resistance_ohm;
        let (di, dw, _) = p.motor_derivatives(i, w, e, 0.0);
        assert!(di.abs() < 1e-9 && dw.abs() < 1e-9);
    }

    #[test]
    fn deflection_is_clamped_to_the_line_travel() {
        let p = ActuatorParams::default();
        assert_eq!(p.effective_deflection_m(-1.0), 0.0);
        assert!((p.effective_deflection_m(1.0) - thesis::PULLEY_RADIUS_M).abs() < 1e-12);
        assert_eq!(p.effective_deflection_m(10.0), 0.1);
        assert_eq!(p.applied_voltage_v(5.0), 0.1);
        assert_eq!(p.applied_voltage_v(f64::NAN), 0.0);
    }

    #[test]
    fn tension_is_symmetric_and_of_the_thesis_order() {
        // |R_P|, |R_B| as Table 9.1 prints them.
        let geo = LineGeometry::new(
            thesis::PRINTED_R_P_M,
            thesis::PRINTED_R_B_M,
            thesis::CANOPY_SPAN_M,
            thesis::RIGGING_ANGLE_DEG.to_radians(),
        );
        let (cl_da, cn_da) = (thesis::AERO_CL_ROLL_DELTA_A_PER_M, thesis::AERO_CN_DELTA_A_PER_M);
        let id = Matrix3::identity();
        // Glide trim: q·S ≈ weight / C_R ≈ 440 N; δ = δ_max.
        let (fr, vr) = line_tension(&geo, cl_da, cn_da, 440.0, 0.1, RIGHT, &id, &id);
        let (fl, vl) = line_tension(&geo, cl_da, cn_da, 440.0, 0.1, LEFT, &id, &id);
        assert!((fr - fl).abs() < 1e-9);
        assert!((vr.y + vl.y).abs() < 1e-9 && (vr.x - vl.x).abs() < 1e-9);
        assert!(fr > 5.0 && fr < 20.0, "tension {fr} N (thesis ≈ 13 N)");
        assert_eq!(line_tension(&geo, cl_da, cn_da, 440.0, 0.0, RIGHT, &id, &id).0, 0.0);
    }
}
