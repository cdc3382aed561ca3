//! The 9-DOF canopy + payload model of thesis chapter 9 (after its ref. \[10\], Slegers &
//! Costello): two rigid bodies, canopy P and payload B, joined at the joint C.
//!
//! State: NED position of C, latitude/longitude of C, NED velocity of C over ground,
//! Euler angles and body rates of canopy and payload, motor and pulley states (ch. 11) and
//! the reaction-wheel momenta (ch. 12, attitude.rs). Each evaluation builds and solves
//! the 12×12 linear system of eq. 9.48 for [ω̇_B, ω̇_P, V̇_C, F_C].
//!
//! Readings of the printed equations (also in the README's model notes):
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

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::attitude::AttitudeActuatorKind;
use crate::environment::density_kg_m3;
use crate::params::PlantParams;

/// Length of the integrated state vector.
pub const STATE_LEN: usize = 29;

/// Integrated state, f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// \[m\] NED position of joint C (flat-planet frame G of §2.2; down = −altitude).
    pub position_ned_m: Vector3<f64>,
    /// \[rad\] latitude λ of C.
    pub latitude_rad: f64,
    /// \[rad\] longitude l of C.
    pub longitude_rad: f64,
    /// [m/s] NED velocity of C over ground, V_C (eq. 9.11, inertial components).
    pub velocity_ned_mps: Vector3<f64>,
    /// \[rad\] canopy Euler angles [φ_P, θ_P, ψ_P].
    pub euler_canopy_rad: Vector3<f64>,
    /// \[rad\] payload Euler angles [φ_B, θ_B, ψ_B].
    pub euler_payload_rad: Vector3<f64>,
    /// [rad/s] canopy body rates ω_P = [p_P, q_P, r_P] (eq. 9.7).
    pub omega_canopy_body_radps: Vector3<f64>,
    /// [rad/s] payload body rates ω_B = [p_B, q_B, r_B] (eq. 9.8).
    pub omega_payload_body_radps: Vector3<f64>,
    /// \[A\] armature current of the left and right motor (11.21); zero with ideal actuators.
    pub motor_current_a: [f64; 2],
    /// [rad/s] left and right pulley rate.
    pub pulley_rate_radps: [f64; 2],
    /// \[rad\] left and right pulley angle, 0 at rigging, positive reels in (11.23).
    pub pulley_angle_rad: [f64; 2],
    /// [N·m·s] absolute axial angular momentum of the three reaction wheels, payload body
    /// axes x, y, z, h_w = I_w·(ω_w + ω_B) (12.36; attitude.rs reading 2); zero without wheels.
    pub wheel_momentum_body_nms: Vector3<f64>,
}

impl State {
    /// Pack into a vector for the integrator.
    #[must_use]
    pub fn to_vector(&self) -> SVector<f64, STATE_LEN> {
        let mut v = SVector::<f64, STATE_LEN>::zeros();
        v.fixed_rows_mut::<3>(0).copy_from(&self.position_ned_m);
        v[3] = self.latitude_rad;
        v[4] = self.longitude_rad;
        v.fixed_rows_mut::<3>(5).copy_from(&self.velocity_ned_mps);
        v.fixed_rows_mut::<3>(8).copy_from(&self.euler_canopy_rad);
        v.fixed_rows_mut::<3>(11).copy_from(&self.euler_payload_rad);
        v.fixed_rows_mut::<3>(14).copy_from(&self.omega_canopy_body_radps);
        v.fixed_rows_mut::<3>(17).copy_from(&self.omega_payload_body_radps);
        for i in 0..2 {
            v[20 + i] = self.motor_current_a[i];
            v[22 + i] = self.pulley_rate_radps[i];
            v[24 + i] = self.pulley_angle_rad[i];
        }
        v.fixed_rows_mut::<3>(26).copy_from(&self.wheel_momentum_body_nms);
        v
    }

    /// Unpack from the integrator's vector.
    #[must_use]
    pub fn from_vector(v: &SVector<f64, STATE_LEN>) -> Self {
        Self {
            position_ned_m: v.fixed_rows::<3>(0).into_owned(),
            latitude_rad: v[3],
            longitude_rad: v[4],
            velocity_ned_mps: v.fixed_rows::<3>(5).into_owned(),
            euler_canopy_rad: v.fixed_rows::<3>(8).into_owned(),
            euler_payload_rad: v.fixed_rows::<3>(11).into_owned(),
            omega_canopy_body_radps: v.fixed_rows::<3>(14).into_owned(),
            omega_payload_body_radps: v.fixed_rows::<3>(17).into_owned(),
            motor_current_a: [v[20], v[21]],
            pulley_rate_radps: [v[22], v[23]],
            pulley_angle_rad: [v[24], v[25]],
            wheel_momentum_body_nms: v.fixed_rows::<3>(26).into_owned(),
        }
    }

    /// \[m\] altitude of C above the surface.
    #[must_use]
    pub fn altitude_m(&self) -> f64 {
        -self.position_ned_m.z
    }
}

/// Inputs that are held over one derivative evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EvalInputs {
    /// \[m\] asymmetric deflection δa applied to the aerodynamics.
    pub delta_a_m: f64,
    /// \[m\] symmetric deflection δs.
    pub delta_s_m: f64,
    /// [m/s] wind (NED) at the vehicle.
    pub wind_ned_mps: Vector3<f64>,
    /// [m/s²] rate of change of the wind seen by the vehicle (NED).
    pub wind_rate_ned_mps2: Vector3<f64>,
    /// [N·m] control torque applied to the payload, payload body axes: M_c (12.57) for the
    /// ideal torque, the motors' reaction −τ_w for reaction wheels (attitude.rs). Ignored
    /// when `attitude_actuator.kind = "none"`.
    pub payload_control_torque_body_nm: Vector3<f64>,
}

/// Quantities computed during an evaluation that are worth reporting.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Diagnostics {
    /// [kg/m³] local density.
    pub density_kg_m3: f64,
    /// [m/s] canopy airspeed V_P (9.35).
    pub airspeed_canopy_mps: f64,
    /// [m/s] payload airspeed V_B (9.37).
    pub airspeed_payload_mps: f64,
    /// \[rad\] canopy angle of attack α (9.46).
    pub alpha_rad: f64,
    /// \[rad\] canopy sideslip β (9.47).
    pub beta_rad: f64,
    /// [m/s] air-relative velocity of P in NED.
    pub air_velocity_canopy_ned_mps: Vector3<f64>,
    /// \[N\] joint force F_C (NED, acting on the canopy; the payload feels −F_C).
    pub joint_force_ned_n: Vector3<f64>,
    /// [m/s²] acceleration of C (NED).
    pub acceleration_ned_mps2: Vector3<f64>,
    /// \[m\] asymmetric deflection that reached the aerodynamics.
    pub delta_a_effective_m: f64,
    /// \[N\] left and right line tension (11.13; zero with ideal actuators).
    pub line_tension_n: [f64; 2],
    /// \[W\] left and right line power f·δ̇ (11.16 with the exact line speed).
    pub line_power_w: [f64; 2],
    /// \[V\] left and right supply voltage applied.
    pub supply_voltage_v: [f64; 2],
}

/// Why an evaluation failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelError {
    /// The 12×12 system of eq. 9.48 is singular.
    SingularSystem,
}

/// Skew-symmetric matrix S(r) with S(r)·x = r × x (eq. 9.3, 9.4, 9.9, 9.10).
#[must_use]
pub fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// Sines and cosines of a set of Euler angles [φ, θ, ψ], computed once and shared by the
/// rotation matrix and the Euler-angle rates of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerTrig {
    sf: f64,
    cf: f64,
    st: f64,
    ct: f64,
    sp: f64,
    cp: f64,
}

impl EulerTrig {
    /// The sines and cosines of `euler` = [φ, θ, ψ] \[rad\].
    #[must_use]
    pub fn new(euler: &Vector3<f64>) -> Self {
        let (sf, cf) = euler.x.sin_cos();
        let (st, ct) = euler.y.sin_cos();
        let (sp, cp) = euler.z.sin_cos();
        Self { sf, cf, st, ct, sp, cp }
    }

    /// T(φ, θ, ψ), G → body (eq. 9.24); see [`rotation_g_to_body`].
    #[must_use]
    pub fn rotation_g_to_body(&self) -> Matrix3<f64> {
        let Self { sf, cf, st, ct, sp, cp } = *self;
        Matrix3::new(
            cp * ct,
            sp * ct,
            -st,
            cp * st * sf - sp * cf,
            sp * st * sf + cp * cf,
            ct * sf,
            cp * st * cf + sp * sf,
            sp * st * cf - cp * sf,
            ct * cf,
        )
    }

    /// Euler-angle rates from body rates `omega` [rad/s] (eq. 9.54 / 9.55); see [`euler_rates`].
    #[must_use]
    pub fn euler_rates(&self, omega: &Vector3<f64>) -> Vector3<f64> {
        let Self { sf, cf, st, ct, .. } = *self;
        let (p, q, r) = (omega.x, omega.y, omega.z);
        let qr = q * sf + r * cf;
        Vector3::new(p + qr * st / ct, q * cf - r * sf, qr / ct)
    }
}

/// Rotation matrix T(φ, θ, ψ) from the geographical frame G to a body frame (eq. 9.24 /
/// 2.3): 3-2-1 sequence, passive (maps G components to body components).
#[must_use]
pub fn rotation_g_to_body(euler: &Vector3<f64>) -> Matrix3<f64> {
    EulerTrig::new(euler).rotation_g_to_body()
}

/// Euler-angle rates from body rates (eq. 9.54 / 9.55).
#[must_use]
pub fn euler_rates(euler: &Vector3<f64>, omega: &Vector3<f64>) -> Vector3<f64> {
    EulerTrig::new(euler).euler_rates(omega)
}

/// Solve A·x = b for a dense N×N system by Gaussian elimination with partial (row)
/// pivoting, on the stack. `None` when a pivot vanishes (singular to working precision).
/// Written out for the fixed size because the generic LU spends more time in its
/// bookkeeping than in the 12×12 arithmetic.
#[must_use]
#[allow(clippy::needless_range_loop)] // index form mirrors the textbook algorithm
pub fn solve_dense<const N: usize>(a: &SMatrix<f64, N, N>, b: &SVector<f64, N>) -> Option<SVector<f64, N>> {
    // Row-major working copy: m[r][c], with the right-hand side in x.
    let mut m = [[0.0f64; N]; N];
    let mut x = [0.0f64; N];
    for r in 0..N {
        for c in 0..N {
            m[r][c] = a[(r, c)];
        }
        x[r] = b[r];
    }
    let scale = a.amax().max(f64::MIN_POSITIVE);
    for k in 0..N {
        let mut piv = k;
        let mut best = m[k][k].abs();
        for r in (k + 1)..N {
            let v = m[r][k].abs();
            if v > best {
                best = v;
                piv = r;
            }
        }
        if best <= scale * 1e-14 {
            return None;
        }
        if piv != k {
            m.swap(piv, k);
            x.swap(piv, k);
        }
        let inv = 1.0 / m[k][k];
        let row_k = m[k];
        for r in (k + 1)..N {
            let f = m[r][k] * inv;
            if f != 0.0 {
                for c in (k + 1)..N {
                    m[r][c] -= f * row_k[c];
                }
                x[r] -= f * x[k];
            }
        }
    }
    for k in (0..N).rev() {
        let mut acc = x[k];
        for c in (k + 1)..N {
            acc -= m[k][c] * x[c];
        }
        x[k] = acc / m[k][k];
    }
    Some(SVector::<f64, N>::from_column_slice(&x))
}

/// The blocks of eq. 9.48:
///
/// ```text
/// ┌ −m_B·S_rCB        0             m_B·T_B       T_B        ┐ ┌ ω̇_B ┐   ┌ B1 ┐
/// │  0            −(M_P+M_F)·S_rCP  (M_P+M_F)·T_P  −T_P       │ │ ω̇_P │ = │ B2 │
/// │  I_B              0             0             −S_rCB·T_B │ │ V̇_C │   │ B3 │
/// └  0              I_P+I_F         0              S_rCP·T_P ┘ └ F_C ┘   └ B4 ┘
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct System948 {
    /// \[kg\] payload mass m_B.
    pub m_b: f64,
    /// \[kg\] canopy mass matrix M_P + M_F.
    pub mass_p: Matrix3<f64>,
    /// [kg·m²] payload inertia I_B.
    pub inertia_b: Matrix3<f64>,
    /// [kg·m²] canopy inertia I_P + I_F.
    pub inertia_p: Matrix3<f64>,
    /// S(r_CB).
    pub s_rcb: Matrix3<f64>,
    /// S(r_CP).
    pub s_rcp: Matrix3<f64>,
    /// T_B (G → payload).
    pub t_b: Matrix3<f64>,
    /// T_P (G → canopy).
    pub t_p: Matrix3<f64>,
    /// [B1, B2, B3, B4].
    pub rhs: [Vector3<f64>; 4],
}

impl System948 {
    /// The assembled 12×12 matrix and right-hand side.
    #[must_use]
    pub fn dense(&self) -> (SMatrix<f64, 12, 12>, SVector<f64, 12>) {
        let mut a = SMatrix::<f64, 12, 12>::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-self.m_b * self.s_rcb));
        a.fixed_view_mut::<3, 3>(0, 6).copy_from(&(self.m_b * self.t_b));
        a.fixed_view_mut::<3, 3>(0, 9).copy_from(&self.t_b);
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-self.mass_p * self.s_rcp));
        a.fixed_view_mut::<3, 3>(3, 6).copy_from(&(self.mass_p * self.t_p));
        a.fixed_view_mut::<3, 3>(3, 9).copy_from(&(-self.t_p));
        a.fixed_view_mut::<3, 3>(6, 0).copy_from(&self.inertia_b);
        a.fixed_view_mut::<3, 3>(6, 9).copy_from(&(-self.s_rcb * self.t_b));
        a.fixed_view_mut::<3, 3>(9, 3).copy_from(&self.inertia_p);
        a.fixed_view_mut::<3, 3>(9, 9).copy_from(&(self.s_rcp * self.t_p));
        let mut rhs = SVector::<f64, 12>::zeros();
        for (i, b) in self.rhs.iter().enumerate() {
            rhs.fixed_rows_mut::<3>(3 * i).copy_from(b);
        }
        (a, rhs)
    }

    /// Solve the 12×12 system exactly by block elimination of its zero blocks: rows 3–4
    /// give ω̇_B and ω̇_P in terms of F_C, row 1 then gives V̇_C, and row 2 leaves a 3×3
    /// system for F_C. Same solution as dense elimination of [`System948::dense`]
    /// (checked by a test to 1e-10), a fraction of the work. `None` if singular.
    #[must_use]
    pub fn solve(&self) -> Option<[Vector3<f64>; 4]> {
        self.solve_with(&PayloadBlock::new(self.m_b, &self.inertia_b, &self.s_rcb)?)
    }

    /// [`System948::solve`] with the payload's constant block (`m_B`, `I_B`, `S_rCB` are fixed
    /// for a vehicle) computed once beforehand; the same arithmetic, so the same bits.
    #[must_use]
    pub fn solve_with(&self, payload: &PayloadBlock) -> Option<[Vector3<f64>; 4]> {
        let [b1, b2, b3, b4] = self.rhs;
        let inv_ib = payload.inv_inertia_b;
        let inv_ip = self.inertia_p.try_inverse()?;
        let id = Matrix3::identity();
        // Row 3: ω̇_B = I_B⁻¹·(B3 + S_rCB·T_B·F).  Row 4: ω̇_P = I_P⁻¹·(B4 − S_rCP·T_P·F).
        // Row 1: m_B·T_B·V̇ = c1 − (1 − m_B·S_rCB·I_B⁻¹·S_rCB)·T_B·F.
        let c1 = b1 + self.m_b * (self.s_rcb * (inv_ib * b3));
        let k_b = payload.lever_b * self.t_b;
        // Row 2: M·T_P·V̇ + (M·S_rCP·I_P⁻¹·S_rCP − 1)·T_P·F = c2.
        let c2 = b2 + self.mass_p * (self.s_rcp * (inv_ip * b4));
        let l_p = (self.mass_p * (self.s_rcp * inv_ip * self.s_rcp) - id) * self.t_p;
        let g = self.mass_p * self.t_p * self.t_b.transpose() / self.m_b; // M·T_P·T_Bᵀ/m_B
        let f_c = (l_p - g * k_b).try_inverse()? * (c2 - g * c1);
        let dv_c = self.t_b.transpose() * (c1 - k_b * f_c) / self.m_b;
        let dw_b = inv_ib * (b3 + self.s_rcb * (self.t_b * f_c));
        let dw_p = inv_ip * (b4 - self.s_rcp * (self.t_p * f_c));
        let out = [dw_b, dw_p, dv_c, f_c];
        out.iter().all(|v| v.iter().all(|x| x.is_finite())).then_some(out)
    }
}

/// The payload rows of eq. 9.48 that do not change during a flight: I_B⁻¹ and
/// 1 − m_B·S_rCB·I_B⁻¹·S_rCB (see [`System948::solve`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadBlock {
    inv_inertia_b: Matrix3<f64>,
    lever_b: Matrix3<f64>,
}

impl PayloadBlock {
    /// From the payload mass `m_b` \[kg\], inertia `inertia_b` [kg·m²] and S(r_CB). `None` if
    /// the inertia is singular.
    #[must_use]
    pub fn new(m_b: f64, inertia_b: &Matrix3<f64>, s_rcb: &Matrix3<f64>) -> Option<Self> {
        let inv_inertia_b = inertia_b.try_inverse()?;
        let lever_b = Matrix3::identity() - m_b * (s_rcb * inv_inertia_b * s_rcb);
        Some(Self { inv_inertia_b, lever_b })
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use interfaces::thesis;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    #[test]
    fn dense_solver_matches_nalgebra_lu_and_rejects_singular() {
        let mut a = SMatrix::<f64, 12, 12>::zeros();
        for r in 0..12 {
            for c in 0..12 {
                a[(r, c)] = ((r * 7 + c * 3) % 11) as f64 - 5.0 + if r == c { 0.5 } else { 0.0 };
            }
        }
        let b = SVector::<f64, 12>::from_fn(|i, _| i as f64 - 3.0);
        let ours = solve_dense(&a, &b).unwrap();
        let reference = a.lu().solve(&b).unwrap();
        assert!((ours - reference).norm() < 1e-9 * reference.norm());
        assert!((a * ours - b).norm() < 1e-9);
        let mut singular = a;
        let row = singular.row(2).into_owned();
        singular.set_row(5, &row);
        assert!(solve_dense(&singular, &b).is_none());
    }

    #[test]
    fn block_solution_of_9_48_equals_the_dense_solution() {
        let model = Model::new(&PlantParams::default());
        let rho = 2.0;
        for k in 0..50 {
            let f = k as f64;
            let e_p = Vector3::new(0.3 * (f * 0.7).sin(), 0.4 * (f * 1.3).cos(), f * 0.5);
            let e_b = Vector3::new(-0.2 * (f * 0.9).cos(), 0.3 * (f * 0.4).sin(), f * 0.5 + 0.1);
            let system = System948 {
                m_b: 200.0,
                mass_p: Matrix3::from_diagonal_element(model.canopy_moving_mass_kg(rho)) + model.apparent_mass(rho),
                inertia_b: model.payload_inertia,
                inertia_p: model.canopy_inertia(rho) + model.apparent_inertia(rho),
                s_rcb: skew(&model.r_cb_m),
                s_rcp: skew(&model.r_cp_m),
                t_b: rotation_g_to_body(&e_b),
                t_p: rotation_g_to_body(&e_p),
                rhs: [
                    Vector3::new(f.sin(), 2.0, 270.0 + f),
                    Vector3::new(-3.0, f.cos(), -260.0),
                    Vector3::new(0.5, -0.2 * f, 0.1),
                    Vector3::new(10.0 * f.sin(), 40.0, -5.0),
                ],
            };
            let blocks = system.solve().unwrap();
            let (a, rhs) = system.dense();
            let dense = solve_dense(&a, &rhs).unwrap();
            for (i, v) in blocks.iter().enumerate() {
                let d = dense.fixed_rows::<3>(3 * i).into_owned();
                assert!(
                    (v - d).norm() <= 1e-10 * (1.0 + d.norm()),
                    "block {i}, case {k}: {v} vs {d}"
                );
            }
        }
    }

    #[test]
    fn geometry_matches_table_9_1() {
        let m = Model::new(&PlantParams::default());
        // R_P = 1.24 m, R_B = 0.31 m, x_pa = 0.26 m (Table 9.1; eq. 9.66–9.68).
        assert!(
            (m.r_cp_m.norm() - thesis::PRINTED_R_P_M).abs() < 0.01,
            "R_P = {}",
            m.r_cp_m.norm()
        );
        assert!((m.r_cb_m.norm() - thesis::PRINTED_R_B_M).abs() < 0.005);
        assert!((m.x_pa_m - 0.255).abs() < 1e-12); // 0.25·c, which Table 9.1 rounds to 0.26
        assert!((m.x_pa_m - thesis::PRINTED_X_PA_M).abs() < 0.0051);
        // I_B = 8.33 kg m² on each axis.
        for i in 0..3 {
            assert!((m.payload_inertia[(i, i)] - thesis::PRINTED_PAYLOAD_INERTIA_KG_M2).abs() < 0.01);
        }
    }

    /// The derived constants of `interfaces::thesis` are this model's derivation at the
    /// default parameters, bit for bit.
    #[test]
    fn derived_thesis_constants_are_the_models_derivation() {
        let p = PlantParams::default();
        let m = Model::new(&p);
        assert_eq!(m.x_pa_m.to_bits(), thesis::AERO_CENTRE_OFFSET_M.to_bits());
        assert_eq!(m.canopy_mass_kg.to_bits(), thesis::CANOPY_FABRIC_MASS_KG.to_bits());
        for i in 0..3 {
            assert_eq!(
                m.payload_inertia[(i, i)].to_bits(),
                thesis::PAYLOAD_INERTIA_KG_M2[i].to_bits()
            );
        }
        let point_mass = p.geometry.payload_mass_kg + p.geometry.canopy_fabric_mass_kg();
        assert_eq!(point_mass.to_bits(), thesis::POINT_MASS_KG.to_bits());
    }

    #[test]
    fn canopy_inertia_at_40_km_matches_table_9_1() {
        let m = Model::new(&PlantParams::default());
        let rho = density_kg_m3(&PlantParams::default().environment, 40_000.0);
        let i = m.canopy_inertia(rho);
        let [ixx, iyy, izz, ixz] = thesis::PRINTED_CANOPY_INERTIA_40KM_KG_M2;
        assert!(rel(i[(0, 0)], ixx) < 0.015, "Ixx {}", i[(0, 0)]);
        assert!(rel(i[(1, 1)], iyy) < 0.015, "Iyy {}", i[(1, 1)]);
        assert!(rel(i[(2, 2)], izz) < 0.015, "Izz {}", i[(2, 2)]);
        assert!(rel(i[(0, 2)], ixz) < 0.015, "Ixz {}", i[(0, 2)]);
        assert_eq!(i[(0, 2)], i[(2, 0)]);
    }

    #[test]
    fn rotation_is_orthonormal_and_yaw_maps_north() {
        let e = Vector3::new(0.3, -0.2, 1.1);
        let t = rotation_g_to_body(&e);
        assert!((t * t.transpose() - Matrix3::identity()).norm() < 1e-12);
        let yaw = rotation_g_to_body(&Vector3::new(0.0, 0.0, core::f64::consts::FRAC_PI_2));
        // Heading East: the East unit vector is body +x.
        let east_in_body = yaw * Vector3::new(0.0, 1.0, 0.0);
        assert!((east_in_body - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn pitched_up_body_sees_gravity_backwards() {
        // 9.25: F_g = m g [−sθ, cθ sφ, cθ cφ]; with θ > 0 the x component is negative.
        let t = rotation_g_to_body(&Vector3::new(0.0, 0.2, 0.0));
        let down = t.column(2);
        assert!((down[0] + 0.2f64.sin()).abs() < 1e-12);
        assert!((down[2] - 0.2f64.cos()).abs() < 1e-12);
    }

    #[test]
    fn joint_force_carries_the_payload_at_rest_in_the_air() {
        // Hanging still, no airspeed: the system free-falls, and the joint force is only
        // the buoyancy/drag imbalance — with buoyancy off and zero speed it is zero.
        let mut p = PlantParams::default();
        p.environment.buoyancy = false;
        let m = Model::new(&p);
        let x = State {
            position_ned_m: Vector3::new(0.0, 0.0, -10_000.0),
            latitude_rad: 0.0,
            longitude_rad: 0.0,
            velocity_ned_mps: Vector3::zeros(),
            euler_canopy_rad: Vector3::zeros(),
            euler_payload_rad: Vector3::zeros(),
            omega_canopy_body_radps: Vector3::zeros(),
            omega_payload_body_radps: Vector3::zeros(),
            motor_current_a: [0.0; 2],
            pulley_rate_radps: [0.0; 2],
            pulley_angle_rad: [0.0; 2],
            wheel_momentum_body_nms: Vector3::zeros(),
        };
        let (dx, d) = m.derivatives(&x, &EvalInputs::default()).unwrap();
        // Apparent mass resists the canopy's acceleration, so C accelerates slightly less
        // than g and the joint holds the canopy down.
        assert!(dx[7] > 0.0 && dx[7] <= 1.352 + 1e-12, "a_down = {}", dx[7]);
        assert!(d.joint_force_ned_n.z > 0.0);
    }
}
