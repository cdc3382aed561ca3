//! One evaluation of the plant's derivative (the model, the wind, the motors and lines, or
//! the point mass), the RK4 step built from it, and the cache that lets a step reuse the
//! previous step's final evaluation.

use nalgebra::{SVector, Vector3};

use super::point_mass::{advect_position, point_mass_acceleration, WindAxes};
use super::{Plant, PlantError};
use crate::actuators::{line_tension, LEFT, RIGHT};
use crate::model::{Diagnostics, EvalInputs, State, STATE_LEN};
use crate::params::{Dynamics, WindApplication};
use crate::wind::drift_wind_ned;

/// Number of numbers an evaluation of the plant depends on: the state, the wind and its
/// rate, the held δa, δs, supply voltages and payload torque.
pub(super) const EVAL_KEY_LEN: usize = STATE_LEN + 3 + 3 + 2 + 2 + 3 + 1;

/// The derivative of the last evaluation at the end of a step, with everything it depended
/// on. The next step's first RK4 stage evaluates the same function at the same state; when
/// no input has changed in between (same bits), it takes this derivative instead of
/// recomputing it: the same result, one evaluation fewer.
#[derive(Debug, Clone, Copy)]
pub(super) struct StepEndEval {
    pub(super) key: [f64; EVAL_KEY_LEN],
    pub(super) dx: SVector<f64, STATE_LEN>,
}

/// True if both keys hold the same numbers bit for bit (so −0 ≠ +0, and a NaN never matches).
pub(super) fn same_bits(a: &[f64; EVAL_KEY_LEN], b: &[f64; EVAL_KEY_LEN]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() && !x.is_nan())
}

impl Plant {
    /// The wind only advects the position: `wind_application = "advective"`, and always for
    /// the point mass (3.10).
    pub(super) fn advective(&self) -> bool {
        let p = self.model.params();
        p.wind_application == WindApplication::Advective || p.dynamics == Dynamics::PointMass
    }

    /// The point mass (3.9–3.10): position advected by the wind, velocity from 3.9, the
    /// rest of the state constant (its attitude is set after each step).
    pub(super) fn point_mass_eval(&self, x: &State, wind: Vector3<f64>) -> (SVector<f64, STATE_LEN>, Diagnostics) {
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

    pub(super) fn wind_at(&self, t: f64, x: &State) -> (Vector3<f64>, Vector3<f64>) {
        let p = self.model.params();
        let h_dot = -x.velocity_ned_mps.z;
        let (w_d, w_d_dot) = drift_wind_ned(&p.drift_wind, t, x.altitude_m(), h_dot);
        let (w_g, w_g_dot) = self.gust.sample(t);
        (w_d + w_g, w_d_dot + w_g_dot)
    }

    pub(super) fn eval(&self, t: f64, x: &State) -> Result<(SVector<f64, STATE_LEN>, Diagnostics), PlantError> {
        let (wind, wind_rate) = self.wind_at(t, x);
        self.eval_in_wind(t, x, wind, wind_rate)
    }

    /// Everything [`Plant::eval_in_wind`] depends on besides the model: its cache key.
    pub(super) fn eval_key(&self, x: &State, wind: Vector3<f64>, wind_rate: Vector3<f64>) -> [f64; EVAL_KEY_LEN] {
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

    pub(super) fn eval_in_wind(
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
        let faults = &self.actuator_faults;
        // Once per evaluation: the nominal motor equations unless something fails.
        let any_fault = faults.any();
        let mut deflection = [
            act.effective_deflection_m(x.pulley_angle_rad[LEFT]),
            act.effective_deflection_m(x.pulley_angle_rad[RIGHT]),
        ];
        // A slack line deflects nothing (issue 22).
        for side in [LEFT, RIGHT] {
            if faults.slack[side] {
                deflection[side] = 0.0;
            }
        }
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
                let (di, dw, dth) = if any_fault {
                    motor_derivatives_with_faults(act, faults, side, x, e, f)
                } else {
                    act.motor_derivatives(x.motor_current_a[side], x.pulley_rate_radps[side], e, f)
                };
                let f = if faults.slack[side] { 0.0 } else { f };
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

    pub(super) fn rk4(&self, t: f64, x0: &State, h: f64) -> Result<State, PlantError> {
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
}

/// The motor derivatives of `side` (11.17–11.21) under `faults`: a slack line loads the
/// pulley with no tension; a stuck pulley neither turns nor accelerates (its current still
/// follows the voltage, stalled); an open circuit carries no current and gives no torque;
/// a weak motor gives `torque_factor` of its torque.
fn motor_derivatives_with_faults(
    act: &crate::actuators::ActuatorParams,
    faults: &crate::faults::ActuatorFaults,
    side: usize,
    x: &State,
    supply_v: f64,
    tension_n: f64,
) -> (f64, f64, f64) {
    let tension_n = if faults.slack[side] { 0.0 } else { tension_n };
    let (current_a, rate_radps) = (x.motor_current_a[side], x.pulley_rate_radps[side]);
    if faults.open[side] {
        let dw = (-act.pulley_radius_m * tension_n - act.damping_nms_per_rad * rate_radps) / act.inertia_kg_m2;
        let dth = if faults.stuck[side] { 0.0 } else { rate_radps };
        return (0.0, if faults.stuck[side] { 0.0 } else { dw }, dth);
    }
    let (di, _, _) = act.motor_derivatives(current_a, rate_radps, supply_v, tension_n);
    if faults.stuck[side] {
        return (di, 0.0, 0.0);
    }
    let dw = (-act.pulley_radius_m * tension_n + faults.torque_factor[side] * act.motor_constant * current_a
        - act.damping_nms_per_rad * rate_radps)
        / act.inertia_kg_m2;
    (di, dw, rate_radps)
}
