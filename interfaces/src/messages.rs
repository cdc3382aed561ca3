//! The bus envelope: header, topics, and the one enum that travels in a frame.

use serde::{Deserialize, Serialize};

use crate::{
    ActuatorCommand, AirData, AtmosphereTelemetry, AttitudeSample, CameraNavTelemetry, FswTelemetry, GyroSample,
    LandingTelemetry, MotorTelemetry, NavFix, NavTelemetry, PayloadTorqueCommand, TargetObservation, WheelTelemetry,
};

/// Header carried by every message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Per-topic sequence number, starting at 0 and incremented by one per message.
    pub seq: u32,
    /// \[µs\] Time of validity since release (t = 0), on the lockstep tick grid.
    pub time_us: u64,
}

impl Header {
    /// \[s\] Time of validity as seconds (f64).
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.time_us as f64 * 1e-6
    }
}

/// Tick boundary: the plant sends one per fsw tick, after that tick's sensor messages.
/// The fsw steps once per `TickSync` and takes its time from it (no clock is read).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TickSync {
    /// Header; `time_us` is the time the fsw step is valid for.
    pub header: Header,
    /// fsw tick index since release.
    pub tick: u64,
}

/// Every message that crosses the plant ↔ fsw boundary. New variants go at the end, so
/// the wire tags of the existing ones stay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum BusMessage {
    /// plant → fsw: payload gyro.
    Gyro(GyroSample),
    /// plant → fsw: canopy and payload attitude and rates.
    Attitude(AttitudeSample),
    /// plant → fsw: navigation fix.
    NavFix(NavFix),
    /// plant → fsw: air data.
    AirData(AirData),
    /// plant → fsw: motor/pulley telemetry.
    Motor(MotorTelemetry),
    /// plant → fsw: end of this tick's inputs.
    Tick(TickSync),
    /// fsw → plant: actuator command.
    Actuator(ActuatorCommand),
    /// fsw → ground: flight-software telemetry.
    Telemetry(FswTelemetry),
    /// plant → fsw: reaction-wheel telemetry.
    Wheels(WheelTelemetry),
    /// fsw → plant: payload attitude-control torque.
    PayloadTorque(PayloadTorqueCommand),
    /// fsw → ground: navigation-filter telemetry.
    Nav(NavTelemetry),
    /// fsw → ground: atmosphere-estimation telemetry.
    Atmosphere(AtmosphereTelemetry),
    /// fsw → ground: landing-planner telemetry (mode `landing_site`).
    Landing(LandingTelemetry),
    /// plant → fsw: payload camera's observation of the landing target.
    TargetObservation(TargetObservation),
    /// fsw → ground: the fix-bias filter's update on a target observation.
    CameraNav(CameraNavTelemetry),
}

/// Topic of a message: its stable name in logs and its direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Topic {
    /// `/plant/gyro`
    Gyro,
    /// `/plant/attitude`
    Attitude,
    /// `/plant/nav_fix`
    NavFix,
    /// `/plant/air_data`
    AirData,
    /// `/plant/motor`
    Motor,
    /// `/plant/wheels`
    Wheels,
    /// `/plant/tick`
    Tick,
    /// `/fsw/actuator`
    Actuator,
    /// `/fsw/telemetry`
    Telemetry,
    /// `/fsw/payload_torque`
    PayloadTorque,
    /// `/fsw/nav`
    Nav,
    /// `/fsw/atmosphere`
    Atmosphere,
    /// `/fsw/landing`
    Landing,
    /// `/plant/target_observation` (last, so that the index of every other topic in
    /// [`Topic::ALL`], which logs record, stays)
    TargetObservation,
    /// `/fsw/camera_nav`
    CameraNav,
}

impl Topic {
    /// All topics, in a fixed order.
    pub const ALL: [Topic; 15] = [
        Topic::Gyro,
        Topic::Attitude,
        Topic::NavFix,
        Topic::AirData,
        Topic::Motor,
        Topic::Wheels,
        Topic::Tick,
        Topic::Actuator,
        Topic::Telemetry,
        Topic::PayloadTorque,
        Topic::Nav,
        Topic::Atmosphere,
        Topic::Landing,
        Topic::TargetObservation,
        Topic::CameraNav,
    ];

    /// Stable log channel name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Topic::Gyro => "/plant/gyro",
            Topic::Attitude => "/plant/attitude",
            Topic::NavFix => "/plant/nav_fix",
            Topic::AirData => "/plant/air_data",
            Topic::Motor => "/plant/motor",
            Topic::Wheels => "/plant/wheels",
            Topic::Tick => "/plant/tick",
            Topic::Actuator => "/fsw/actuator",
            Topic::Telemetry => "/fsw/telemetry",
            Topic::PayloadTorque => "/fsw/payload_torque",
            Topic::Nav => "/fsw/nav",
            Topic::Atmosphere => "/fsw/atmosphere",
            Topic::Landing => "/fsw/landing",
            Topic::TargetObservation => "/plant/target_observation",
            Topic::CameraNav => "/fsw/camera_nav",
        }
    }

    /// Whether the flight software sends this topic (`/fsw/...`); the others come from
    /// the plant.
    #[must_use]
    pub const fn from_fsw(self) -> bool {
        matches!(
            self,
            Topic::Actuator
                | Topic::Telemetry
                | Topic::PayloadTorque
                | Topic::Nav
                | Topic::Atmosphere
                | Topic::Landing
                | Topic::CameraNav
        )
    }

    /// Rust type name of the payload (used as the log schema name).
    #[must_use]
    pub const fn type_name(self) -> &'static str {
        match self {
            Topic::Gyro => "interfaces::GyroSample",
            Topic::Attitude => "interfaces::AttitudeSample",
            Topic::NavFix => "interfaces::NavFix",
            Topic::AirData => "interfaces::AirData",
            Topic::Motor => "interfaces::MotorTelemetry",
            Topic::Wheels => "interfaces::WheelTelemetry",
            Topic::Tick => "interfaces::TickSync",
            Topic::Actuator => "interfaces::ActuatorCommand",
            Topic::Telemetry => "interfaces::FswTelemetry",
            Topic::PayloadTorque => "interfaces::PayloadTorqueCommand",
            Topic::Nav => "interfaces::NavTelemetry",
            Topic::Atmosphere => "interfaces::AtmosphereTelemetry",
            Topic::Landing => "interfaces::LandingTelemetry",
            Topic::TargetObservation => "interfaces::TargetObservation",
            Topic::CameraNav => "interfaces::CameraNavTelemetry",
        }
    }
}

impl BusMessage {
    /// Topic of this message.
    #[must_use]
    pub const fn topic(&self) -> Topic {
        match self {
            BusMessage::Gyro(_) => Topic::Gyro,
            BusMessage::Attitude(_) => Topic::Attitude,
            BusMessage::NavFix(_) => Topic::NavFix,
            BusMessage::AirData(_) => Topic::AirData,
            BusMessage::Motor(_) => Topic::Motor,
            BusMessage::Wheels(_) => Topic::Wheels,
            BusMessage::Tick(_) => Topic::Tick,
            BusMessage::Actuator(_) => Topic::Actuator,
            BusMessage::Telemetry(_) => Topic::Telemetry,
            BusMessage::PayloadTorque(_) => Topic::PayloadTorque,
            BusMessage::Nav(_) => Topic::Nav,
            BusMessage::Atmosphere(_) => Topic::Atmosphere,
            BusMessage::Landing(_) => Topic::Landing,
            BusMessage::TargetObservation(_) => Topic::TargetObservation,
            BusMessage::CameraNav(_) => Topic::CameraNav,
        }
    }

    /// Header of this message.
    #[must_use]
    pub const fn header(&self) -> &Header {
        match self {
            BusMessage::Gyro(m) => &m.header,
            BusMessage::Attitude(m) => &m.header,
            BusMessage::NavFix(m) => &m.header,
            BusMessage::AirData(m) => &m.header,
            BusMessage::Motor(m) => &m.header,
            BusMessage::Wheels(m) => &m.header,
            BusMessage::Tick(m) => &m.header,
            BusMessage::Actuator(m) => &m.header,
            BusMessage::Telemetry(m) => &m.header,
            BusMessage::PayloadTorque(m) => &m.header,
            BusMessage::Nav(m) => &m.header,
            BusMessage::Atmosphere(m) => &m.header,
            BusMessage::Landing(m) => &m.header,
            BusMessage::TargetObservation(m) => &m.header,
            BusMessage::CameraNav(m) => &m.header,
        }
    }
}
