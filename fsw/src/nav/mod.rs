//! Navigation: the vehicle state known on board.
//!
//! This build takes the state straight from the measurements (thesis' idealised
//! knowledge when the plant runs with perfect sensors); the estimation issue replaces it
//! with a navigation filter.

use crate::model::ModelState;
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
    attitude: Option<interfaces::AttitudeSample>,
    air: Option<interfaces::AirData>,
    altitude_m: Option<f32>,
    heading_continuous_rad: f32,
    pulley_angle_rad: Option<[f32; 2]>,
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
            attitude: None,
            air: None,
            altitude_m: None,
            heading_continuous_rad: 0.0,
            pulley_angle_rad: None,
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
            self.altitude_m = Some(-fix.position_ned_m[2]);
        }
        if let Some(att) = &inputs.attitude {
            let psi = att.euler_canopy_rad[2];
            self.heading_continuous_rad = match &self.attitude {
                Some(prev) => self.heading_continuous_rad + crate::guidance::wrap_pi(psi - prev.euler_canopy_rad[2]),
                None => psi,
            };
            self.estimate.heading_rad = psi;
            self.attitude = Some(*att);
        }
        if let Some(m) = &inputs.motor {
            self.pulley_angle_rad = Some(m.pulley_angle_rad);
        }
        if let Some(air) = &inputs.air_data {
            self.estimate.airspeed_mps = air.airspeed_mps;
            self.air = Some(*air);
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

    /// The state the on-board model needs, from the latest attitude, air data and fix
    /// (each held until the next sample); `None` until all three have arrived.
    #[must_use]
    pub fn model_state(&self) -> Option<ModelState> {
        let att = self.attitude.as_ref()?;
        let air = self.air.as_ref()?;
        let altitude_m = self.altitude_m?;
        // Body-axis air velocity of P from airspeed, α and β (inverse of 9.46–9.47).
        let (sa, ca) = libm::sincosf(air.angle_of_attack_rad);
        let (sb, cb) = libm::sincosf(air.sideslip_rad);
        let v = air.airspeed_mps;
        Some(ModelState {
            altitude_m,
            euler_canopy_rad: att.euler_canopy_rad,
            omega_canopy_radps: att.omega_canopy_body_radps,
            euler_payload_rad: att.euler_payload_rad,
            omega_payload_radps: att.omega_payload_body_radps,
            air_velocity_canopy_body_mps: [v * ca * cb, v * sb, v * sa * cb],
            heading_continuous_rad: self.heading_continuous_rad,
        })
    }

    /// [rad] latest measured left, right pulley angle (`None` before the first sample).
    #[must_use]
    pub fn pulley_angles_rad(&self) -> Option<[f32; 2]> {
        self.pulley_angle_rad
    }

    /// Current estimate.
    #[must_use]
    pub fn estimate(&self) -> NavEstimate {
        self.estimate
    }
}
