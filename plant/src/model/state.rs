//! The integrated state of the 9-DOF model, the inputs held over an evaluation and what
//! an evaluation reports.

use nalgebra::{SVector, Vector3};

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
