//! The 9-DOF canopy + payload model of thesis chapter 9 (after its ref. \[10\], Slegers &
//! Costello): two rigid bodies, canopy P and payload B, joined at the joint C.
//!
//! State: NED position of C, latitude/longitude of C, NED velocity of C over ground,
//! Euler angles and body rates of canopy and payload, motor and pulley states (ch. 11) and
//! the reaction-wheel momenta (ch. 12, attitude.rs). Each evaluation builds and solves
//! the 12×12 linear system of eq. 9.48 for [ω̇_B, ω̇_P, V̇_C, F_C].
//!
//! Readings of the printed equations (also in docs/model.md, model notes):
//! 1. 9.25–9.26 lack g: F_g = m·g·[−sθ, cθ·sφ, cθ·cφ].
//! 2. 9.27–9.28 and 9.30 (gravity and buoyancy moments S_r·F) are moments about C, but
//!    the rotational rows of 9.48 are written about each body's mass centre (the joint
//!    force enters them through S_rCB·T_B·F_C and S_rCP·T_P·F_C). Gravity acts at the mass
//!    centre and buoyancy at the volume centre (taken at the same point), so both have
//!    zero moment there; adding them would count the pendulum stiffness twice.
//! 3. Buoyancy (8.1, 9.29): the air enclosed in the ram-air canopy (m_e = 0.09·ρ·b·c²,
//!    §3.1.5) moves with the canopy (9.15) and weighs m_e·g; the canopy displaces the same
//!    volume of air, so its buoyancy is −m_e·g and the net vertical load of the canopy is
//!    its fabric weight. The payload box displaces W·D·H of air: buoyancy −ρ·W·D·H·g.
//!    (The thesis gives the canopy buoyancy but no weight to the enclosed air.)
//! 4. 9.32 as printed makes drag push: F_aB = −½·ρ·V_B·S_B·C_DB·[u_B, v_B, w_B].
//! 5. 9.33: the x_pa·C_Z term is the moment of the canopy force acting at the
//!    aerodynamic centre, a distance x_pa aft of P (with P ahead of C by R_P·sin|μ| ≈ x_pa,
//!    the AC then sits on the body z axis through C). Kept as printed.
//! 6. 9.50: the centripetal term is (M_P + M_F)·(Ω_P·Ω_P·r_CP) — the mass matrix times
//!    the acceleration of P — not Ω_P·(M_P + M_F)·Ω_P·r_CP (they differ because M_F is not
//!    isotropic). The apparent-mass coupling M_F·Ω_P·v − Ω_P·M_F·v uses the full
//!    air-relative velocity of P (9.34), v = T_P·(V_C − W) + Ω_P·r_CP, and the apparent
//!    mass is accelerated relative to the air: + M_F·T_P·Ẇ (zero in steady wind).
//! 7. 9.52: the gyroscopic term uses the same inertia as the left-hand side,
//!    −Ω_P·(I_P + I_F)·ω_P. The steady Munk moment −v×(M_F·v) is not added: the static
//!    coefficients C_m(α) of §5.1 already contain the steady potential-flow moment.
//! 8. Wind (not written into 9.34/9.36 by the thesis) enters the air-relative velocities
//!    of canopy and payload: v = T·(V_C − W) + Ω·r.
//! 9. 9.58 as printed reads r_pos = −z_c; the kinematic relation is ṙ_pos = −ż_C, and
//!    9.56–9.57 with V·cos γ·cos χ = V_N and V·cos γ·sin χ = V_E give λ̇ = V_N / r_pos,
//!    l̇ = V_E / (r_pos·cos λ).
//! 10. Payload attitude actuators (ch. 12, readings in attitude.rs): the control torque on
//!     the payload is added to B3 (12.57); with reaction wheels B3 also carries the
//!     gyroscopic coupling −ω_B × h_w (12.47) and the wheels' axial momentum obeys
//!     ḣ_w = τ_w (12.38, 12.40). Nothing is added when `attitude_actuator.kind = "none"`.
//!
//! The readings are applied in [`Model::evaluate`], in this file. The state, inputs and diagnostics
//! are in `state.rs`, the rotations and Euler-angle rates in `rotation.rs`, the system 9.48
//! and its solution in `system.rs`; all re-exported here.

use nalgebra::{Matrix3, SVector, Vector3};

use crate::attitude::AttitudeActuatorKind;
use crate::environment::density_kg_m3;
use crate::params::PlantParams;

mod rotation;
mod state;
mod system;
#[cfg(test)]
mod tests;

pub use rotation::{euler_rates, rotation_g_to_body, skew, EulerTrig};
pub use state::{Diagnostics, EvalInputs, ModelError, State, STATE_LEN};
pub use system::{solve_dense, PayloadBlock, System948};

/// Geometry and mass properties derived once from the parameters (thesis §9.2, Table 9.1).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    params: PlantParams,
    /// \[m\] r_CP, from C to the canopy mass centre P, canopy body frame (eq. 9.1).
    pub r_cp_m: Vector3<f64>,
    /// \[m\] r_CB, from C to the payload mass centre B, payload body frame (eq. 9.2).
    pub r_cb_m: Vector3<f64>,
    s_rcp: Matrix3<f64>,
    s_rcb: Matrix3<f64>,
    /// \[m\] aerodynamic-centre offset aft of P, x_pa (eq. 9.68).
    pub x_pa_m: f64,
    /// \[kg\] canopy fabric mass m_P = σ·S.
    pub canopy_mass_kg: f64,
    /// \[m³\] enclosed canopy volume V_e, with m_e = ρ·V_e = 0.09·ρ·b·c² (§3.1.5).
    pub enclosed_volume_m3: f64,
    /// \[m³\] payload volume W·D·H.
    pub payload_volume_m3: f64,
    /// [kg·m²] payload inertia I_B (eq. 9.12).
    pub payload_inertia: Matrix3<f64>,
    /// \[m²\] canopy inertia per unit canopy mass in the canopy body frame (Table 9.1).
    canopy_inertia_per_kg: Matrix3<f64>,
    /// \[m³\] apparent masses A, B, C per unit density (eq. 9.18–9.20).
    apparent_mass_per_rho: Vector3<f64>,
    /// [m⁵] apparent inertias I_A, I_B, I_C per unit density (eq. 9.21–9.23).
    apparent_inertia_per_rho: Vector3<f64>,
    /// The payload's constant block of 9.48 (`None`: singular payload inertia, which
    /// validated parameters exclude; the evaluation then reports a singular system).
    payload_block: Option<PayloadBlock>,
}

/// What one evaluation of the model computes: the state derivative, the diagnostics, and
/// the two attitude matrices (G → canopy, G → payload), which the actuation reuses.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation {
    /// The state derivative.
    pub dx: SVector<f64, STATE_LEN>,
    /// Diagnostics of the evaluation.
    pub diagnostics: Diagnostics,
    /// T_P (G → canopy).
    pub t_p: Matrix3<f64>,
    /// T_B (G → payload).
    pub t_b: Matrix3<f64>,
}

impl Model {
    /// Derive the mass properties from validated parameters.
    #[must_use]
    pub fn new(params: &PlantParams) -> Self {
        let g = &params.geometry;
        let (b, c, t, a) = (g.span_m, g.chord_m, g.thickness_m, g.arc_height_m);
        let mu = g.rigging_angle_deg.to_radians();
        // Eq. 9.65–9.68.
        let epsilon = b / (2.0 * g.line_length_m);
        let r_p = g.line_length_m * epsilon.cos();
        let r_b = r_p / g.payload_distance_ratio;
        let r_cp_m = Vector3::new(-r_p * mu.sin(), 0.0, -r_p * mu.cos());
        let r_cb_m = Vector3::new(0.0, 0.0, r_b);
        let x_pa_m = g.aero_centre_chord_fraction * c;

        // Payload box inertia, eq. 9.12 (D along x, W along y, H along z).
        let [w, d, h] = g.payload_box_m;
        let m_b = g.payload_mass_kg;
        let payload_inertia = Matrix3::from_diagonal(&Vector3::new(
            m_b / 12.0 * (w * w + h * h),
            m_b / 12.0 * (d * d + h * h),
            m_b / 12.0 * (d * d + w * w),
        ));

        // Canopy inertia (eq. 9.13, Table 9.1): a plate of thickness t, chord c and
        // projected span b_p = 2·R·sin ε (the anhedral arc seen from the front), about its
        // own principal axes, then turned by the rigging angle μ (§3.1.5, eq. 3.39). The
        // mass is the fabric plus the enclosed air, so I_P follows the density; at 40 km
        // this gives Table 9.1's I_xx, I_yy, I_zz, I_xz within 1.5 %.
        let b_p = 2.0 * g.line_length_m * epsilon.sin();
        let jxx0 = (b_p * b_p + t * t) / 12.0;
        let jyy0 = (c * c + t * t) / 12.0;
        let jzz0 = (b_p * b_p + c * c) / 12.0;
        let (sm, cm) = mu.sin_cos();
        let jxx = cm * cm * jxx0 + sm * sm * jzz0;
        let jzz = sm * sm * jxx0 + cm * cm * jzz0;
        let jxz = -sm * cm * (jzz0 - jxx0);
        let canopy_inertia_per_kg = Matrix3::new(jxx, 0.0, jxz, 0.0, jyy0, 0.0, jxz, 0.0, jzz);

        // Apparent mass and inertia, eq. 9.18–9.23 (Lissaman & Brown), per unit density.
        let ar = b / c;
        let a_s = a / b;
        let t_s = t / c;
        let a2 = a_s * a_s;
        let t2 = t_s * t_s;
        let apparent_mass_per_rho = Vector3::new(
            0.666 * (1.0 + 8.0 / 3.0 * a2) * t * t * b,
            0.267 * (1.0 + 2.0 * a2 / t2 * ar * ar * (1.0 - t2)) * t * t * c,
            0.785 * (1.0 + 2.0 * a2 * (1.0 - t2)).sqrt() * ar / (1.0 + ar) * c * c * b,
        );
        let apparent_inertia_per_rho = Vector3::new(
            0.055 * ar / (1.0 + ar) * c * c * b.powi(3),
            0.0308 * ar / (1.0 + ar) * (1.0 + core::f64::consts::PI / 6.0 * (1.0 + ar) * ar * a2 * t2) * c.powi(4) * b,
            0.0555 * (1.0 + 8.0 * a2) * t * t * b.powi(3),
        );

        let s_rcb = skew(&r_cb_m);
        Self {
            params: params.clone(),
            r_cp_m,
            r_cb_m,
            s_rcp: skew(&r_cp_m),
            s_rcb,
            payload_block: PayloadBlock::new(m_b, &payload_inertia, &s_rcb),
            x_pa_m,
            canopy_mass_kg: g.canopy_fabric_mass_kg(),
            enclosed_volume_m3: 0.09 * b * c * c,
            payload_volume_m3: w * d * h,
            payload_inertia,
            canopy_inertia_per_kg,
            apparent_mass_per_rho,
            apparent_inertia_per_rho,
        }
    }

    /// Parameters the model was built from.
    #[must_use]
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// \[kg\] mass moving with the canopy at density ρ: fabric plus enclosed air (eq. 9.15).
    #[must_use]
    pub fn canopy_moving_mass_kg(&self, rho: f64) -> f64 {
        self.canopy_mass_kg + rho * self.enclosed_volume_m3
    }

    /// [kg·m²] canopy inertia I_P at density ρ (eq. 9.13).
    #[must_use]
    pub fn canopy_inertia(&self, rho: f64) -> Matrix3<f64> {
        self.canopy_inertia_per_kg * self.canopy_moving_mass_kg(rho)
    }

    /// \[kg\] apparent-mass matrix M_F at density ρ (eq. 9.16, 9.18–9.20).
    #[must_use]
    pub fn apparent_mass(&self, rho: f64) -> Matrix3<f64> {
        Matrix3::from_diagonal(&(self.apparent_mass_per_rho * rho))
    }

    /// [kg·m²] apparent-inertia matrix I_F at density ρ (eq. 9.17, 9.21–9.23).
    #[must_use]
    pub fn apparent_inertia(&self, rho: f64) -> Matrix3<f64> {
        Matrix3::from_diagonal(&(self.apparent_inertia_per_rho * rho))
    }

    /// State derivative (eq. 9.48, 9.53–9.57) and diagnostics.
    pub fn derivatives(&self, x: &State, u: &EvalInputs) -> Result<(SVector<f64, STATE_LEN>, Diagnostics), ModelError> {
        self.evaluate(x, u).map(|e| (e.dx, e.diagnostics))
    }

    /// [`Model::derivatives`] together with the attitude matrices it used.
    pub fn evaluate(&self, x: &State, u: &EvalInputs) -> Result<Evaluation, ModelError> {
        let p = &self.params;
        let geo = &p.geometry;
        let aero = &p.aero;
        let env = &p.environment;
        let g = env.gravity_mps2;

        let h = x.altitude_m();
        let rho = density_kg_m3(env, h);
        let trig_p = EulerTrig::new(&x.euler_canopy_rad);
        let trig_b = EulerTrig::new(&x.euler_payload_rad);
        let t_p = trig_p.rotation_g_to_body();
        let t_b = trig_b.rotation_g_to_body();
        let w_p = x.omega_canopy_body_radps;
        let w_b = x.omega_payload_body_radps;
        let om_p = skew(&w_p);
        let om_b = skew(&w_b);

        // Masses and inertias at the local density.
        let m_b = geo.payload_mass_kg;
        let m_p = self.canopy_moving_mass_kg(rho);
        let m_f = self.apparent_mass(rho);
        let mass_p = Matrix3::from_diagonal_element(m_p) + m_f; // M_P + M_F
        let inertia_p = self.canopy_inertia(rho) + self.apparent_inertia(rho); // I_P + I_F
        let inertia_b = self.payload_inertia;

        // Air-relative velocities, eq. 9.34–9.37 (with the wind, reading 8).
        let v_rel_ned = x.velocity_ned_mps - u.wind_ned_mps;
        let v_p = t_p * v_rel_ned + om_p * self.r_cp_m;
        let v_b = t_b * v_rel_ned + om_b * self.r_cb_m;
        let speed_p = v_p.norm();
        let speed_b = v_b.norm();

        // Angles, eq. 9.46–9.47.
        let alpha = v_p.z.atan2(v_p.x);
        let beta = if speed_p > 0.0 {
            (v_p.y / speed_p).clamp(-1.0, 1.0).asin()
        } else {
            0.0
        };

        // Canopy aerodynamics, eq. 9.31, 9.33, 9.38–9.45.
        let q_s = 0.5 * rho * speed_p * speed_p * geo.canopy_area_m2;
        let (b, c) = (geo.span_m, geo.chord_m);
        let (f_ap, m_ap) = if speed_p > 1e-9 {
            let cd = aero.cd0 + aero.cd_alpha2 * alpha * alpha + aero.cd_delta_s * u.delta_s_m;
            let cy = aero.cy_beta * beta;
            let cl = aero.cl0 + aero.cl_alpha * alpha + aero.cl_delta_s * u.delta_s_m;
            let cx = (-cd * v_p.x + cl * v_p.z) / speed_p;
            let cz = (-cd * v_p.z - cl * v_p.x) / speed_p;
            let hb = b / (2.0 * speed_p);
            let hc = c / (2.0 * speed_p);
            let c_roll = aero.cl_roll_beta * beta
                + hb * aero.cl_roll_p * w_p.x
                + hb * aero.cl_roll_r * w_p.z
                + aero.cl_roll_delta_a * u.delta_a_m;
            let c_pitch = aero.cm0 + aero.cm_alpha * alpha + hc * aero.cm_q * w_p.y;
            let c_yaw =
                aero.cn_beta * beta + hb * aero.cn_p * w_p.x + hb * aero.cn_r * w_p.z + aero.cn_delta_a * u.delta_a_m;
            (
                Vector3::new(cx, cy, cz) * q_s,
                Vector3::new(b * c_roll, c * c_pitch + self.x_pa_m * cz, b * c_yaw) * q_s,
            )
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };

        // Payload drag, eq. 9.32 (reading 4: opposes the air-relative velocity).
        let f_ab = -0.5 * rho * speed_b * geo.payload_reference_area_m2 * geo.payload_drag_coefficient * v_b;

        // Gravity and buoyancy, eq. 9.25–9.26, 9.29 (readings 1–3), in each body frame.
        let down_p = t_p.column(2).into_owned(); // G's down axis in canopy body components
        let down_b = t_b.column(2).into_owned();
        let (buoy_p, buoy_b) = if env.buoyancy {
            (rho * self.enclosed_volume_m3 * g, rho * self.payload_volume_m3 * g)
        } else {
            (0.0, 0.0)
        };
        let f_gp = down_p * (m_p * g);
        let f_bp = -down_p * buoy_p;
        let f_gb = down_b * (m_b * g);
        let f_bb = -down_b * buoy_b;

        // Right-hand sides, eq. 9.49–9.52 (readings 2, 6, 7).
        let b1 = f_ab + f_gb + f_bb - m_b * (om_b * (om_b * self.r_cb_m));
        let b2 = f_ap + f_gp + f_bp - mass_p * (om_p * (om_p * self.r_cp_m)) + m_f * (om_p * v_p) - om_p * (m_f * v_p)
            + m_f * (t_p * u.wind_rate_ned_mps2);
        let mut b3 = -om_b * (inertia_b * w_b);
        if env.payload_gravity_moment {
            b3 += self.s_rcb * f_gb; // 9.51 / 12.57: B3 = M_gB − Ω_B·I_B·ω_B, M_gB = S_rCB·F_gB (9.28)
        }
        let h_w = x.wheel_momentum_body_nms;
        match p.attitude_actuator.kind {
            AttitudeActuatorKind::None => {}
            // 12.57: B3 = M_gB − Ω_B·I_B·ω_B + M_c.
            AttitudeActuatorKind::IdealTorque => b3 += u.payload_control_torque_body_nm,
            // 12.47 − 12.49: B3 = M_gB − Ω_B·I_B·ω_B − ω_B × h_w − τ_w (attitude.rs reading 3).
            AttitudeActuatorKind::ReactionWheels => b3 += u.payload_control_torque_body_nm - w_b.cross(&h_w),
        }
        let b4 = m_ap - om_p * (inertia_p * w_p);

        // The 12×12 system, eq. 9.48; unknowns [ω̇_B, ω̇_P, V̇_C, F_C].
        let system = System948 {
            m_b,
            mass_p,
            inertia_b,
            inertia_p,
            s_rcb: self.s_rcb,
            s_rcp: self.s_rcp,
            t_b,
            t_p,
            rhs: [b1, b2, b3, b4],
        };
        let payload_block = self.payload_block.as_ref().ok_or(ModelError::SingularSystem)?;
        let [dw_b, dw_p, dv_c, f_c] = system.solve_with(payload_block).ok_or(ModelError::SingularSystem)?;

        // Kinematics, eq. 9.53–9.57 (reading 9).
        let r_pos = env.planet_radius_m + h;
        let v = x.velocity_ned_mps;
        let mut dx = SVector::<f64, STATE_LEN>::zeros();
        dx.fixed_rows_mut::<3>(0).copy_from(&v);
        dx[3] = v.x / r_pos;
        dx[4] = v.y / (r_pos * x.latitude_rad.cos());
        dx.fixed_rows_mut::<3>(5).copy_from(&dv_c);
        dx.fixed_rows_mut::<3>(8).copy_from(&trig_p.euler_rates(&w_p));
        dx.fixed_rows_mut::<3>(11).copy_from(&trig_b.euler_rates(&w_b));
        dx.fixed_rows_mut::<3>(14).copy_from(&dw_p);
        dx.fixed_rows_mut::<3>(17).copy_from(&dw_b);
        if p.attitude_actuator.kind == AttitudeActuatorKind::ReactionWheels {
            // 12.38 / 12.40: ḣ_w = τ_w, the motor torque, whose reaction is the control torque.
            dx.fixed_rows_mut::<3>(26)
                .copy_from(&(-u.payload_control_torque_body_nm));
        }

        let diag = Diagnostics {
            density_kg_m3: rho,
            airspeed_canopy_mps: speed_p,
            airspeed_payload_mps: speed_b,
            alpha_rad: alpha,
            beta_rad: beta,
            air_velocity_canopy_ned_mps: t_p.transpose() * v_p,
            joint_force_ned_n: f_c,
            acceleration_ned_mps2: dv_c,
            delta_a_effective_m: u.delta_a_m,
            ..Diagnostics::default()
        };
        Ok(Evaluation {
            dx,
            diagnostics: diag,
            t_p,
            t_b,
        })
    }
}
