//! Payload attitude actuators (thesis ch. 12): an ideal control torque on the payload
//! (§12.6, eq. 12.56–12.57) or three reaction wheels along the payload body axes (§12.5.1,
//! eq. 12.34–12.54).
//!
//! Readings of the printed equations:
//! 1. Ideal torque (12.57): the control moment M_c [N·m, payload body axes] is added to B3,
//!    the right-hand side of the payload's rotational row of 9.48 (9.51 in the thesis'
//!    numbering of the blocks), with no dynamics and no limit.
//! 2. Wheels, state: the thesis integrates the wheel speeds ω_w relative to the payload and
//!    solves the 15×15 system 12.42 for [ω̇_B, ω̇_P, V̇_C, F_C, ω̇_w]. Its last row (12.40,
//!    B5 = τ_w, 12.49) reads J_w·(ω̇_w + ω̇_B) = τ_w: the wheels' absolute axial angular
//!    momentum h_w = J_w·(ω_w + ω_B) (12.36) obeys ḣ_w = τ_w (12.38). We integrate h_w
//!    (an exact change of variables) and read ω_w = h_w / I_w − ω_B.
//! 3. Wheels, payload row: subtracting row 5 from row 3 of 12.42 cancels the J_w·ω̇_B and
//!    J_w·ω̇_w terms (12.39 − 12.40) and leaves the row of 9.48 with
//!    B3 = −Ω_B·I_B·ω_B − ω_B × h_w − τ_w (12.47 with 12.49 moved to the right; the M_gB of
//!    12.47 is zero about the mass centre, model.rs reading 2). So the 12×12 solve is kept,
//!    the payload feels the motors' reaction −τ_w plus the gyroscopic coupling −ω_B × h_w,
//!    and J_w = I_w·1 (12.41, three identical wheels on the principal axes) does not add to
//!    the payload inertia (a wheel under zero motor torque spins freely).
//! 4. Realisation: a demanded payload torque τ_d is realised by the motor torques
//!    τ_w = −τ_d, limited per axis to |τ_w| ≤ τ_max (12.50) and so that the wheel's relative
//!    momentum J_w·ω_w stays within ±h_max (12.51): a wheel at its momentum limit takes no
//!    torque that would drive it further. The limits are evaluated once per plant step from
//!    the state at the step's start and held over the step (the wheel drive samples its
//!    tachometer), so a step never overshoots h_max by more than the I_w·Δω_B of the
//!    payload's own motion during that step.
//! 5. Units: 12.54 gives I_w = m_w·R_w² = 2.096 kg·m², as printed. With h_max = 100 N·m·s
//!    (12.53) that is a top wheel speed of 47.7 rad/s (456 rpm); a wheel of the HR16 class
//!    the thesis cites reaches its 100 N·m·s near 6000 rpm, i.e. I_w ≈ 0.16 kg·m². Only the
//!    reported wheel speed and the I_w·ω_B part of the relative momentum depend on I_w
//!    (reading 3), so the printed value is kept as the default.

use interfaces::thesis;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which payload attitude actuator flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeActuatorKind {
    /// No payload attitude actuator (thesis ch. 9–11, §12.4): the torque command is ignored.
    #[default]
    None,
    /// Ideal torque on the payload, no dynamics, no limit (§12.6, eq. 12.57).
    IdealTorque,
    /// Three reaction wheels on the payload body axes (§12.5.1, eq. 12.39–12.51).
    ReactionWheels,
}

/// Payload attitude actuator parameters (`[plant.attitude_actuator]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AttitudeActuatorParams {
    /// Actuator kind: `"none"`, `"ideal_torque"` or `"reaction_wheels"`. Default `"none"`.
    pub kind: AttitudeActuatorKind,
    /// [kg·m²] axial inertia I_w of each wheel (eq. 12.41, 12.54). Default 2.096, range (0, 100].
    pub wheel_inertia_kg_m2: f64,
    /// [N·m] largest motor torque τ_max of each wheel (eq. 12.50, 12.52). Default 0.4, range (0, 1000].
    pub wheel_max_torque_nm: f64,
    /// [N·m·s] largest wheel momentum h_max relative to the payload, |I_w·ω_w| (eq. 12.51, 12.53). Default 100, range (0, 1e5].
    pub wheel_max_momentum_nms: f64,
}

impl Default for AttitudeActuatorParams {
    fn default() -> Self {
        Self {
            kind: AttitudeActuatorKind::None,
            wheel_inertia_kg_m2: thesis::WHEEL_INERTIA_KG_M2,
            wheel_max_torque_nm: thesis::WHEEL_MAX_TORQUE_NM,
            wheel_max_momentum_nms: thesis::WHEEL_MAX_MOMENTUM_NMS,
        }
    }
}

impl AttitudeActuatorParams {
    /// [N·m·s] wheel momentum relative to the payload, J_w·ω_w = h_w − I_w·ω_B (eq. 12.36,
    /// 12.51), from the absolute axial momentum `h_abs` and the payload rate `omega_b`.
    #[must_use]
    pub fn relative_momentum_nms(&self, h_abs: &Vector3<f64>, omega_b: &Vector3<f64>) -> Vector3<f64> {
        h_abs - omega_b * self.wheel_inertia_kg_m2
    }

    /// [N·m] torque actually applied to the payload (payload body axes) for a demanded
    /// payload torque `demand`, over a step of `dt_s` starting at the wheels' absolute
    /// momentum `h_abs` and payload rate `omega_b` (reading 4). Zero for `None`; the
    /// demand itself for `IdealTorque`; the reaction −τ_w of the limited motor torques
    /// for `ReactionWheels`.
    #[must_use]
    pub fn applied_payload_torque_nm(
        &self,
        demand: &Vector3<f64>,
        h_abs: &Vector3<f64>,
        omega_b: &Vector3<f64>,
        dt_s: f64,
    ) -> Vector3<f64> {
        match self.kind {
            AttitudeActuatorKind::None => Vector3::zeros(),
            AttitudeActuatorKind::IdealTorque => *demand,
            AttitudeActuatorKind::ReactionWheels => {
                let t_max = self.wheel_max_torque_nm;
                let h_max = self.wheel_max_momentum_nms;
                let h_rel = self.relative_momentum_nms(h_abs, omega_b);
                Vector3::from_fn(|i, _| {
                    // Room to the momentum limits over this step (12.51), never negative.
                    let up = ((h_max - h_rel[i]) / dt_s).max(0.0);
                    let down = ((-h_max - h_rel[i]) / dt_s).min(0.0);
                    // Motor torque on the wheel (12.50), then its reaction on the payload.
                    let tau_w = (-demand[i]).clamp(-t_max, t_max).clamp(down, up);
                    -tau_w
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wheels() -> AttitudeActuatorParams {
        AttitudeActuatorParams {
            kind: AttitudeActuatorKind::ReactionWheels,
            ..AttitudeActuatorParams::default()
        }
    }

    #[test]
    fn wheel_reaction_opposes_the_motor_torque_and_saturates_at_tau_max() {
        let p = wheels();
        let z = Vector3::zeros();
        let t = p.applied_payload_torque_nm(&Vector3::new(0.1, -0.2, 3.0), &z, &z, 0.01);
        assert_eq!(t, Vector3::new(0.1, -0.2, 0.4));
    }

    #[test]
    fn wheel_at_its_momentum_limit_takes_no_torque_that_drives_it_further() {
        let p = wheels();
        let z = Vector3::zeros();
        // Relative momentum +100 on x: a payload torque −x needs τ_w,x > 0 (refused), +x is fine.
        let h = Vector3::new(100.0, -99.999, 0.0);
        let t = p.applied_payload_torque_nm(&Vector3::new(-0.3, 0.3, 0.0), &h, &z, 0.01);
        assert_eq!(t.x, 0.0);
        // y has 0.001 N·m·s of room: 0.1 N·m over 0.01 s, not the demanded 0.3.
        assert!((t.y - 0.1).abs() < 1e-9, "{}", t.y);
        let back = p.applied_payload_torque_nm(&Vector3::new(0.3, 0.0, 0.0), &h, &z, 0.01);
        assert_eq!(back.x, 0.3);
    }

    #[test]
    fn section_parses_from_toml_and_bad_limits_name_their_key() {
        let p: crate::PlantParams =
            toml::from_str("[attitude_actuator]\nkind = \"reaction_wheels\"\nwheel_max_torque_nm = 0.2\n").unwrap();
        assert_eq!(p.attitude_actuator.kind, AttitudeActuatorKind::ReactionWheels);
        assert_eq!(p.attitude_actuator.wheel_max_torque_nm, 0.2);
        assert_eq!(p.attitude_actuator.wheel_max_momentum_nms, 100.0);
        assert!(toml::from_str::<crate::PlantParams>("[attitude_actuator]\nkind = \"thrusters\"\n").is_err());
        assert!(toml::from_str::<crate::PlantParams>("[attitude_actuator]\ntau_max = 1\n").is_err());
        let mut bad = crate::PlantParams::default();
        bad.attitude_actuator.wheel_max_momentum_nms = 0.0;
        let e = bad.validate().unwrap_err();
        assert_eq!(e.key, "plant.attitude_actuator.wheel_max_momentum_nms");
        let mut bad = crate::PlantParams::default();
        bad.camera.position_from_joint_m = [0.1, 0.0, 0.0];
        assert_eq!(bad.validate().unwrap_err().key, "plant.camera.position_from_joint_m");
        assert!(crate::PlantParams::default().validate().is_ok());
    }

    #[test]
    fn none_ignores_and_ideal_passes_the_demand() {
        let z = Vector3::zeros();
        let d = Vector3::new(30.0, -20.0, 5.0);
        let none = AttitudeActuatorParams::default();
        assert_eq!(none.applied_payload_torque_nm(&d, &z, &z, 0.01), z);
        let ideal = AttitudeActuatorParams {
            kind: AttitudeActuatorKind::IdealTorque,
            ..AttitudeActuatorParams::default()
        };
        assert_eq!(ideal.applied_payload_torque_nm(&d, &z, &z, 0.01), d);
    }
}
