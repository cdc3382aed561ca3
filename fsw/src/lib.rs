//! Flight software of the Titan parafoil: `no_std`, no allocation, `f32`.
//!
//! Shape (one per component, see `shared/CONVENTIONS.md`): a documented, validated
//! [`FswConfig`]; [`Fsw::new`] checks it (or [`FswConfig::validated`], then the infallible
//! [`Fsw::from_valid`], which a flight computer writes straight into a static);
//! [`Fsw::step`] is pure and deterministic — the
//! same inputs and state give the same outputs on every target — and takes its time from
//! the [`interfaces::TickSync`] in the inputs, never from a clock.
//!
//! One tick: the navigation filter ([`nav::Navigator`]) takes the tick's samples (or
//! hands them through in `pass_through` mode, the thesis' "every state known");
//! guidance ([`guidance`]) flies the configured mode on that estimate — zero deflection,
//! the NDI heading law of thesis §10.1 on the on-board model ([`model`]), a constant
//! deflection, or a lateral-wind law; the command is shaped and split into the two motor
//! voltage loops ([`control`]); the payload attitude law ([`attitude`]) computes its
//! torque; the atmosphere estimators ([`estimation`]) update the wind, its forward
//! prediction and the density. Everything goes out as bus messages in [`FswOutputs`].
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

pub use config::{ConfigError, FswConfig, ValidConfig};
pub use ingest::{FswInputs, InputAssembler};

use interfaces::{
    ActuatorCommand, AtmosphereTelemetry, BusMessage, FswMode, FswTelemetry, Header, NavTelemetry, PayloadTorqueCommand,
};

/// Everything the fsw emits in one tick. On an attitude sub-tick of the fast payload loop
/// only `payload_torque` is new; the other fields repeat the last fsw tick's.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FswOutputs {
    /// Command to the actuators, valid for the tick it was computed for.
    pub actuator: ActuatorCommand,
    /// Telemetry of this tick.
    pub telemetry: FswTelemetry,
    /// Payload attitude-control torque (thesis 12.55–12.57), valid for this tick.
    pub payload_torque: PayloadTorqueCommand,
    /// Navigation-filter state and uncertainty of this tick.
    pub nav: NavTelemetry,
    /// Atmosphere estimates of this tick (wind, its forward prediction, density).
    pub atmosphere: AtmosphereTelemetry,
}

impl FswOutputs {
    /// The messages the fsw transmits for this tick, in bus order: the actuator command,
    /// the telemetry and the payload torque every tick; the navigation and atmosphere
    /// telemetry on the ticks due at `NAV_TELEMETRY_RATE_HZ` / `ATMOSPHERE_TELEMETRY_RATE_HZ`
    /// (by the tick's time); on an attitude sub-tick (a time between fsw ticks) the payload
    /// torque alone. Every runner (SIL, PIL firmware) sends exactly these.
    #[must_use]
    pub fn bus_messages(&self) -> [Option<BusMessage>; 5] {
        use interfaces::rates::{is_due, ATMOSPHERE_TELEMETRY_RATE_HZ, FSW_RATE_HZ, NAV_TELEMETRY_RATE_HZ};
        let sub_tick_us = self.payload_torque.header.time_us;
        if !is_due(sub_tick_us, FSW_RATE_HZ) {
            return [
                Some(BusMessage::PayloadTorque(self.payload_torque)),
                None,
                None,
                None,
                None,
            ];
        }
        let time_us = self.telemetry.header.time_us;
        [
            Some(BusMessage::Actuator(self.actuator)),
            Some(BusMessage::Telemetry(self.telemetry)),
            Some(BusMessage::PayloadTorque(self.payload_torque)),
            is_due(time_us, NAV_TELEMETRY_RATE_HZ).then_some(BusMessage::Nav(self.nav)),
            is_due(time_us, ATMOSPHERE_TELEMETRY_RATE_HZ).then_some(BusMessage::Atmosphere(self.atmosphere)),
        ]
    }
}

/// The flight software: configuration and all of its state.
#[derive(Debug, Clone)]
pub struct Fsw {
    config: FswConfig,
    guidance: guidance::Guidance,
    mode: FswMode,
    nav: nav::Navigator,
    atmosphere: estimation::AtmosphereEstimator,
    shaper: control::CommandShaper,
    seq: u32,
    last_tick_time_us: Option<u64>,
    /// The last fsw tick's outputs (repeated, not sent, on attitude sub-ticks).
    last: FswOutputs,
    /// \[m\] r_CP of the on-board geometry, canopy body axes (eq. 9.1).
    r_cp_canopy_body_m: nalgebra::Vector3<f32>,
}

impl Fsw {
    /// Build the flight software from a configuration, checking it first.
    pub fn new(config: &FswConfig) -> Result<Self, ConfigError> {
        Ok(Self::from_valid(config.validated()?))
    }

    /// Build the flight software from a configuration checked beforehand. Infallible, so
    /// that a flight computer can write the state straight into its static storage
    /// (`MaybeUninit::write`) instead of holding copies of it on the start-up stack.
    #[must_use]
    #[inline(always)]
    pub fn from_valid(config: ValidConfig<'_>) -> Self {
        let config = config.get();
        Self {
            config: config.clone(),
            guidance: guidance::Guidance::new(model::OnboardModel::new(&config.vehicle)),
            mode: FswMode::Init,
            nav: nav::Navigator::new(),
            atmosphere: estimation::AtmosphereEstimator::with_checked_params(
                &config.wind_estimation,
                &config.wind_prediction,
                &config.density,
            ),
            shaper: control::CommandShaper::new(),
            seq: 0,
            last_tick_time_us: None,
            last: FswOutputs::default(),
            r_cp_canopy_body_m: model::OnboardModel::new(&config.vehicle).r_cp_m().into(),
        }
    }

    /// Back to the state right after [`Fsw::new`].
    pub fn reset(&mut self) {
        self.mode = FswMode::Init;
        self.nav = nav::Navigator::new();
        self.atmosphere.reset();
        self.shaper = control::CommandShaper::new();
        self.seq = 0;
        self.last_tick_time_us = None;
        self.last = FswOutputs::default();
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
        if !interfaces::rates::is_due(time_us, interfaces::rates::FSW_RATE_HZ) {
            return self.attitude_sub_tick(inputs);
        }
        self.nav.step(inputs, &self.config.nav, self.config.nav_fix_timeout_s);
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
        let delta_a_cmd_m = self.shaper.shape(&self.config.motors, g.delta_a_m, dt_s);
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
        // The lever arm only where the wind is computed (a fix with air data, 10 Hz).
        let wind_due = inputs.nav_fix.is_some() && inputs.air_data.is_some();
        let lever_arm = (wind_due && self.config.wind_estimation.lever_arm_compensation)
            .then(|| self.air_point_velocity_ned_mps())
            .flatten();
        let atmosphere = self.atmosphere.step(inputs, header, lever_arm);
        let nav = self.nav_telemetry(header);
        let payload_torque = self.payload_torque(header);
        self.last = FswOutputs {
            actuator,
            payload_torque,
            telemetry,
            nav,
            atmosphere,
        };
        self.last
    }

    /// An attitude sub-tick of the fast payload loop (a tick time between two fsw ticks):
    /// the gyro sample goes through the low-pass and the attitude propagation, and the
    /// attitude law answers with a new payload torque; nothing else runs. Without
    /// `fast_loop` the law keeps the last fsw tick's torque (the samples are still taken).
    fn attitude_sub_tick(&mut self, inputs: &FswInputs) -> FswOutputs {
        let time_us = inputs.tick.header.time_us;
        if let Some(g) = &inputs.gyro {
            self.nav.push_payload_gyro(g, &self.config.nav);
        }
        let header = Header { seq: self.seq, time_us };
        self.seq = self.seq.wrapping_add(1);
        let mut out = self.last;
        out.payload_torque = if self.config.attitude.fast_loop {
            self.payload_torque(header)
        } else {
            PayloadTorqueCommand {
                header,
                ..self.last.payload_torque
            }
        };
        out
    }

    /// [m/s] velocity of the canopy mass centre P (the air-data point) relative to the joint
    /// C (the fix's point), NED: T_Pᵀ(ω_P × r_CP) from the navigation state's canopy attitude
    /// and rates and the on-board geometry (eq. 9.1); `None` before the state is known.
    fn air_point_velocity_ned_mps(&self) -> Option<[f32; 3]> {
        let m = self.nav.model_state()?;
        let omega = nalgebra::Vector3::from(m.omega_canopy_radps);
        let v = model::rotation_g_to_body(&m.euler_canopy_rad).transpose() * omega.cross(&self.r_cp_canopy_body_m);
        let v = [v.x, v.y, v.z];
        v.iter().all(|x| x.is_finite()).then_some(v)
    }

    /// The payload attitude law on the payload attitude estimate and the low-pass-filtered,
    /// bias-compensated gyro rates; invalid (no torque) when the law is off or either is
    /// unknown.
    fn payload_torque(&self, header: Header) -> PayloadTorqueCommand {
        let params = &self.config.attitude;
        let (Some(euler), Some(rate)) = (self.nav.payload_euler_rad(), self.nav.payload_gyro_filtered_radps()) else {
            return PayloadTorqueCommand {
                header,
                torque_payload_body_nm: [0.0; 3],
                saturated: false,
                valid: false,
            };
        };
        let rate = match params.rate_input {
            attitude::AttitudeRateInput::Filtered => rate,
            attitude::AttitudeRateInput::Gyro => self.nav.payload_gyro_radps().unwrap_or(rate),
        };
        let bias = self.nav.gyro_bias_radps();
        let rate = [rate[0] - bias[0], rate[1] - bias[1], rate[2] - bias[2]];
        let out = attitude::payload_torque_command(params, euler, rate);
        PayloadTorqueCommand {
            header,
            torque_payload_body_nm: out.torque_payload_body_nm,
            saturated: out.saturated,
            valid: out.valid && params.actuator != attitude::AttitudeActuator::None,
        }
    }

    /// The navigation filter's view of this tick, for the bus.
    fn nav_telemetry(&self, header: Header) -> NavTelemetry {
        let mut cov = [f32::NAN; 21];
        if let Some(p) = self.nav.position_velocity_covariance() {
            let mut k = 0;
            for i in 0..6 {
                for j in i..6 {
                    if let Some(c) = cov.get_mut(k) {
                        *c = p[(i, j)];
                    }
                    k += 1;
                }
            }
        }
        let none3 = [f32::NAN; 3];
        NavTelemetry {
            header,
            position_velocity_covariance: cov,
            heading_sigma_rad: self.nav.canopy_euler_sigma_rad()[2],
            euler_payload_est_rad: self.nav.payload_euler_rad().unwrap_or(none3),
            omega_payload_filtered_radps: self.nav.payload_gyro_filtered_radps().unwrap_or(none3),
            gyro_bias_est_radps: self.nav.gyro_bias_radps(),
            filtering: self.nav.mode() == nav::NavMode::Filter,
        }
    }
}
