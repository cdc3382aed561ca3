//! Navigation: the vehicle state known on board.
//!
//! This build takes the state straight from the measurements (thesis' idealised
//! knowledge when the plant runs with perfect sensors); the estimation issue replaces it
//! with a navigation filter.

use crate::{FswConfig, FswInputs};

/// Vehicle state as known on board.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavEstimate {
    /// [m] NED position of C. Invalid: NaN.
    pub position_ned_m: [f32; 3],
    /// [m/s] NED ground velocity of C. Invalid: NaN.
    pub velocity_ned_mps: [f32; 3],
    /// [rad] canopy yaw ψ. Invalid: NaN.
    pub heading_rad: f32,
    /// [m/s] airspeed. Invalid: NaN.
    pub airspeed_mps: f32,
}

/// State from the latest measurements, with staleness bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredState {
    estimate: NavEstimate,
    last_fix_time_us: Option<u64>,
    stale_ticks: u32,
}

impl Default for MeasuredState {
    fn default() -> Self {
        Self::new()
    }
}

impl MeasuredState {
    /// Nothing known yet (all NaN).
    #[must_use]
    pub fn new() -> Self {
        Self {
            estimate: NavEstimate {
                position_ned_m: [f32::NAN; 3],
                velocity_ned_mps: [f32::NAN; 3],
                heading_rad: f32::NAN,
                airspeed_mps: f32::NAN,
            },
            last_fix_time_us: None,
            stale_ticks: 0,
        }
    }

    /// Take this tick's measurements.
    pub fn update(&mut self, inputs: &FswInputs, config: &FswConfig) {
        let now_us = inputs.tick.header.time_us;
        if let Some(fix) = &inputs.nav_fix {
            self.estimate.position_ned_m = fix.position_ned_m;
            self.estimate.velocity_ned_mps = fix.velocity_ned_mps;
            self.last_fix_time_us = Some(fix.header.time_us);
        }
        if let Some(att) = &inputs.attitude {
            self.estimate.heading_rad = att.euler_canopy_rad[2];
        }
        if let Some(air) = &inputs.air_data {
            self.estimate.airspeed_mps = air.airspeed_mps;
        }
        let timeout_us = (config.nav_fix_timeout_s * 1.0e6) as u64;
        let stale = match self.last_fix_time_us {
            Some(t) => now_us.saturating_sub(t) > timeout_us,
            None => true,
        };
        if stale {
            self.stale_ticks = self.stale_ticks.saturating_add(1);
        }
    }

    /// A navigation fix has been received at least once.
    #[must_use]
    pub fn has_fix(&self) -> bool {
        self.last_fix_time_us.is_some()
    }

    /// Ticks counted stale so far.
    #[must_use]
    pub fn stale_ticks(&self) -> u32 {
        self.stale_ticks
    }

    /// Current estimate.
    #[must_use]
    pub fn estimate(&self) -> NavEstimate {
        self.estimate
    }
}
