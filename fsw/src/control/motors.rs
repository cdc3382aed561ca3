//! The two motor voltage loops (thesis §11.2): δa → left/right line deflection (eq. 3.12),
//! pulley-angle reference θ_d = δ/R_m (11.23), and the P law e_a = K·(θ_d − θ) (11.22),
//! saturated at |e_a| ≤ e_a,max, with a small deadband.
//!
//! Signs: index 0 is the left motor, 1 the right; a positive voltage winds the pulley in
//! (θ grows, the line is pulled); δa = δr − δl, so δa > 0 pulls the right line.

use crate::config::ConfigError;
use crate::control::MotorControlParams;

/// Left and right line deflection for an asymmetric deflection (eq. 3.12, δa = δr − δl):
/// δa > 0 pulls the right line, δa < 0 the left one. Index 0 = left, 1 = right.
///
/// ```
/// use fsw::control::split_deflection;
/// assert_eq!(split_deflection(0.05), [0.0, 0.05]);
/// assert_eq!(split_deflection(-0.02), [0.02, 0.0]);
/// ```
#[must_use]
pub fn split_deflection(delta_a_m: f32) -> [f32; 2] {
    if delta_a_m >= 0.0 {
        [0.0, delta_a_m]
    } else {
        [-delta_a_m, 0.0]
    }
}

/// Input of the motor loops for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLoopInput {
    /// \[m\] the shaped δa command.
    pub delta_a_m: f32,
    /// \[rad\] latest measured left, right pulley angle; `None` before the first sample.
    pub pulley_angle_rad: Option<[f32; 2]>,
}

/// Output of the motor loops for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorCommand {
    /// \[m\] desired left, right line deflection.
    pub line_deflection_desired_m: [f32; 2],
    /// \[V\] supply voltage, left and right.
    pub supply_voltage_v: [f32; 2],
}

/// The two P loops (11.22–11.23), one per motor per tick. Stateless: without a pulley
/// measurement (the first ticks) they command 0 V; [`MotorLoops::reset`] has nothing to
/// clear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLoops {
    /// [V/rad] K_control.
    gain_v_per_rad: f32,
    /// \[V\] e_a,max.
    max_supply_voltage_v: f32,
    /// \[m\] R_m.
    pulley_radius_m: f32,
    /// \[rad\] deadband on the angle error.
    deadband_rad: f32,
}

impl MotorLoops {
    /// The loops with their parameters, checked.
    pub fn new(params: &MotorControlParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// [`MotorLoops::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &MotorControlParams) -> Self {
        Self {
            gain_v_per_rad: params.gain_v_per_rad,
            max_supply_voltage_v: params.max_supply_voltage_v,
            pulley_radius_m: params.pulley_radius_m,
            deadband_rad: params.deadband_rad,
        }
    }

    /// Back to the state after `new` (the loops hold no state).
    pub fn reset(&mut self) {}

    /// One tick: the line references and the two supply voltages.
    #[must_use]
    pub fn step(&self, input: &MotorLoopInput) -> MotorCommand {
        let desired = split_deflection(input.delta_a_m);
        let mut volts = [0.0f32; 2];
        if let Some(theta) = input.pulley_angle_rad {
            for ((v, d), th) in volts.iter_mut().zip(desired).zip(theta) {
                let theta_d = d / self.pulley_radius_m;
                let err = theta_d - th;
                let e = if err.abs() < self.deadband_rad {
                    0.0
                } else {
                    self.gain_v_per_rad * err
                };
                let max = self.max_supply_voltage_v;
                *v = if e.is_finite() { e.clamp(-max, max) } else { 0.0 };
            }
        }
        MotorCommand {
            line_deflection_desired_m: desired,
            supply_voltage_v: volts,
        }
    }
}
