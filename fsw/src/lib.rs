//! Flight software of the Titan parafoil: `no_std`, no allocation, `f32`.
//!
//! Shape (one per component, see `shared/CONVENTIONS.md`): a documented, validated
//! [`FswConfig`]; [`Fsw::new`] checks it; [`Fsw::step`] is pure and deterministic — the
//! same inputs and state give the same outputs on every target — and takes its time from
//! the [`interfaces::TickSync`] in the inputs, never from a clock.
//!
//! In this build the guidance commands zero deflection (ballistic flight); the vehicle
//! state is derived straight from the measurements by [`nav::MeasuredState`].
#![no_std]
#![warn(missing_docs)]
#![deny(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

pub mod config;
pub mod ingest;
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
            config: *config,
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
            self.mode = FswMode::Ballistic;
        }
        self.last_tick_time_us = Some(time_us);

        let header = Header { seq: self.seq, time_us };
        self.seq = self.seq.wrapping_add(1);

        // Ballistic guidance: no deflection (the guidance issue replaces this).
        let delta_a_cmd_m = 0.0_f32;
        let actuator = ActuatorCommand {
            header,
            motor_voltage_v: [0.0, 0.0],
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
            messages_accepted: inputs.counters.accepted,
            messages_rejected: inputs.counters.rejected,
            nav_fix_stale_ticks: self.nav.stale_ticks(),
        };
        FswOutputs { actuator, telemetry }
    }
}
