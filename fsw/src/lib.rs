//! Flight software of the Titan parafoil: `no_std`, no allocation, `f32`.
//!
//! **One shape for every component** (see `shared/CONVENTIONS.md`): the navigator
//! ([`nav::Navigator`]), the atmosphere estimators ([`estimation`]: wind, its forward
//! prediction, density), the guidance laws ([`guidance`]: NDI heading, lateral PD, crab,
//! the landing planner),
//! the command shaper and motor loops ([`control`]) and the payload attitude law
//! ([`attitude`]) each own their parameters from `new(&Params) -> Result<Self,
//! ConfigError>` (checked once; a `from_checked` twin for a validated [`FswConfig`]), have
//! an argument-free `reset()`, and a `step` on a named input giving a named output; each
//! states what its first step does.
//!
//! [`Fsw`] holds them and [`Fsw::step`] is one tick as the data flows: ingest (the
//! [`InputAssembler`] has made the [`FswInputs`]; the payload camera's target observations
//! go to the fix-bias filter, [`nav::camera`]) → navigate → estimate the atmosphere →
//! guide → shape and control → point the payload → publish ([`FswOutputs`]). It is pure and
//! deterministic — the same inputs and state give the same outputs on every target — and
//! takes its time from the [`interfaces::TickSync`] in the inputs, never from a clock.
//! [`Fsw::new`] checks the configuration ([`FswConfig::validated`], then the infallible
//! [`Fsw::from_valid`], which a flight computer writes straight into a static).
//!
//! Every runner (the SIL's fsw thread, the Cortex-M4F firmware) drives the fsw through
//! the same [`frame_loop::FrameLoop`]: frames in, one step per tick, the tick's messages
//! out. Shared math and the attitude convention are in [`math`].
#![no_std]
#![warn(missing_docs)]
#![deny(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

pub mod attitude;
pub mod config;
pub mod control;
pub mod estimation;
pub mod frame_loop;
pub mod guidance;
pub mod ingest;
pub mod math;
pub mod model;
pub mod nav;

pub use config::{ConfigError, FswConfig, ValidConfig};
pub use ingest::{FswInputs, InputAssembler};

use interfaces::{
    ActuatorCommand, AtmosphereTelemetry, BusMessage, CameraNavTelemetry, FswMode, FswTelemetry, Header,
    LandingTelemetry, NavTelemetry, PayloadTorqueCommand, TargetObservation,
};

/// Most messages the fsw sends in one tick ([`FswOutputs::bus_messages`]).
pub const MAX_BUS_MESSAGES_PER_TICK: usize = 7;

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
    /// Landing-planner state of this tick (mode `landing_site`; otherwise, or before the
    /// planner has run, the last one with this tick's header).
    pub landing: LandingTelemetry,
    /// What the fix-bias filter made of the target observation taken this tick (`None`
    /// on ticks without one, or with `[fsw.camera_nav]` off).
    pub camera_nav: Option<CameraNavTelemetry>,
}

impl FswOutputs {
    /// The messages the fsw transmits for this tick, in bus order: the actuator command,
    /// the telemetry and the payload torque every tick; the navigation and atmosphere
    /// telemetry on the ticks due at `NAV_TELEMETRY_RATE_HZ` / `ATMOSPHERE_TELEMETRY_RATE_HZ`
    /// (by the tick's time), and in mode `landing_site` the landing telemetry at
    /// `LANDING_TELEMETRY_RATE_HZ`, and the fix-bias filter's update on a tick that took a
    /// target observation; on an attitude sub-tick (a time between fsw ticks) the
    /// payload torque alone. Every runner (SIL, PIL firmware) sends exactly these.
    #[must_use]
    pub fn bus_messages(&self) -> [Option<BusMessage>; MAX_BUS_MESSAGES_PER_TICK] {
        use interfaces::rates::{
            is_due, ATMOSPHERE_TELEMETRY_RATE_HZ, FSW_RATE_HZ, LANDING_TELEMETRY_RATE_HZ, NAV_TELEMETRY_RATE_HZ,
        };
        let sub_tick_us = self.payload_torque.header.time_us;
        if !is_due(sub_tick_us, FSW_RATE_HZ) {
            return [
                Some(BusMessage::PayloadTorque(self.payload_torque)),
                None,
                None,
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
            (self.telemetry.mode == FswMode::LandingSite && is_due(time_us, LANDING_TELEMETRY_RATE_HZ))
                .then_some(BusMessage::Landing(self.landing)),
            self.camera_nav.map(BusMessage::CameraNav),
        ]
    }
}

/// The flight software: its components and the state between ticks.
#[derive(Debug, Clone)]
pub struct Fsw {
    nav: nav::Navigator,
    atmosphere: estimation::AtmosphereEstimator,
    guidance: guidance::Guidance,
    shaper: control::CommandShaper,
    motors: control::MotorLoops,
    attitude: attitude::AttitudeLaw,
    /// The fix-bias filter on the camera's target observations (`[fsw.camera_nav]`).
    camera_nav: nav::camera::FixBiasFilter,
    mode: FswMode,
    seq: u32,
    /// The last fsw tick's outputs (repeated, not sent, on attitude sub-ticks).
    last: FswOutputs,
    /// \[m\] r_CP of the on-board geometry, canopy body axes (eq. 9.1).
    r_cp_canopy_body_m: nalgebra::Vector3<f32>,
    /// The latest target observation taken (fused by `camera_nav` when it is enabled).
    target_observation: Option<TargetObservation>,
    /// Target observations taken since start.
    target_observations: u32,
    /// \[rad\] the payload yaw the attitude law points the camera with
    /// (`[fsw.attitude] point_at_target`: the bearing to the landing target, held near it);
    /// `None` without pointing or before the first navigation estimate.
    pointing_psi_rad: Option<f32>,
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
        let model = model::OnboardModel::new(&config.vehicle);
        Self {
            nav: nav::Navigator::from_checked(&config.nav, config.nav_fix_timeout_s),
            atmosphere: estimation::AtmosphereEstimator::from_checked(
                &config.wind_estimation,
                &config.wind_prediction,
                &config.density,
            ),
            r_cp_canopy_body_m: model.r_cp_m().into(),
            guidance: guidance::Guidance::from_checked(&config.guidance, &config.vehicle),
            shaper: control::CommandShaper::from_checked(&config.motors),
            motors: control::MotorLoops::from_checked(&config.motors),
            attitude: attitude::AttitudeLaw::from_checked(&config.attitude),
            camera_nav: nav::camera::FixBiasFilter::from_checked(
                &config.camera_nav,
                [
                    config.guidance.landing.target_north_m,
                    config.guidance.landing.target_east_m,
                ],
            ),
            mode: FswMode::Init,
            seq: 0,
            last: FswOutputs::default(),
            target_observation: None,
            target_observations: 0,
            pointing_psi_rad: None,
        }
    }

    /// The latest observation of the landing target by the payload camera that ingest took
    /// (`None` before the first). The fix-bias filter fuses it when `[fsw.camera_nav]` is enabled.
    #[must_use]
    pub fn target_observation(&self) -> Option<&TargetObservation> {
        self.target_observation.as_ref()
    }

    /// Target observations taken since start (sound and fresh: [`ingest`]).
    #[must_use]
    pub fn target_observations(&self) -> u32 {
        self.target_observations
    }

    /// Back to the state right after [`Fsw::new`] (the configuration is kept).
    pub fn reset(&mut self) {
        self.nav.reset();
        self.atmosphere.reset();
        self.guidance.reset();
        self.shaper.reset();
        self.motors.reset();
        self.attitude.reset();
        self.camera_nav.reset();
        self.mode = FswMode::Init;
        self.seq = 0;
        self.last = FswOutputs::default();
        self.target_observation = None;
        self.target_observations = 0;
        self.pointing_psi_rad = None;
    }

    /// The header of the next message set (sequence number, time of validity).
    fn next_header(&mut self, time_us: u64) -> Header {
        let header = Header { seq: self.seq, time_us };
        self.seq = self.seq.wrapping_add(1);
        header
    }

    /// One tick, as the data flows: ingest (done: `inputs`) → navigate → estimate the
    /// atmosphere → guide → shape and control → point the payload → publish. On an
    /// attitude sub-tick (a time between fsw ticks) only the fast payload loop runs.
    ///
    /// First step: the navigation state is whatever the inputs carry (NaN where nothing
    /// has arrived yet) and the mode leaves `Init` once a valid navigation fix has been seen.
    pub fn step(&mut self, inputs: &FswInputs) -> FswOutputs {
        if let Some(o) = inputs.target_observation {
            self.target_observation = Some(o);
            self.target_observations = self.target_observations.wrapping_add(1);
        }
        let time_us = inputs.tick.header.time_us;
        if !interfaces::rates::is_due(time_us, interfaces::rates::FSW_RATE_HZ) {
            return self.attitude_sub_tick(inputs);
        }
        let time_s = (time_us as f64 * 1e-6) as f32;
        let dt_s = interfaces::rates::FSW_DT_S as f32;

        // Navigate.
        let nav = self.nav.step(inputs);
        if self.mode == FswMode::Init && nav.has_fix {
            self.mode = self.guidance.params().mode.fsw_mode();
        }
        let header = self.next_header(time_us);

        // The fix's bias from the camera (`[fsw.camera_nav]`): this tick's state kept for
        // the observations captured now, the observation taken this tick fused. Guidance
        // and pointing use the position relative to the target, p̂ − b̂.
        self.camera_nav
            .record(time_us, nav.estimate.position_ned_m, nav.payload.euler_rad);
        let camera_nav = inputs
            .target_observation
            .as_ref()
            .and_then(|o| self.camera_nav.update(header, o));
        let bias_ne_m = self.camera_nav.bias_ne_m();
        let e = &nav.estimate;
        let position_ne_m = [e.position_ned_m[0] - bias_ne_m[0], e.position_ned_m[1] - bias_ne_m[1]];

        // Estimate the atmosphere. The lever arm only where the wind is computed (a fix
        // with air data, 10 Hz).
        let wind_due = inputs.nav_fix.is_some() && inputs.air_data.is_some();
        let atmosphere = self.atmosphere.step(&estimation::AtmosphereInput {
            inputs,
            header,
            air_point_velocity_ned_mps: if wind_due {
                self.air_point_velocity_ned_mps(nav.model_state.as_ref())
            } else {
                None
            },
        });

        // Guide (the landing planner on this tick's atmosphere estimates).
        let g = if self.mode == FswMode::Init {
            guidance::GuidanceOutput::NONE
        } else {
            let e = &nav.estimate;
            self.guidance.step(&guidance::GuidanceInput {
                time_s,
                dt_s,
                state: nav.model_state.as_ref(),
                track: nav.has_fix.then_some(guidance::TrackState {
                    position_ne_m,
                    velocity_ne_mps: [e.velocity_ned_mps[0], e.velocity_ned_mps[1]],
                }),
                atmosphere: Some(&atmosphere),
            })
        };

        // Shape and control.
        let delta_a_cmd_m = self.shaper.step(&control::ShaperInput {
            delta_a_m: g.delta_a_m,
            dt_s,
        });
        let motors = self.motors.step(&control::MotorLoopInput {
            delta_a_m: delta_a_cmd_m,
            pulley_angle_rad: nav.pulley_angles_rad,
        });

        // Point the payload (at the landing target with `point_at_target`, from the
        // estimated position).
        let params = self.attitude.params();
        if params.point_at_target && nav.has_fix {
            let landing = &self.guidance.params().landing;
            self.pointing_psi_rad = attitude::bearing_to_target_rad(
                position_ne_m,
                [landing.target_north_m, landing.target_east_m],
                params.pointing_hold_radius_m,
                self.pointing_psi_rad,
            );
        }
        let payload_torque = self.payload_torque(header, &nav.payload);

        // Publish.
        let e = &nav.estimate;
        self.last = FswOutputs {
            actuator: ActuatorCommand {
                header,
                motor_voltage_v: motors.supply_voltage_v,
                delta_a_m: delta_a_cmd_m,
                delta_s_m: 0.0,
                valid: true,
            },
            telemetry: FswTelemetry {
                header,
                mode: self.mode,
                position_ned_m: e.position_ned_m,
                velocity_ned_mps: e.velocity_ned_mps,
                heading_rad: e.heading_rad,
                airspeed_mps: e.airspeed_mps,
                delta_a_cmd_m,
                delta_a_desired_m: g.delta_a_desired_m,
                heading_cmd_rad: g.heading_cmd_rad,
                yaw_rate_cmd_radps: g.yaw_rate_cmd_radps,
                saturated: g.saturated,
                line_deflection_desired_m: motors.line_deflection_desired_m,
                messages_accepted: inputs.counters.accepted,
                messages_rejected: inputs.counters.rejected,
                nav_fix_stale_ticks: nav.stale_ticks,
            },
            payload_torque,
            nav: self.nav_telemetry(header, &nav.payload),
            atmosphere,
            landing: g.landing.map_or(
                LandingTelemetry {
                    header,
                    ..self.last.landing
                },
                |l| l.telemetry(header),
            ),
            camera_nav,
        };
        self.last
    }

    /// An attitude sub-tick of the fast payload loop (a tick time between two fsw ticks):
    /// the gyro sample goes through the low-pass and the attitude propagation, and the
    /// attitude law answers with a new payload torque; nothing else runs. Without
    /// `fast_loop` the law keeps the last fsw tick's torque (the samples are still taken).
    fn attitude_sub_tick(&mut self, inputs: &FswInputs) -> FswOutputs {
        let payload = match &inputs.gyro {
            Some(g) => self.nav.step_gyro(g),
            None => self.nav.payload_attitude(),
        };
        let header = self.next_header(inputs.tick.header.time_us);
        let mut out = self.last;
        out.payload_torque = if self.attitude.params().fast_loop {
            self.payload_torque(header, &payload)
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
    /// and rates and the on-board geometry (eq. 9.1); `None` before the state is known or
    /// when compensation is off.
    fn air_point_velocity_ned_mps(&self, state: Option<&model::ModelState>) -> Option<[f32; 3]> {
        if !self.atmosphere.lever_arm_compensation() {
            return None;
        }
        let m = state?;
        let omega = nalgebra::Vector3::from(m.omega_canopy_radps);
        let v = math::rotation_g_to_body(&m.euler_canopy_rad).transpose() * omega.cross(&self.r_cp_canopy_body_m);
        let v = [v.x, v.y, v.z];
        math::all_finite(&v).then_some(v)
    }

    /// The payload attitude law's torque for this tick, as a bus message (invalid, no
    /// torque, when the law is off or the payload attitude is not known yet).
    fn payload_torque(&self, header: Header, payload: &nav::PayloadAttitudeEstimate) -> PayloadTorqueCommand {
        let out = self.attitude.step(payload, self.pointing_psi_rad);
        PayloadTorqueCommand {
            header,
            torque_payload_body_nm: out.torque_payload_body_nm,
            saturated: out.saturated,
            psi_desired_rad: out.psi_desired_rad,
            valid: out.valid,
        }
    }

    /// The navigation filter's view of this tick, for the bus (the payload attitude as
    /// this tick's [`nav::NavOutput`] has it).
    fn nav_telemetry(&self, header: Header, payload: &nav::PayloadAttitudeEstimate) -> NavTelemetry {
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
            euler_payload_est_rad: payload.euler_rad.unwrap_or(none3),
            omega_payload_filtered_radps: payload.gyro_filtered_radps.unwrap_or(none3),
            gyro_bias_est_radps: payload.gyro_bias_radps,
            filtering: self.nav.mode() == nav::NavMode::Filter,
            fix_nis: self.nav.fix_nis(),
            samples_rejected: self.nav.rejected_samples(),
        }
    }
}
