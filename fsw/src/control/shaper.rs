//! Command shaping ahead of the motor loops: the optional δa low-pass, play (backlash)
//! operator and neutral zone of [`MotorControlParams`].

use crate::config::ConfigError;
use crate::control::MotorControlParams;

/// Command shaping ahead of the motor loops: the optional δa low-pass and neutral zone of
/// [`MotorControlParams`]. Holds the filter state.
///
/// First step: the low-pass is seeded with the first finite command (no start-up
/// transient), the play with the first filtered value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandShaper {
    /// \[Hz\] low-pass cut-off f_c (0: off).
    cutoff_hz: f32,
    /// \[m\] play half-width h (0: off).
    hysteresis_m: f32,
    /// \[m\] neutral zone (0: off).
    neutral_zone_m: f32,
    filtered_m: Option<f32>,
    held_m: Option<f32>,
}

/// Input of the command shaper for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaperInput {
    /// \[m\] guidance's δa of this tick.
    pub delta_a_m: f32,
    /// \[s\] tick period.
    pub dt_s: f32,
}

impl CommandShaper {
    /// The shaper with its parameters (checked); no command seen yet.
    pub fn new(params: &MotorControlParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::from_checked(params))
    }

    /// [`CommandShaper::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &MotorControlParams) -> Self {
        Self {
            cutoff_hz: params.command_cutoff_hz,
            hysteresis_m: params.command_hysteresis_m,
            neutral_zone_m: params.neutral_zone_m,
            filtered_m: None,
            held_m: None,
        }
    }

    /// Back to the state after `new`: no command seen.
    pub fn reset(&mut self) {
        self.filtered_m = None;
        self.held_m = None;
    }

    /// \[m\] the shaped δa for this tick's guidance output, ticks `dt_s` apart:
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
    pub fn step(&mut self, input: &ShaperInput) -> f32 {
        let ShaperInput { delta_a_m, dt_s } = *input;
        let y = if self.cutoff_hz > 0.0 {
            let alpha = 1.0 - libm::expf(-core::f32::consts::TAU * self.cutoff_hz * dt_s);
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
        let y = if self.hysteresis_m > 0.0 && y.is_finite() {
            let h = self.hysteresis_m;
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
        if y.abs() < self.neutral_zone_m {
            0.0
        } else {
            y
        }
    }
}
