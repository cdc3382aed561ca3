//! Faults of the motors and control lines (thesis ch. 11 actuation), as the plant's
//! equations see them (`plant/src/plant/eval.rs`).

use super::{FaultComponent, FaultKind, FaultSpec};
use crate::actuators::{LEFT, RIGHT};

/// The state of the two motors and lines at one time: what fails, per side
/// (index [`LEFT`], [`RIGHT`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorFaults {
    /// The pulley holds its position (a seized gear): ω = 0, θ constant; the current
    /// still follows the supply voltage (stall).
    pub stuck: [bool; 2],
    /// Open circuit: no current, no motor torque; the line tension back-drives the pulley.
    pub open: [bool; 2],
    /// Motor torque × factor (1: nominal).
    pub torque_factor: [f64; 2],
    /// The line is slack: it deflects nothing and pulls nothing on the pulley.
    pub slack: [bool; 2],
}

impl Default for ActuatorFaults {
    fn default() -> Self {
        Self::NONE
    }
}

impl ActuatorFaults {
    /// No fault.
    pub const NONE: Self = Self {
        stuck: [false; 2],
        open: [false; 2],
        torque_factor: [1.0; 2],
        slack: [false; 2],
    };

    /// Whether anything fails.
    #[must_use]
    pub fn any(&self) -> bool {
        *self != Self::NONE
    }

    /// The actuator faults of `faults` active at `time_s` (the others ignored).
    #[must_use]
    pub fn at(faults: &[FaultSpec], time_s: f64) -> Self {
        let mut a = Self::NONE;
        for f in faults.iter().filter(|f| f.active_at(time_s)) {
            let side = match f.component {
                FaultComponent::MotorLeft | FaultComponent::LineLeft => LEFT,
                FaultComponent::MotorRight | FaultComponent::LineRight => RIGHT,
                _ => continue,
            };
            match f.kind {
                FaultKind::Stuck => a.stuck[side] = true,
                FaultKind::Open => a.open[side] = true,
                FaultKind::Weak => a.torque_factor[side] *= f.factor.unwrap_or(1.0),
                FaultKind::Slack => a.slack[side] = true,
                _ => {}
            }
        }
        a
    }
}
