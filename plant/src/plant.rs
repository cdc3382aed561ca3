//! The plant runner: fixed-step RK4 integration of the 9-DOF model with held inputs,
//! wind sampling, touchdown detection and the truth record.

use nalgebra::{SVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::actuators::{line_tension, LineGeometry, LEFT, RIGHT};
use crate::attitude::AttitudeActuatorKind;
use crate::model::{Diagnostics, EvalInputs, Model, ModelError, State, STATE_LEN};
use crate::params::{Dynamics, InitialState, ParamError, PlantParams, WindApplication};
use crate::wind::{drift_wind_ned, GustProcess};

/// Independent random streams, one per noise source, so that switching one source on or
/// off never changes another's realisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum RngStream {
    /// Gust wind.
    Gust = 1,
    /// Payload gyro.
    Gyro = 2,
    /// Attitude/rate sensor.
    Attitude = 3,
    /// Navigation fix.
    NavFix = 4,
    /// Air data.
    AirData = 5,
}

/// A ChaCha8 generator for `stream` of run `seed`.
#[must_use]
pub fn rng_for(seed: u64, stream: RngStream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream as u64);
    rng
}

/// Actuation held constant over a plant step (zero-order hold of the last command).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeldInputs {
    /// \[m\] asymmetric deflection δa.
    pub delta_a_m: f64,
    /// \[m\] symmetric deflection δs.
    pub delta_s_m: f64,
    /// \[V\] commanded supply voltage of the left and right motor (the driver saturates it).
    pub supply_voltage_v: [f64; 2],
}

/// Number of numbers an evaluation of the plant depends on: the state, the wind and its
/// rate, the held δa, δs, supply voltages and payload torque.
const EVAL_KEY_LEN: usize = STATE_LEN + 3 + 3 + 2 + 2 + 3 + 1;

/// The derivative of the last evaluation at the end of a step, with everything it depended
/// on. The next step's first RK4 stage evaluates the same function at the same state; when
/// no input has changed in between (same bits), it takes this derivative instead of
/// recomputing it: the same result, one evaluation fewer.
#[derive(Debug, Clone, Copy)]
struct StepEndEval {
    key: [f64; EVAL_KEY_LEN],
    dx: SVector<f64, STATE_LEN>,
}

/// True if both keys hold the same numbers bit for bit (so −0 ≠ +0, and a NaN never matches).
fn same_bits(a: &[f64; EVAL_KEY_LEN], b: &[f64; EVAL_KEY_LEN]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() && !x.is_nan())
}

/// Wind axes of an air-relative velocity: x_w along it, y_w horizontal to its right,
/// z_w = x_w × y_w (down for level flight), with γ_a and χ_a (thesis §2.2, 13.1).
struct WindAxes {
    speed_mps: f64,
    /// cos γ_a, sin γ_a.
    cos_gamma: f64,
    sin_gamma: f64,
    horizontal_mps: f64,
    v: Vector3<f64>,
    x_w: Vector3<f64>,
    y_w: Vector3<f64>,
    z_w: Vector3<f64>,
}

impl WindAxes {
    /// The axes of `v`, their angles' sines and cosines taken straight from its
    /// components (the RK4 stages need no angle, only the attitude does).
    fn new(v: &Vector3<f64>) -> Self {
        let speed_mps = v.norm();
        let horizontal = v.x.hypot(v.y);
        let (sc, cc) = if horizontal > 0.0 {
            (v.y / horizontal, v.x / horizontal)
        } else {
            (0.0, 1.0)
        };
        let (sg, cg) = if speed_mps > 0.0 {
            (-v.z / speed_mps, horizontal / speed_mps)
        } else {
            (0.0, 1.0)
        };
        Self {
            speed_mps,
            cos_gamma: cg,
            sin_gamma: sg,
            horizontal_mps: horizontal,
            v: *v,
            x_w: Vector3::new(cg * cc, cg * sc, -sg),
            y_w: Vector3::new(-sc, cc, 0.0),
            z_w: Vector3::new(sg * cc, sg * sc, cg),
        }
    }

    /// \[rad\] γ_a, the flight-path angle (positive climbing); 0 at rest.
    fn gamma_rad(&self) -> f64 {
        if self.speed_mps > 0.0 {
            (-self.v.z).atan2(self.horizontal_mps)
        } else {
            0.0
        }
    }

    /// \[rad\] χ_a, the heading of the air-relative velocity; 0 when it is vertical.
    fn chi_rad(&self) -> f64 {
        if self.horizontal_mps > 0.0 {
            self.v.y.atan2(self.v.x)
        } else {
            0.0
        }
    }
}

/// The wind carries the position (eq. 3.10): ṙ = V_C + W for the position rows of `dx`,
/// and latitude/longitude follow that ground velocity (9.56–9.57).
fn advect_position(p: &PlantParams, x: &State, wind: Vector3<f64>, dx: &mut SVector<f64, STATE_LEN>) {
    let r_pos = p.environment.planet_radius_m + x.altitude_m();
    let v = x.velocity_ned_mps + wind;
    dx[0] = v.x;
    dx[1] = v.y;
    dx[2] = v.z;
    dx[3] = v.x / r_pos;
    dx[4] = v.y / (r_pos * x.latitude_rad.cos());
}

/// Mass of the point mass: payload plus canopy fabric ("the mass of the system", 3.9).
fn point_mass_kg(p: &PlantParams) -> f64 {
    p.geometry.payload_mass_kg + p.geometry.canopy_fabric_mass_kg()
}

/// [m/s²] NED acceleration of the point mass's air-relative velocity at bank `bank_rad`,
/// and the density: 3.9 in vector form, a = −(D/m)·x_w + (L/m)(sin φ_a·y_w −
/// cos φ_a·z_w) + g·down, whose components along x_w, −z_w and y_w are 3.9's V̇_a,
/// V_a·γ̇_a and V_a·cos γ_a·χ̇_a (checked in the tests).
fn point_mass_acceleration(p: &PlantParams, bank_rad: f64, x: &State, axes: &WindAxes) -> (Vector3<f64>, f64) {
    let rho = crate::environment::density_kg_m3(&p.environment, x.altitude_m());
    let gravity = Vector3::new(0.0, 0.0, p.environment.gravity_mps2);
    if axes.speed_mps <= 0.0 {
        return (gravity, rho);
    }
    let m = point_mass_kg(p);
    let q_s = 0.5 * rho * axes.speed_mps * axes.speed_mps * p.geometry.canopy_area_m2;
    let lift = q_s * p.point_mass.lift_coefficient;
    let drag = q_s * p.point_mass.drag_coefficient;
    let (s_phi, c_phi) = bank_rad.sin_cos();
    let a = axes.x_w * (-drag / m) + (axes.y_w * s_phi - axes.z_w * c_phi) * (lift / m) + gravity;
    (a, rho)
}

/// The attitude a point-mass state reports at bank `phi`: body = wind axes (R_BW = I,
/// §3.2.2), so the Euler angles are [φ_a, γ_a, χ_a] and the body rates follow from γ̇_a,
/// χ̇_a (φ_a is held between the profile's steps) by the Euler kinematics, for canopy and
/// payload alike.
fn with_point_mass_attitude(p: &PlantParams, phi: f64, mut x: State) -> State {
    let axes = WindAxes::new(&x.velocity_ned_mps);
    let (a, _) = point_mass_acceleration(p, phi, &x, &axes);
    let (gamma_dot, chi_dot) = if axes.speed_mps > 0.0 {
        let c_gamma = axes.cos_gamma;
        let chi_dot = if c_gamma.abs() > 1e-9 {
            a.dot(&axes.y_w) / (axes.speed_mps * c_gamma)
        } else {
            0.0
        };
        (-a.dot(&axes.z_w) / axes.speed_mps, chi_dot)
    } else {
        (0.0, 0.0)
    };
    let (s_phi, c_phi) = phi.sin_cos();
    let (s_th, c_th) = (axes.sin_gamma, axes.cos_gamma);
    let euler = Vector3::new(phi, axes.gamma_rad(), axes.chi_rad());
    let omega = Vector3::new(
        -chi_dot * s_th,
        gamma_dot * c_phi + chi_dot * c_th * s_phi,
        -gamma_dot * s_phi + chi_dot * c_th * c_phi,
    );
    x.euler_canopy_rad = euler;
    x.euler_payload_rad = euler;
    x.omega_canopy_body_radps = omega;
    x.omega_payload_body_radps = omega;
    x
}

/// The interpolated instant at which the altitude of C reaches 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    /// \[s\] time of touchdown.
    pub time_s: f64,
    /// State at touchdown.
    pub state: State,
    /// Diagnostics at touchdown.
    pub diagnostics: Diagnostics,
}

/// Why the plant stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantError {
    /// A parameter is out of range.
    Param(ParamError),
    /// The model could not be evaluated.
    Model {
        /// \[s\] simulation time.
        time_s: f64,
        /// What failed.
        error: ModelError,
    },
    /// The state became non-finite (diverged).
    NonFinite {
        /// \[s\] simulation time.
        time_s: f64,
    },
}

impl core::fmt::Display for PlantError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlantError::Param(e) => write!(f, "{e}"),
            PlantError::Model { time_s, error } => write!(f, "plant model failed at t = {time_s:.3} s: {error:?}"),
            PlantError::NonFinite { time_s } => {
                write!(f, "plant state became non-finite at t = {time_s:.3} s (the simulation diverged; check the initial state and parameters)")
            }
        }
    }
}

impl std::error::Error for PlantError {}

impl From<ParamError> for PlantError {
    fn from(e: ParamError) -> Self {
        PlantError::Param(e)
    }
}

/// One logged sample of the truth.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Truth {
    /// \[s\] time since release.
    pub time_s: f64,
    /// \[m\] NED position of C.
    pub position_ned_m: [f64; 3],
    /// \[m\] altitude of C.
    pub altitude_m: f64,
    /// \[deg\] latitude of C.
    pub latitude_deg: f64,
    /// \[deg\] longitude of C.
    pub longitude_deg: f64,
    /// \[m\] distance of C from the planet centre, r_pos = R + h (eq. 9.58).
    pub radius_m: f64,
    /// \[m\] position of C in the planet-centred planet-fixed frame I of §2.2 (eq. 9.62–9.64;
    /// 9.64 as printed has sin(l): the z component is r_pos·sin λ).
    pub position_planet_fixed_m: [f64; 3],
    /// [m/s] NED ground velocity of C.
    pub velocity_ned_mps: [f64; 3],
    /// \[deg\] canopy Euler angles [φ, θ, ψ].
    pub euler_canopy_deg: [f64; 3],
    /// \[deg\] payload Euler angles [φ, θ, ψ].
    pub euler_payload_deg: [f64; 3],
    /// [deg/s] canopy body rates.
    pub omega_canopy_body_dps: [f64; 3],
    /// [deg/s] payload body rates.
    pub omega_payload_body_dps: [f64; 3],
    /// \[deg\] canopy angle of attack.
    pub alpha_deg: f64,
    /// \[deg\] canopy sideslip.
    pub beta_deg: f64,
    /// [m/s] canopy airspeed.
    pub airspeed_mps: f64,
    /// [kg/m³] local density.
    pub density_kg_m3: f64,
    /// [m/s] wind at C (NED).
    pub wind_ned_mps: [f64; 3],
    /// \[N\] joint force magnitude.
    pub joint_force_n: f64,
    /// \[m\] asymmetric deflection that reached the aerodynamics (effective, 11.24).
    pub delta_a_m: f64,
    /// \[m\] asymmetric deflection commanded by the fsw (held).
    pub delta_a_cmd_m: f64,
    /// \[V\] left, right supply voltage applied.
    pub supply_voltage_v: [f64; 2],
    /// \[A\] left, right motor current.
    pub motor_current_a: [f64; 2],
    /// \[rad\] left, right pulley angle.
    pub pulley_angle_rad: [f64; 2],
    /// \[N\] left, right line tension.
    pub line_tension_n: [f64; 2],
    /// \[W\] left, right line power.
    pub line_power_w: [f64; 2],
    /// \[rad\] camera pointing angle α_x (eq. 12.32; camera.rs): the camera point's North
    /// displacement from its place at the reference attitude `camera.reference_payload_euler_rad`
    /// (default the trim φ = 0, θ = −0.0366 rad, ψ = 0), as an angle; > 0 North (pitch up).
    pub camera_alpha_x_rad: f64,
    /// \[rad\] camera pointing angle α_y (eq. 12.33), East displacement; > 0 East (roll left).
    pub camera_alpha_y_rad: f64,
    /// [N·m] control torque actually applied to the payload, payload body axes (M_c of 12.57,
    /// or the wheel motors' reaction −τ_w after the limits 12.50–12.51); zero for kind none.
    /// With wheels the gyroscopic coupling −ω_B × h_w acts in addition (not included here).
    pub payload_control_torque_nm: [f64; 3],
    /// [N·m·s] reaction-wheel momentum relative to the payload, J_w·ω_w (12.51), payload
    /// body axes x, y, z; zero without wheels.
    pub wheel_momentum_nms: [f64; 3],
    /// [rad/s] reaction-wheel speed relative to the payload, ω_w (12.36); zero without wheels.
    pub wheel_speed_radps: [f64; 3],
    /// [deg/s] largest |payload body rate| per axis over the integration steps since the
    /// previous truth record (peak hold, so a 10 Hz record still sees every step's rate);
    /// zero in logs written before it existed.
    #[serde(default)]
    pub omega_payload_body_peak_dps: [f64; 3],
}

/// The truth model with its integrator.
#[derive(Debug, Clone)]
pub struct Plant {
    model: Model,
    state: State,
    time_s: f64,
    dt_s: f64,
    steps: u64,
    held: HeldInputs,
    gust: GustProcess,
    last_diag: Diagnostics,
    last_wind_ned_mps: Vector3<f64>,
    touchdown: Option<Touchdown>,
    line_geometry: LineGeometry,
    /// [N·m] demanded payload torque, payload body axes (zero-order hold).
    payload_torque_demand_nm: Vector3<f64>,
    /// [N·m] torque the attitude actuator applies to the payload from the current state
    /// over the next step (the demand after the actuator's limits).
    payload_control_torque_nm: Vector3<f64>,
    /// [rad/s] per-axis peak |ω_B| since [`Plant::reset_truth_peaks`].
    payload_rate_peak_radps: Vector3<f64>,
    /// The evaluation at the end of the last step, for the next step's first stage.
    step_end_eval: Option<StepEndEval>,
    /// \[rad\] bank angle φ_a of the point mass, held over a step: the profile's value at
    /// the step's start (like every input); zero for the 9-DOF model.
    point_mass_bank_rad: f64,
}

impl Plant {
    /// Build the plant at its initial state. `dt_s` is the fixed integration step.
    pub fn new(params: &PlantParams, initial: &InitialState, seed: u64, dt_s: f64) -> Result<Self, PlantError> {
        params.validate()?;
        initial.validate()?;
        if !(dt_s > 0.0 && dt_s <= 0.1) {
            return Err(PlantError::Param(ParamError {
                key: "plant step",
                expected: "(0, 0.1] s",
                value: dt_s,
            }));
        }
        let model = Model::new(params);
        let d2r = |v: [f64; 3]| Vector3::new(v[0].to_radians(), v[1].to_radians(), v[2].to_radians());
        let state = State {
            position_ned_m: Vector3::new(0.0, 0.0, -initial.altitude_m),
            latitude_rad: initial.latitude_deg.to_radians(),
            longitude_rad: initial.longitude_deg.to_radians(),
            velocity_ned_mps: Vector3::from(initial.velocity_ned_mps),
            euler_canopy_rad: d2r(initial.canopy_euler_deg),
            euler_payload_rad: d2r(initial.payload_euler_deg),
            omega_canopy_body_radps: d2r(initial.canopy_rates_dps),
            omega_payload_body_radps: d2r(initial.payload_rates_dps),
            motor_current_a: [0.0; 2],
            pulley_rate_radps: [0.0; 2],
            pulley_angle_rad: [0.0; 2],
            // Wheels at rest relative to the payload: h_w = I_w·ω_B (12.36 with ω_w = 0).
            wheel_momentum_body_nms: if params.attitude_actuator.kind == AttitudeActuatorKind::ReactionWheels {
                d2r(initial.payload_rates_dps) * params.attitude_actuator.wheel_inertia_kg_m2
            } else {
                Vector3::zeros()
            },
        };
        let line_geometry = LineGeometry::new(
            model.r_cp_m.norm(),
            model.r_cb_m.norm(),
            params.geometry.span_m,
            params.geometry.rigging_angle_deg.to_radians(),
        );
        let gust = GustProcess::new(&params.gust_wind, rng_for(seed, RngStream::Gust), initial.altitude_m);
        let mut plant = Self {
            model,
            state,
            time_s: 0.0,
            dt_s,
            steps: 0,
            held: HeldInputs::default(),
            gust,
            last_diag: Diagnostics::default(),
            last_wind_ned_mps: Vector3::zeros(),
            touchdown: None,
            line_geometry,
            payload_torque_demand_nm: Vector3::zeros(),
            payload_control_torque_nm: Vector3::zeros(),
            payload_rate_peak_radps: Vector3::zeros(),
            step_end_eval: None,
            point_mass_bank_rad: params.point_mass.bank_rad(0.0),
        };
        if params.dynamics == Dynamics::PointMass {
            // The point mass starts in the wind axes of its initial velocity.
            plant.state = with_point_mass_attitude(params, plant.point_mass_bank_rad, plant.state);
        }
        plant.gust.prepare(0.0, dt_s, initial.altitude_m);
        let (_, diag) = plant.eval(0.0, &plant.state.clone())?;
        plant.last_diag = diag;
        // The wind at the release, so that the truth of t = 0 carries it like every later one.
        plant.last_wind_ned_mps = plant.wind_at(0.0, &plant.state.clone()).0;
        Ok(plant)
    }

    /// The model and its parameters.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Current state.
    #[must_use]
    pub fn state(&self) -> &State {
        &self.state
    }

    /// \[s\] current time.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// \[s\] integration step.
    #[must_use]
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Diagnostics at the current state.
    #[must_use]
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.last_diag
    }

    /// Touchdown, once it has happened.
    #[must_use]
    pub fn touchdown(&self) -> Option<&Touchdown> {
        self.touchdown.as_ref()
    }

    /// Set the inputs held from now on.
    pub fn hold(&mut self, inputs: HeldInputs) {
        self.held = inputs;
    }

    /// Apply an actuator command from the flight software (zero-order hold until the
    /// next one). With ideal actuators δa and δs reach the aerodynamics directly (thesis
    /// ch. 10 set-up); otherwise the supply voltages drive the motors (ch. 11) and the
    /// deflection follows the pulleys. An invalid or non-finite command holds zero.
    pub fn apply_command(&mut self, cmd: &interfaces::ActuatorCommand) {
        let ok = cmd.valid
            && cmd.delta_a_m.is_finite()
            && cmd.delta_s_m.is_finite()
            && cmd.motor_voltage_v.iter().all(|v| v.is_finite());
        self.held = if ok {
            HeldInputs {
                delta_a_m: f64::from(cmd.delta_a_m),
                delta_s_m: f64::from(cmd.delta_s_m),
                supply_voltage_v: [f64::from(cmd.motor_voltage_v[0]), f64::from(cmd.motor_voltage_v[1])],
            }
        } else {
            HeldInputs::default()
        };
    }

    /// Apply a payload attitude torque demand from the flight software (zero-order hold
    /// until the next one): the control torque wanted on the payload, payload body axes.
    /// With `attitude_actuator.kind = "ideal_torque"` it acts as given (12.57); with
    /// `"reaction_wheels"` the wheel motors realise it by reaction within τ_max and h_max
    /// (12.50–12.51, attitude.rs); with `"none"` it is ignored. An invalid or non-finite
    /// demand holds zero.
    pub fn apply_payload_torque_command(&mut self, torque_payload_body_nm: [f64; 3], valid: bool) {
        let ok = valid && torque_payload_body_nm.iter().all(|v| v.is_finite());
        self.payload_torque_demand_nm = if ok {
            Vector3::from(torque_payload_body_nm)
        } else {
            Vector3::zeros()
        };
        self.payload_control_torque_nm = self.realised_payload_torque(&self.state);
    }

    /// [N·m] payload torque demand currently held (payload body axes).
    #[must_use]
    pub fn payload_torque_demand_nm(&self) -> [f64; 3] {
        self.payload_torque_demand_nm.into()
    }

    /// [N·m] torque the attitude actuator applies to the payload over the next step
    /// (payload body axes).
    #[must_use]
    pub fn payload_control_torque_nm(&self) -> [f64; 3] {
        self.payload_control_torque_nm.into()
    }

    /// [N·m·s] reaction-wheel momentum relative to the payload, J_w·ω_w (12.51), payload
    /// body axes; zero without wheels. What a wheel tachometer reports, times I_w.
    #[must_use]
    pub fn wheel_momentum_nms(&self) -> [f64; 3] {
        self.wheel_relative_momentum(&self.state).into()
    }

    /// [rad/s] reaction-wheel speed relative to the payload, ω_w; zero without wheels.
    #[must_use]
    pub fn wheel_speed_radps(&self) -> [f64; 3] {
        let aa = &self.model.params().attitude_actuator;
        (self.wheel_relative_momentum(&self.state) / aa.wheel_inertia_kg_m2).into()
    }

    fn wheel_relative_momentum(&self, x: &State) -> Vector3<f64> {
        let aa = &self.model.params().attitude_actuator;
        if aa.kind == AttitudeActuatorKind::ReactionWheels {
            aa.relative_momentum_nms(&x.wheel_momentum_body_nms, &x.omega_payload_body_radps)
        } else {
            Vector3::zeros()
        }
    }

    fn realised_payload_torque(&self, x: &State) -> Vector3<f64> {
        self.model.params().attitude_actuator.applied_payload_torque_nm(
            &self.payload_torque_demand_nm,
            &x.wheel_momentum_body_nms,
            &x.omega_payload_body_radps,
            self.dt_s,
        )
    }

    /// Inputs currently held.
    #[must_use]
    pub fn held(&self) -> HeldInputs {
        self.held
    }

    /// [m/s] wind (NED) at the current state.
    #[must_use]
    pub fn wind_ned_mps(&self) -> Vector3<f64> {
        self.last_wind_ned_mps
    }

    /// [m/s] NED velocity of C over ground at the current state (V_C, plus the wind when
    /// the wind is advective).
    #[must_use]
    pub fn ground_velocity_ned_mps(&self) -> Vector3<f64> {
        if self.advective() {
            self.state.velocity_ned_mps + self.last_wind_ned_mps
        } else {
            self.state.velocity_ned_mps
        }
    }

    /// The wind only advects the position: `wind_application = "advective"`, and always for
    /// the point mass (3.10).
    fn advective(&self) -> bool {
        let p = self.model.params();
        p.wind_application == WindApplication::Advective || p.dynamics == Dynamics::PointMass
    }

    /// The point mass (3.9–3.10): position advected by the wind, velocity from 3.9, the
    /// rest of the state constant (its attitude is set after each step).
    fn point_mass_eval(&self, x: &State, wind: Vector3<f64>) -> (SVector<f64, STATE_LEN>, Diagnostics) {
        let p = self.model.params();
        let axes = WindAxes::new(&x.velocity_ned_mps);
        let (a, rho) = point_mass_acceleration(p, self.point_mass_bank_rad, x, &axes);
        let mut dx = SVector::<f64, STATE_LEN>::zeros();
        advect_position(p, x, wind, &mut dx);
        dx[5] = a.x;
        dx[6] = a.y;
        dx[7] = a.z;
        let diag = Diagnostics {
            density_kg_m3: rho,
            airspeed_canopy_mps: axes.speed_mps,
            airspeed_payload_mps: axes.speed_mps,
            air_velocity_canopy_ned_mps: x.velocity_ned_mps,
            acceleration_ned_mps2: a,
            ..Diagnostics::default()
        };
        (dx, diag)
    }

    fn wind_at(&self, t: f64, x: &State) -> (Vector3<f64>, Vector3<f64>) {
        let p = self.model.params();
        let h_dot = -x.velocity_ned_mps.z;
        let (w_d, w_d_dot) = drift_wind_ned(&p.drift_wind, t, x.altitude_m(), h_dot);
        let (w_g, w_g_dot) = self.gust.sample(t);
        (w_d + w_g, w_d_dot + w_g_dot)
    }

    fn eval(&self, t: f64, x: &State) -> Result<(SVector<f64, STATE_LEN>, Diagnostics), PlantError> {
        let (wind, wind_rate) = self.wind_at(t, x);
        self.eval_in_wind(t, x, wind, wind_rate)
    }

    /// Everything [`Plant::eval_in_wind`] depends on besides the model: its cache key.
    fn eval_key(&self, x: &State, wind: Vector3<f64>, wind_rate: Vector3<f64>) -> [f64; EVAL_KEY_LEN] {
        let mut key = [0.0; EVAL_KEY_LEN];
        key[..STATE_LEN].copy_from_slice(x.to_vector().as_slice());
        let rest = [
            wind.x,
            wind.y,
            wind.z,
            wind_rate.x,
            wind_rate.y,
            wind_rate.z,
            self.held.delta_a_m,
            self.held.delta_s_m,
            self.held.supply_voltage_v[LEFT],
            self.held.supply_voltage_v[RIGHT],
            self.payload_control_torque_nm.x,
            self.payload_control_torque_nm.y,
            self.payload_control_torque_nm.z,
            self.point_mass_bank_rad,
        ];
        key[STATE_LEN..].copy_from_slice(&rest);
        key
    }

    fn eval_in_wind(
        &self,
        t: f64,
        x: &State,
        wind: Vector3<f64>,
        wind_rate: Vector3<f64>,
    ) -> Result<(SVector<f64, STATE_LEN>, Diagnostics), PlantError> {
        let p = self.model.params();
        if p.dynamics == Dynamics::PointMass {
            return Ok(self.point_mass_eval(x, wind));
        }
        let act = &p.actuators;
        let deflection = [
            act.effective_deflection_m(x.pulley_angle_rad[LEFT]),
            act.effective_deflection_m(x.pulley_angle_rad[RIGHT]),
        ];
        let (delta_a_m, delta_s_m) = if act.ideal_actuators {
            (self.held.delta_a_m, self.held.delta_s_m)
        } else {
            // Eq. 3.12: δa = δr − δl (see actuators.rs on 11.1–11.2).
            (deflection[RIGHT] - deflection[LEFT], 0.0)
        };
        let advective = p.wind_application == WindApplication::Advective;
        let inputs = if advective {
            EvalInputs {
                delta_a_m,
                delta_s_m,
                payload_control_torque_body_nm: self.payload_control_torque_nm,
                ..EvalInputs::default()
            }
        } else {
            EvalInputs {
                delta_a_m,
                delta_s_m,
                wind_ned_mps: wind,
                wind_rate_ned_mps2: wind_rate,
                payload_control_torque_body_nm: self.payload_control_torque_nm,
            }
        };
        let evaluation = self
            .model
            .evaluate(x, &inputs)
            .map_err(|error| PlantError::Model { time_s: t, error })?;
        let (mut dx, mut diag) = (evaluation.dx, evaluation.diagnostics);
        if advective {
            advect_position(p, x, wind, &mut dx);
        }
        if !act.ideal_actuators {
            let q_s = 0.5 * diag.density_kg_m3 * diag.airspeed_canopy_mps.powi(2) * p.geometry.canopy_area_m2;
            let (t_p, t_b) = (evaluation.t_p, evaluation.t_b);
            for side in [LEFT, RIGHT] {
                let (f, _) = line_tension(
                    &self.line_geometry,
                    p.aero.cl_roll_delta_a,
                    p.aero.cn_delta_a,
                    q_s,
                    deflection[side],
                    side,
                    &t_p,
                    &t_b,
                );
                let e = act.applied_voltage_v(self.held.supply_voltage_v[side]);
                let (di, dw, dth) = act.motor_derivatives(x.motor_current_a[side], x.pulley_rate_radps[side], e, f);
                dx[20 + side] = di;
                dx[22 + side] = dw;
                dx[24 + side] = dth;
                diag.line_tension_n[side] = f;
                diag.line_power_w[side] = f * act.pulley_radius_m * x.pulley_rate_radps[side];
                diag.supply_voltage_v[side] = e;
            }
        }
        Ok((dx, diag))
    }

    fn rk4(&self, t: f64, x0: &State, h: f64) -> Result<State, PlantError> {
        let v0 = x0.to_vector();
        let (wind0, wind_rate0) = self.wind_at(t, x0);
        let key0 = self.eval_key(x0, wind0, wind_rate0);
        let k1 = match &self.step_end_eval {
            Some(cached) if same_bits(&cached.key, &key0) => cached.dx,
            _ => self.eval_in_wind(t, x0, wind0, wind_rate0)?.0,
        };
        let (k2, _) = self.eval(t + 0.5 * h, &State::from_vector(&(v0 + k1 * (0.5 * h))))?;
        let (k3, _) = self.eval(t + 0.5 * h, &State::from_vector(&(v0 + k2 * (0.5 * h))))?;
        let (k4, _) = self.eval(t + h, &State::from_vector(&(v0 + k3 * h)))?;
        Ok(State::from_vector(&(v0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0))))
    }

    /// Advance one fixed step (classical RK4, inputs held). Returns `true` once touchdown
    /// has happened (the state is then frozen at the interpolated touchdown instant).
    pub fn step(&mut self) -> Result<bool, PlantError> {
        if self.touchdown.is_some() {
            return Ok(true);
        }
        let h = self.dt_s;
        let t0 = self.time_s;
        self.gust.prepare(t0, h, self.state.altitude_m());
        let x0 = self.state;
        let point_mass = self.model.params().dynamics == Dynamics::PointMass;
        if point_mass {
            self.point_mass_bank_rad = self.model.params().point_mass.bank_rad(t0);
        }
        let mut x1 = self.rk4(t0, &x0, h)?;
        if !x1.to_vector().iter().all(|v| v.is_finite()) {
            return Err(PlantError::NonFinite { time_s: t0 + h });
        }
        self.steps += 1;
        let t1 = (self.steps as f64) * h;
        if x1.altitude_m() <= 0.0 && x0.altitude_m() > 0.0 {
            let (tau, mut x_td) = self.touchdown_within(t0, &x0, &x1, h)?;
            if point_mass {
                x_td = with_point_mass_attitude(self.model.params(), self.point_mass_bank_rad, x_td);
            }
            let (_, diag) = self.eval(t0 + tau, &x_td)?;
            self.touchdown = Some(Touchdown {
                time_s: t0 + tau,
                state: x_td,
                diagnostics: diag,
            });
            self.state = x_td;
            self.time_s = t0 + tau;
            self.last_diag = diag;
            self.last_wind_ned_mps = self.wind_at(self.time_s, &x_td).0;
            self.payload_control_torque_nm = self.realised_payload_torque(&x_td);
            self.hold_peaks();
            return Ok(true);
        }
        if point_mass {
            // The next step's bank, which the step-end evaluation below (the next step's
            // first stage) and the reported attitude use.
            self.point_mass_bank_rad = self.model.params().point_mass.bank_rad(t1);
            x1 = with_point_mass_attitude(self.model.params(), self.point_mass_bank_rad, x1);
        }
        self.state = x1;
        self.time_s = t1;
        let (wind1, wind_rate1) = self.wind_at(t1, &x1);
        let (dx1, diag) = self.eval_in_wind(t1, &x1, wind1, wind_rate1)?;
        self.step_end_eval = Some(StepEndEval {
            key: self.eval_key(&x1, wind1, wind_rate1),
            dx: dx1,
        });
        self.last_diag = diag;
        self.last_wind_ned_mps = wind1;
        // The actuator limits are evaluated once per step, from the state at its start.
        self.payload_control_torque_nm = self.realised_payload_torque(&x1);
        self.hold_peaks();
        Ok(false)
    }

    fn hold_peaks(&mut self) {
        let w = self.state.omega_payload_body_radps.abs();
        self.payload_rate_peak_radps = self.payload_rate_peak_radps.sup(&w);
    }

    /// Start the peak hold of the truth record (`omega_payload_body_peak_dps`) anew from
    /// the current state: the runner calls it after it records a truth sample.
    pub fn reset_truth_peaks(&mut self) {
        self.payload_rate_peak_radps = self.state.omega_payload_body_radps.abs();
    }

    /// The fraction of the step at which h = 0: a cubic Hermite guess from both ends'
    /// altitude and climb rate, refined by secant iterations on partial RK4 steps from
    /// the step's start, so the touchdown state carries the integrator's own accuracy.
    fn touchdown_within(&self, t0: f64, x0: &State, x1: &State, h: f64) -> Result<(f64, State), PlantError> {
        let h0 = x0.altitude_m();
        let h1 = x1.altitude_m();
        let mut lo = (0.0, h0);
        let mut hi = (h, h1);
        let mut tau = h * h0 / (h0 - h1);
        let mut x_tau = *x0;
        for _ in 0..30 {
            x_tau = self.rk4(t0, x0, tau)?;
            let f = x_tau.altitude_m();
            if f.abs() < 1e-9 {
                break;
            }
            if f > 0.0 {
                lo = (tau, f);
            } else {
                hi = (tau, f);
            }
            tau = lo.0 + (hi.0 - lo.0) * lo.1 / (lo.1 - hi.1);
        }
        Ok((tau, x_tau))
    }

    /// Truth record at the current state.
    #[must_use]
    pub fn truth(&self) -> Truth {
        let s = &self.state;
        let d = &self.last_diag;
        let deg = |v: &Vector3<f64>| [v.x.to_degrees(), v.y.to_degrees(), v.z.to_degrees()];
        let radius_m = self.model.params().environment.planet_radius_m + s.altitude_m();
        let (slat, clat) = s.latitude_rad.sin_cos();
        let (slon, clon) = s.longitude_rad.sin_cos();
        let (alpha_x, alpha_y) = self.model.params().camera.pointing_rad(&s.euler_payload_rad);
        Truth {
            time_s: self.time_s,
            position_ned_m: s.position_ned_m.into(),
            altitude_m: s.altitude_m(),
            latitude_deg: s.latitude_rad.to_degrees(),
            longitude_deg: s.longitude_rad.to_degrees(),
            radius_m,
            position_planet_fixed_m: [radius_m * clat * clon, radius_m * clat * slon, radius_m * slat],
            velocity_ned_mps: self.ground_velocity_ned_mps().into(),
            euler_canopy_deg: deg(&s.euler_canopy_rad),
            euler_payload_deg: deg(&s.euler_payload_rad),
            omega_canopy_body_dps: deg(&s.omega_canopy_body_radps),
            omega_payload_body_dps: deg(&s.omega_payload_body_radps),
            alpha_deg: d.alpha_rad.to_degrees(),
            beta_deg: d.beta_rad.to_degrees(),
            airspeed_mps: d.airspeed_canopy_mps,
            density_kg_m3: d.density_kg_m3,
            wind_ned_mps: self.last_wind_ned_mps.into(),
            joint_force_n: d.joint_force_ned_n.norm(),
            delta_a_m: d.delta_a_effective_m,
            delta_a_cmd_m: self.held.delta_a_m,
            supply_voltage_v: d.supply_voltage_v,
            motor_current_a: s.motor_current_a,
            pulley_angle_rad: s.pulley_angle_rad,
            line_tension_n: d.line_tension_n,
            line_power_w: d.line_power_w,
            camera_alpha_x_rad: alpha_x,
            camera_alpha_y_rad: alpha_y,
            payload_control_torque_nm: self.payload_control_torque_nm.into(),
            wheel_momentum_nms: self.wheel_momentum_nms(),
            wheel_speed_radps: self.wheel_speed_radps(),
            omega_payload_body_peak_dps: deg(&self.payload_rate_peak_radps),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::AttitudeActuatorKind;

    /// Point-mass parameters with `bank_profile` and no wind.
    fn point_mass_params(bank_profile: &[(f64, f64)]) -> PlantParams {
        let mut p = PlantParams {
            dynamics: Dynamics::PointMass,
            wind_application: WindApplication::Advective,
            ..PlantParams::default()
        };
        p.actuators.ideal_actuators = true;
        p.point_mass.bank_profile = bank_profile
            .iter()
            .map(|&(start_time_s, bank_deg)| crate::params::BankStep { start_time_s, bank_deg })
            .collect();
        p
    }

    fn fly_point_mass(p: &PlantParams, dt_s: f64, until_s: f64) -> Plant {
        let mut plant = Plant::new(p, &InitialState::default(), 1, dt_s).unwrap();
        while plant.time_s() < until_s - 0.5 * dt_s {
            assert!(!plant.step().unwrap());
        }
        plant
    }

    #[test]
    fn point_mass_acceleration_is_eq_3_9() {
        let p = point_mass_params(&[(0.0, 35.0)]);
        let m = point_mass_kg(&p);
        let g = p.environment.gravity_mps2;
        for (speed, gamma_deg, chi_deg) in [(18.0, -25.0, 30.0), (12.0, -40.0, -120.0), (25.0, 10.0, 170.0)] {
            let (gamma, chi) = (f64::to_radians(gamma_deg), f64::to_radians(chi_deg));
            let v = Vector3::new(gamma.cos() * chi.cos(), gamma.cos() * chi.sin(), -gamma.sin()) * speed;
            let mut x = fly_point_mass(&p, 0.01, 0.0).state;
            x.velocity_ned_mps = v;
            let axes = WindAxes::new(&v);
            assert!((axes.gamma_rad() - gamma).abs() < 1e-12 && (axes.chi_rad() - chi).abs() < 1e-12);
            let (a, rho) = point_mass_acceleration(&p, 35f64.to_radians(), &x, &axes);
            let q_s = 0.5 * rho * speed * speed * p.geometry.canopy_area_m2;
            let (lift, drag) = (q_s * 0.5825, q_s * 0.2783);
            let phi = 35f64.to_radians();
            // 3.9 as printed.
            let v_dot = -(drag + m * g * gamma.sin()) / m;
            let gamma_dot = (lift * phi.cos() - m * g * gamma.cos()) / (m * speed);
            let chi_dot = lift * phi.sin() / (m * speed * gamma.cos());
            assert!((a.dot(&axes.x_w) - v_dot).abs() < 1e-12);
            assert!((-a.dot(&axes.z_w) / speed - gamma_dot).abs() < 1e-12);
            assert!((a.dot(&axes.y_w) / (speed * gamma.cos()) - chi_dot).abs() < 1e-12);
        }
    }

    #[test]
    fn point_mass_glides_at_its_steady_state_and_reports_wind_axes() {
        let p = point_mass_params(&[]);
        let plant = fly_point_mass(&p, 0.01, 600.0);
        let x = plant.state();
        let axes = WindAxes::new(&x.velocity_ned_mps);
        // Steady glide of 3.9: tan γ = −C_D/C_L and L = m·g·cos γ.
        let gamma_ss = -(0.2783f64 / 0.5825).atan();
        let rho = crate::environment::density_kg_m3(&p.environment, x.altitude_m());
        let speed_ss = (2.0 * point_mass_kg(&p) * p.environment.gravity_mps2 * gamma_ss.cos()
            / (rho * p.geometry.canopy_area_m2 * 0.5825))
            .sqrt();
        assert!(
            (axes.gamma_rad() - gamma_ss).abs() < 0.5f64.to_radians(),
            "γ {}",
            axes.gamma_rad().to_degrees()
        );
        assert!(
            (axes.speed_mps / speed_ss - 1.0).abs() < 0.01,
            "V {} vs {speed_ss}",
            axes.speed_mps
        );
        // Body = wind axes, α = β = 0, no turn.
        assert_eq!(x.euler_canopy_rad, Vector3::new(0.0, axes.gamma_rad(), axes.chi_rad()));
        assert_eq!(x.euler_payload_rad, x.euler_canopy_rad);
        assert!(x.omega_canopy_body_radps.norm() < 1e-3);
        assert_eq!(plant.diagnostics().alpha_rad, 0.0);
        assert!(x.position_ned_m.y.abs() < 1e-9);
    }

    #[test]
    fn point_mass_descent_matches_an_independent_integration_of_3_9() {
        // A separate RK4 integration of 3.9 in (x, h, V_a, γ_a) with Δt = 0.05 s (Python,
        // same mass, area, C_L, C_D, density and g, from [10, 0, 3] m/s at 40 km) lands
        // after 8261.55 s, 83.7092 km downrange, at 3.0303 m/s down and 6.3486 m/s along.
        let p = point_mass_params(&[]);
        let mut plant = Plant::new(&p, &InitialState::default(), 1, 0.005).unwrap();
        while !plant.step().unwrap() {}
        let td = plant.touchdown().unwrap();
        let v = td.state.velocity_ned_mps;
        assert!((td.time_s - 8261.55).abs() < 0.5, "descent {} s", td.time_s);
        assert!(
            (td.state.position_ned_m.x - 83_709.2).abs() < 5.0,
            "range {}",
            td.state.position_ned_m.x
        );
        assert!(
            (v.z - 3.0303).abs() < 1e-3 && (v.x - 6.3486).abs() < 1e-3,
            "touchdown {v:?}"
        );
    }

    #[test]
    fn point_mass_bank_turns_mirror_and_converge_when_the_step_halves() {
        let right = fly_point_mass(&point_mass_params(&[(100.0, 50.0), (300.0, 0.0)]), 0.01, 400.0);
        let left = fly_point_mass(&point_mass_params(&[(100.0, -50.0), (300.0, 0.0)]), 0.01, 400.0);
        let (r, l) = (right.state(), left.state());
        assert!(
            r.position_ned_m.y > 100.0,
            "a right bank turns right: east {}",
            r.position_ned_m.y
        );
        assert!((r.position_ned_m.y + l.position_ned_m.y).abs() < 1e-9);
        assert!((r.position_ned_m.x - l.position_ned_m.x).abs() < 1e-9);
        assert!((r.position_ned_m.z - l.position_ned_m.z).abs() < 1e-9);
        // In the bank: χ̇ of 3.9 is reported as the yaw rate, and the point mass descends
        // faster than straight (the rise of the ch. 13 predicted error comes from this).
        let mid = fly_point_mass(&point_mass_params(&[(100.0, 50.0)]), 0.01, 200.0);
        let straight = fly_point_mass(&point_mass_params(&[]), 0.01, 200.0);
        let x = mid.state();
        assert_eq!(x.euler_canopy_rad.x, 50f64.to_radians());
        let axes = WindAxes::new(&x.velocity_ned_mps);
        let rho = mid.diagnostics().density_kg_m3;
        let lift = 0.5 * rho * axes.speed_mps.powi(2) * mid.model().params().geometry.canopy_area_m2 * 0.5825;
        let chi_dot =
            lift * 50f64.to_radians().sin() / (point_mass_kg(mid.model().params()) * axes.speed_mps * axes.cos_gamma);
        let psi_dot = crate::model::euler_rates(&x.euler_canopy_rad, &x.omega_canopy_body_radps).z;
        assert!((psi_dot / chi_dot - 1.0).abs() < 1e-9, "ψ̇ {psi_dot} vs χ̇ {chi_dot}");
        let straight_axes = WindAxes::new(&straight.state().velocity_ned_mps);
        assert!(axes.speed_mps > 1.1 * straight_axes.speed_mps);
        assert!(axes.gamma_rad() < straight_axes.gamma_rad() - 5f64.to_radians());
        // Halving the step changes the turned trajectory by less than a millimetre.
        let half = fly_point_mass(&point_mass_params(&[(100.0, 50.0), (300.0, 0.0)]), 0.005, 400.0);
        let d = (half.state().position_ned_m - r.position_ned_m).norm();
        assert!(d < 1e-3, "step halving moved the point by {d} m");
    }

    /// Fly 3000 plant steps in gusts and drift wind with an ideal payload torque, each held
    /// input (both voltages, δa, δs, each torque axis) changing on its own at random steps;
    /// with `cached` false the step-end evaluation is forgotten before every step.
    fn fly(ideal_actuators: bool, cached: bool) -> Plant {
        let mut p = PlantParams::default();
        p.gust_wind.enabled = true;
        p.drift_wind.enabled = true;
        p.actuators.ideal_actuators = ideal_actuators;
        p.attitude_actuator.kind = AttitudeActuatorKind::IdealTorque;
        let mut plant = Plant::new(&p, &InitialState::default(), 7, 0.005).unwrap();
        let mut lcg: u64 = 12345;
        let mut draw = || {
            lcg = lcg.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (lcg >> 33) as f64 / f64::from(1u32 << 31)
        };
        let mut command = interfaces::ActuatorCommand {
            valid: true,
            ..Default::default()
        };
        let mut torque = [0.0; 3];
        for _ in 0..3000 {
            // Each input changes with probability 0.2 on a step, independently of the others.
            let change = |value: &mut f32, scale: f64, u: f64, v: f64| {
                if u < 0.2 {
                    *value = ((v - 0.5) * scale) as f32;
                }
            };
            change(&mut command.motor_voltage_v[LEFT], 0.2, draw(), draw());
            change(&mut command.motor_voltage_v[RIGHT], 0.2, draw(), draw());
            change(&mut command.delta_a_m, 0.2, draw(), draw());
            change(&mut command.delta_s_m, 0.1, draw(), draw());
            for axis in &mut torque {
                if draw() < 0.2 {
                    *axis = (draw() - 0.5) * 4.0;
                }
            }
            plant.apply_command(&command);
            plant.apply_payload_torque_command(torque, true);
            if !cached {
                plant.step_end_eval = None;
            }
            plant.step().unwrap();
        }
        plant
    }

    #[test]
    fn the_step_end_evaluation_is_reused_only_where_it_changes_nothing() {
        for ideal_actuators in [false, true] {
            let with_cache = fly(ideal_actuators, true);
            let without = fly(ideal_actuators, false);
            let a = with_cache.state().to_vector();
            let b = without.state().to_vector();
            assert!(
                a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()),
                "ideal_actuators = {ideal_actuators}: the cache changed the flight"
            );
            assert_eq!(with_cache.diagnostics(), without.diagnostics());
            if !ideal_actuators {
                // The motors moved, so the voltages reached the dynamics.
                assert!(with_cache.state().pulley_angle_rad.iter().all(|&a| a != 0.0));
            }
        }
    }

    #[test]
    fn the_key_tells_inputs_apart_bit_for_bit() {
        let mut a = [0.0; EVAL_KEY_LEN];
        let b = a;
        assert!(same_bits(&a, &b));
        a[STATE_LEN + 8] = -0.0;
        assert!(!same_bits(&a, &b));
        a[STATE_LEN + 8] = f64::NAN;
        assert!(!same_bits(&a, &a));
    }
}
