//! Parameters of the motor voltage loops and the command shaping, `[fsw.motors]`.

use serde::{Deserialize, Serialize};

use interfaces::thesis;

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
            gain_v_per_rad: thesis::PULLEY_CONTROL_GAIN_V_PER_RAD as f32,
            max_supply_voltage_v: thesis::MAX_SUPPLY_VOLTAGE_V as f32,
            pulley_radius_m: thesis::PULLEY_RADIUS_M as f32,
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
