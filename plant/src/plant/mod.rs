//! The plant runner: fixed-step RK4 integration of the 9-DOF model with held inputs,
//! wind sampling, touchdown detection and the truth record.
//!
//! Here the plant, its construction, commands and step; in `eval.rs` one derivative
//! evaluation (model, wind, motors and lines) and the RK4 stages with their step-end
//! cache; in `point_mass.rs` the 3-DOF point mass; in `truth.rs` the truth record and the
//! touchdown; in `error.rs` and `rng.rs` the error and the random streams.

use nalgebra::Vector3;

use crate::actuators::LineGeometry;
use crate::attitude::AttitudeActuatorKind;
use crate::faults::ActuatorFaults;
use crate::model::{Diagnostics, Model, State};
use crate::params::{Dynamics, InitialState, ParamError, PlantParams};
use crate::wind::GustProcess;

mod error;
mod eval;
mod point_mass;
mod rng;
#[cfg(test)]
mod tests;
mod truth;

pub use error::PlantError;
pub use rng::{rng_for, RngStream};
pub use truth::{Touchdown, Truth};

use eval::StepEndEval;
use point_mass::with_point_mass_attitude;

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
    /// Motor and line faults in force (issue 22; [`Plant::set_actuator_faults`]).
    actuator_faults: ActuatorFaults,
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
            actuator_faults: ActuatorFaults::NONE,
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

    /// Motor and line faults in force from now on (issue 22: the runner sets the faults
    /// of the scenario active at each tick, [`ActuatorFaults::at`]). A pulley that seizes
    /// stops at once (ω = 0); a motor whose circuit opens carries no current from now on.
    /// Without a change this does nothing.
    pub fn set_actuator_faults(&mut self, faults: ActuatorFaults) {
        if faults == self.actuator_faults {
            return;
        }
        for side in [crate::actuators::LEFT, crate::actuators::RIGHT] {
            if faults.stuck[side] && !self.actuator_faults.stuck[side] {
                self.state.pulley_rate_radps[side] = 0.0;
            }
            if faults.open[side] && !self.actuator_faults.open[side] {
                self.state.motor_current_a[side] = 0.0;
            }
        }
        self.actuator_faults = faults;
        // The cached evaluation holds the old equations.
        self.step_end_eval = None;
    }

    /// The motor and line faults in force.
    #[must_use]
    pub fn actuator_faults(&self) -> &ActuatorFaults {
        &self.actuator_faults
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
}
