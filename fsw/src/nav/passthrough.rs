//! Pass-through: the latest measurements held until the next sample, with the fix
//! staleness bookkeeping. This is the former `MeasuredState`, unchanged for finite
//! samples (the only ones `crate::ingest` lets through); a non-finite sample is now
//! ignored instead of copied.

use interfaces::{AirData, AttitudeSample};

use super::NavEstimate;
use crate::model::ModelState;
use crate::FswInputs;

use crate::math::{all_finite as finite, wrap_pi};

/// `true` when every field of an attitude sample is finite.
pub(crate) fn attitude_finite(a: &AttitudeSample) -> bool {
    finite(&a.euler_canopy_rad)
        && finite(&a.omega_canopy_body_radps)
        && finite(&a.euler_payload_rad)
        && finite(&a.omega_payload_body_radps)
}

/// `true` when the air-data fields the navigator uses are finite.
pub(crate) fn air_finite(a: &AirData) -> bool {
    finite(&[a.airspeed_mps, a.angle_of_attack_rad, a.sideslip_rad])
}

/// [m/s] canopy-body air velocity of P from airspeed, α and β (inverse of thesis 9.46–9.47).
pub(crate) fn air_velocity_body(airspeed_mps: f32, alpha_rad: f32, beta_rad: f32) -> [f32; 3] {
    let (sa, ca) = libm::sincosf(alpha_rad);
    let (sb, cb) = libm::sincosf(beta_rad);
    let v = airspeed_mps;
    [v * ca * cb, v * sb, v * sa * cb]
}

/// State from the latest measurements, with staleness bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    pub(crate) estimate: NavEstimate,
    pub(crate) attitude: Option<AttitudeSample>,
    pub(crate) air: Option<AirData>,
    pub(crate) altitude_m: Option<f32>,
    pub(crate) heading_continuous_rad: f32,
    pub(crate) pulley_angle_rad: Option<[f32; 2]>,
    pub(crate) last_fix_time_us: Option<u64>,
    pub(crate) stale_ticks: u32,
    /// Samples ignored because a field was not finite.
    pub(crate) rejected: u32,
}

impl Measured {
    /// Nothing known yet (all NaN).
    pub(crate) fn new() -> Self {
        Self {
            estimate: NavEstimate::nan(),
            attitude: None,
            air: None,
            altitude_m: None,
            heading_continuous_rad: 0.0,
            pulley_angle_rad: None,
            last_fix_time_us: None,
            stale_ticks: 0,
            rejected: 0,
        }
    }

    /// Take this tick's measurements.
    pub(crate) fn update(&mut self, inputs: &FswInputs, nav_fix_timeout_s: f32) {
        let now_us = inputs.tick.header.time_us;
        if let Some(fix) = &inputs.nav_fix {
            if finite(&fix.position_ned_m) && finite(&fix.velocity_ned_mps) {
                self.estimate.position_ned_m = fix.position_ned_m;
                self.estimate.velocity_ned_mps = fix.velocity_ned_mps;
                self.last_fix_time_us = Some(fix.header.time_us);
                self.altitude_m = Some(-fix.position_ned_m[2]);
            } else {
                self.rejected = self.rejected.saturating_add(1);
            }
        }
        if let Some(att) = &inputs.attitude {
            if attitude_finite(att) {
                let psi = att.euler_canopy_rad[2];
                self.heading_continuous_rad = match &self.attitude {
                    Some(prev) => self.heading_continuous_rad + wrap_pi(psi - prev.euler_canopy_rad[2]),
                    None => psi,
                };
                self.estimate.heading_rad = psi;
                self.attitude = Some(*att);
            } else {
                self.rejected = self.rejected.saturating_add(1);
            }
        }
        if let Some(m) = &inputs.motor {
            if finite(&m.pulley_angle_rad) {
                self.pulley_angle_rad = Some(m.pulley_angle_rad);
            } else {
                self.rejected = self.rejected.saturating_add(1);
            }
        }
        if let Some(air) = &inputs.air_data {
            if air_finite(air) {
                self.estimate.airspeed_mps = air.airspeed_mps;
                self.air = Some(*air);
            } else {
                self.rejected = self.rejected.saturating_add(1);
            }
        }
        let timeout_us = (nav_fix_timeout_s * 1.0e6) as u64;
        let stale = match self.last_fix_time_us {
            Some(t) => now_us.saturating_sub(t) > timeout_us,
            None => true,
        };
        if stale {
            self.stale_ticks = self.stale_ticks.saturating_add(1);
        }
    }

    /// The on-board model state from the latest attitude, air data and fix.
    pub(crate) fn model_state(&self) -> Option<ModelState> {
        let att = self.attitude.as_ref()?;
        let air = self.air.as_ref()?;
        let altitude_m = self.altitude_m?;
        Some(ModelState {
            altitude_m,
            euler_canopy_rad: att.euler_canopy_rad,
            omega_canopy_radps: att.omega_canopy_body_radps,
            euler_payload_rad: att.euler_payload_rad,
            omega_payload_radps: att.omega_payload_body_radps,
            air_velocity_canopy_body_mps: air_velocity_body(
                air.airspeed_mps,
                air.angle_of_attack_rad,
                air.sideslip_rad,
            ),
            heading_continuous_rad: self.heading_continuous_rad,
        })
    }
}
