//! Motor voltage control (thesis §11.2): δa → left/right line deflection (3.12, see the
//! README on 11.1–11.2), pulley-angle reference θ_d = δ/R_m (11.23), and the P law
//! e_a = K·(θ_d − θ) (11.22), saturated at |e_a| ≤ e_a,max, with a small deadband, one
//! loop per motor per tick (100 Hz: 3× the motor's electrical pole at 31 and 71 rad/s, so
//! the discrete loop keeps the continuous loop's ≈ 20 rad/s crossover).

use serde::{Deserialize, Serialize};

use crate::config::{check, ConfigError};

/// Motor-loop parameters (thesis Table 11.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorControlParams {
    /// [V/rad] proportional gain K_control (11.22). Default 3, range (0, 1000].
    pub gain_v_per_rad: f32,
    /// \[V\] supply-voltage limit e_a,max. Default 0.1, range (0, 100].
    pub max_supply_voltage_v: f32,
    /// \[m\] pulley radius R_m as known on board (11.23). Default 0.04775, range (0, 1].
    pub pulley_radius_m: f32,
    /// \[rad\] pulley-angle error below which no voltage is applied (not in the thesis: the
    /// P loop alone rings around its set point, flipping the voltage every tick).
    /// Default 0.004 (0.2 mm of line), range [0, 1].
    pub deadband_rad: f32,
    /// \[Hz\] cut-off of a first-order low-pass on the δa command before the line split
    /// (command shaping: with noisy state estimates the guidance output carries
    /// millimetres of noise that would reverse the motors every tick). 0 = off (the
    /// thesis' loop). Default 0, range [0, 50].
    pub command_cutoff_hz: f32,
    /// \[m\] |δa| below which both lines are held at rest (a neutral zone around zero, so
    /// noise on a near-zero command does not alternate the two motors). Default 0
    /// (off), range [0, 0.05].
    pub neutral_zone_m: f32,
    /// \[m\] half-width h of a play (backlash) operator on the δa command after the
    /// low-pass: the line reference holds until the command leaves ±h around it, then
    /// follows it at distance h. A noise swing smaller than 2h never reverses a motor;
    /// the reference is within h of the command at every tick. 0 = off. Default 0, range
    /// [0, 0.05].
    pub command_hysteresis_m: f32,
}

impl Default for MotorControlParams {
    fn default() -> Self {
        Self {
            gain_v_per_rad: 3.0,
            max_supply_voltage_v: 0.1,
            pulley_radius_m: 0.04775,
            deadband_rad: 0.004,
            command_cutoff_hz: 0.0,
            neutral_zone_m: 0.0,
            command_hysteresis_m: 0.0,
        }
    }
}

impl MotorControlParams {
    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = self.gain_v_per_rad;
        check("fsw.motors.gain_v_per_rad", g, g > 0.0 && g <= 1000.0, "(0, 1000]")?;
        let v = self.max_supply_voltage_v;
        check("fsw.motors.max_supply_voltage_v", v, v > 0.0 && v <= 100.0, "(0, 100]")?;
        let r = self.pulley_radius_m;
        check("fsw.motors.pulley_radius_m", r, r > 0.0 && r <= 1.0, "(0, 1]")?;
        let d = self.deadband_rad;
        check("fsw.motors.deadband_rad", d, (0.0..=1.0).contains(&d), "[0, 1]")?;
        let f = self.command_cutoff_hz;
        check("fsw.motors.command_cutoff_hz", f, (0.0..=50.0).contains(&f), "[0, 50]")?;
        let n = self.neutral_zone_m;
        check("fsw.motors.neutral_zone_m", n, (0.0..=0.05).contains(&n), "[0, 0.05]")?;
        let h = self.command_hysteresis_m;
        check(
            "fsw.motors.command_hysteresis_m",
            h,
            (0.0..=0.05).contains(&h),
            "[0, 0.05]",
        )?;
        Ok(())
    }
}

/// Left and right line deflection for an asymmetric deflection (eq. 3.12, δa = δr − δl):
/// δa > 0 pulls the right line, δa < 0 the left one. Index 0 = left, 1 = right.
#[must_use]
pub fn split_deflection(delta_a_m: f32) -> [f32; 2] {
    if delta_a_m >= 0.0 {
        [0.0, delta_a_m]
    } else {
        [-delta_a_m, 0.0]
    }
}

/// Output of the motor loops for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorCommand {
    /// \[m\] desired left, right line deflection.
    pub line_deflection_desired_m: [f32; 2],
    /// \[V\] supply voltage, left and right.
    pub supply_voltage_v: [f32; 2],
}

/// The two P loops (11.22–11.23). `pulley_angle_rad` is the latest measured pulley
/// angle of each motor; without a measurement the loop commands 0 V.
#[must_use]
pub fn motor_voltages(params: &MotorControlParams, delta_a_m: f32, pulley_angle_rad: Option<[f32; 2]>) -> MotorCommand {
    let desired = split_deflection(delta_a_m);
    let mut volts = [0.0f32; 2];
    if let Some(theta) = pulley_angle_rad {
        for i in 0..2 {
            let theta_d = desired[i] / params.pulley_radius_m;
            let err = theta_d - theta[i];
            let e = if err.abs() < params.deadband_rad {
                0.0
            } else {
                params.gain_v_per_rad * err
            };
            let max = params.max_supply_voltage_v;
            volts[i] = if e.is_finite() { e.clamp(-max, max) } else { 0.0 };
        }
    }
    MotorCommand {
        line_deflection_desired_m: desired,
        supply_voltage_v: volts,
    }
}

/// Command shaping ahead of the motor loops: the optional δa low-pass and neutral zone of
/// [`MotorControlParams`]. Holds the filter state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CommandShaper {
    filtered_m: Option<f32>,
    held_m: Option<f32>,
}

impl CommandShaper {
    /// No command seen yet.
    #[must_use]
    pub const fn new() -> Self {
        Self {
            filtered_m: None,
            held_m: None,
        }
    }

    /// \[m\] the shaped δa for this tick's guidance output `delta_a_m`, ticks `dt_s` apart:
    /// exact first-order low-pass (α = 1 − e^(−2π f_c Δt)) seeded with the first command,
    /// then the play of half-width `command_hysteresis_m`, then zero inside the neutral zone.
    ///
    /// Why (measured on `s_maneuver_nav` / `blast_of_wind_nav`): with 0.1 V of authority
    /// (K = 3 V/rad saturates at 1.6 mm of line error) and a 0.2 mm deadband, any δa
    /// activity of a millimetre reverses a motor. A linear filter alone leaves reversals at
    /// the filter's bandwidth; the play bounds them to swings larger than 2h, at a cost of
    /// at most h of δa (3 mm ≈ 0.1° of heading in the NDI loop; 0.5 mm ≈ 10 m of k1·y in
    /// the PD law). Off (all zero) the output is the input, bit for bit. A non-finite command is ignored (the filter
    /// holds).
    pub fn shape(&mut self, params: &MotorControlParams, delta_a_m: f32, dt_s: f32) -> f32 {
        let y = if params.command_cutoff_hz > 0.0 {
            let alpha = 1.0 - libm::expf(-core::f32::consts::TAU * params.command_cutoff_hz * dt_s);
            let next = match self.filtered_m {
                Some(f) if delta_a_m.is_finite() => f + alpha * (delta_a_m - f),
                Some(f) => f,
                None if delta_a_m.is_finite() => delta_a_m,
                None => 0.0,
            };
            self.filtered_m = Some(next);
            next
        } else {
            delta_a_m
        };
        let y = if params.command_hysteresis_m > 0.0 && y.is_finite() {
            let h = params.command_hysteresis_m;
            let held = match self.held_m {
                Some(r) if y - r > h => y - h,
                Some(r) if r - y > h => y + h,
                Some(r) => r,
                None => y,
            };
            self.held_m = Some(held);
            held
        } else {
            y
        };
        if y.abs() < params.neutral_zone_m {
            0.0
        } else {
            y
        }
    }
}
