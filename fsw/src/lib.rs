//! Flight software of the Titan parafoil: `no_std`, no allocation, `f32`.
//!
//! Shape (one per component, see `shared/CONVENTIONS.md`): a documented, validated
//! [`FswConfig`]; [`Fsw::new`] checks it; [`Fsw::step`] is pure and deterministic — the
//! same inputs and state give the same outputs on every target — and takes its time from
//! the [`interfaces::TickSync`] in the inputs, never from a clock.
//!
//! Guidance ([`guidance`]) flies the mode the configuration names: zero deflection, the
//! NDI heading law of thesis §10.1 on the on-board model ([`model`]), or a constant
//! deflection. The vehicle state comes straight from the measurements
//! ([`nav::MeasuredState`]).
#![no_std]
#![warn(missing_docs)]
#![deny(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

pub mod attitude;
pub mod config;
pub mod control;
pub mod estimation;
pub mod guidance;
pub mod ingest;
pub mod model;
pub mod nav;

pub use config::{ConfigError, FswConfig};
pub use ingest::{FswInputs, InputAssembler};

use interfaces::{ActuatorCommand, FswMode, FswTelemetry, Header};

/// Everything the fsw emits in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FswOutputs {
    /// Command to the actuators, valid for the tick it was computed for.
    pub actuator: ActuatorCommand,
    /// Telemetry of this tick.
    pub telemetry: FswTelemetry,
}

/// The flight software: configuration and all of its state.
#[derive(Debug, Clone)]
pub struct Fsw {
    config: FswConfig,
    guidance: guidance::Guidance,
    mode: FswMode,
    nav: nav::MeasuredState,
    seq: u32,
    last_tick_time_us: Option<u64>,
}

impl Fsw {
    /// Build the flight software from a configuration, checking it first.
    pub fn new(config: &FswConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config: config.clone(),
            guidance: guidance::Guidance::new(model::OnboardModel::new(&config.vehicle)),
            mode: FswMode::Init,
            nav: nav::MeasuredState::new(),
            seq: 0,
            last_tick_time_us: None,
        })
    }

    /// Back to the state right after [`Fsw::new`].
    pub fn reset(&mut self) {
        self.mode = FswMode::Init;
        self.nav = nav::MeasuredState::new();
        self.seq = 0;
        self.last_tick_time_us = None;
    }

    /// The configuration in force.
    #[must_use]
    pub fn config(&self) -> &FswConfig {
        &self.config
    }

    /// One tick. First step: the navigation state is whatever the inputs carry (NaN
    /// where nothing has arrived yet) and the mode leaves `Init` once a valid navigation
    /// fix has been seen.
    pub fn step(&mut self, inputs: &FswInputs) -> FswOutputs {
        let time_us = inputs.tick.header.time_us;
        self.nav.update(inputs, &self.config);
        if self.mode == FswMode::Init && self.nav.has_fix() {
            self.mode = match self.config.guidance.mode {
                guidance::GuidanceMode::Ballistic => FswMode::Ballistic,
                guidance::GuidanceMode::HeadingProfile => FswMode::HeadingProfile,
                guidance::GuidanceMode::ConstantDeflection => FswMode::ConstantDeflection,
                guidance::GuidanceMode::LateralTrackHold => FswMode::LateralTrackHold,
                guidance::GuidanceMode::CrabTrackHold => FswMode::CrabTrackHold,
            };
        }
        self.last_tick_time_us = Some(time_us);

        let header = Header { seq: self.seq, time_us };
        self.seq = self.seq.wrapping_add(1);

        let time_s = (time_us as f64 * 1e-6) as f32;
        let dt_s = interfaces::rates::FSW_DT_S as f32;
        let g = if self.mode == FswMode::Init {
            self.guidance
                .step(&guidance::GuidanceParams::default(), time_s, dt_s, None, None)
        } else {
            let e = self.nav.estimate();
            let track = self.nav.has_fix().then_some((
                [e.position_ned_m[0], e.position_ned_m[1]],
                [e.velocity_ned_mps[0], e.velocity_ned_mps[1]],
            ));
            self.guidance.step(
                &self.config.guidance,
                time_s,
                dt_s,
                self.nav.model_state().as_ref(),
                track,
            )
        };
        let delta_a_cmd_m = g.delta_a_m;
        let motors = control::motor_voltages(&self.config.motors, delta_a_cmd_m, self.nav.pulley_angles_rad());
        let actuator = ActuatorCommand {
            header,
            motor_voltage_v: motors.supply_voltage_v,
            delta_a_m: delta_a_cmd_m,
            delta_s_m: 0.0,
            valid: true,
        };
        let est = self.nav.estimate();
        let telemetry = FswTelemetry {
            header,
            mode: self.mode,
            position_ned_m: est.position_ned_m,
            velocity_ned_mps: est.velocity_ned_mps,
            heading_rad: est.heading_rad,
            airspeed_mps: est.airspeed_mps,
            delta_a_cmd_m,
            delta_a_desired_m: g.delta_a_desired_m,
            heading_cmd_rad: g.heading_cmd_rad,
            yaw_rate_cmd_radps: g.yaw_rate_cmd_radps,
            saturated: g.saturated,
            line_deflection_desired_m: motors.line_deflection_desired_m,
            messages_accepted: inputs.counters.accepted,
            messages_rejected: inputs.counters.rejected,
            nav_fix_stale_ticks: self.nav.stale_ticks(),
        };
        FswOutputs { actuator, telemetry }
    }
}
