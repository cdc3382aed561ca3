//! The summary and the figures' data of a recorded flight, from its log alone.

use std::path::Path;

use interfaces::BusMessage;

use crate::fold::{EndRecord, FlightFold};
use crate::log::{self, Damage, LogItem, LogMetadata, END_TOPIC, TRUTH_TOPIC};
use crate::series::Series;
use crate::summary::Summary;

use super::{bad_message, need_meta, recorded_run, stream_fallible, RecordedRun, ReviewError, CONTINUE};

/// A summary computed from a log.
#[derive(Debug, Clone)]
pub struct LogSummary {
    /// The summary (`wall_time_s` = 0: wall time is not recorded).
    pub summary: Summary,
    /// The run's 1 Hz series.
    pub series: Series,
    /// The run's metadata.
    pub meta: LogMetadata,
    /// Where and why the log stopped early; then the summary covers the flight up to
    /// there, ending at the last recorded truth sample, without touchdown.
    pub damage: Option<Damage>,
}

/// The run summary from the log alone: the fold of [`crate::fold`] over the recorded
/// messages, exactly as the run folded them.
pub fn summary_from_log(path: &Path) -> Result<LogSummary, ReviewError> {
    let mut run: Option<RecordedRun> = None;
    let mut fold: Option<FlightFold> = None;
    let mut last_truth: Option<plant::Truth> = None;
    let mut end: Option<EndRecord> = None;
    let stream = stream_fallible(path, |item| {
        match item {
            LogItem::Metadata(name, map) if name == log::METADATA_NAME => {
                let r = recorded_run(path, map)?;
                fold = Some(FlightFold::new(&r.scenario.scenario.plant));
                run = Some(r);
            }
            LogItem::Metadata(..) => {}
            LogItem::Message(m) => {
                need_meta(path, &run)?;
                let Some(fold) = fold.as_mut() else { return CONTINUE };
                if m.bus_topic().is_some() {
                    let msg = log::decode_bus(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?;
                    fold.bus(&msg);
                } else if m.topic == TRUTH_TOPIC {
                    let t: plant::Truth =
                        serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?;
                    fold.truth(&t);
                    last_truth = Some(t);
                } else if m.topic == log::FAULTS_TOPIC {
                    let e: plant::faults::FaultEvent =
                        serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?;
                    fold.fault(&e);
                } else if m.topic == END_TOPIC {
                    end = Some(serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?);
                }
            }
        }
        CONTINUE
    })?;
    let (Some(run), Some(fold)) = (run, fold) else {
        return Err(ReviewError::NotSilLog {
            path: path.to_owned(),
            reason: match &stream.damage {
                Some(d) => format!("no `sil` metadata record before the damage ({d})"),
                None => "no `sil` metadata record".to_owned(),
            },
        });
    };
    let mut damage = stream.damage;
    let end = match end {
        Some(e) => e,
        None => {
            let Some(final_truth) = last_truth else {
                return Err(ReviewError::NotSilLog {
                    path: path.to_owned(),
                    reason: "no truth sample was recorded".to_owned(),
                });
            };
            if damage.is_none() {
                damage = Some(Damage {
                    offset: 0,
                    file_len: 0,
                    reason: "the log has no end-of-flight record".to_owned(),
                    last_time_ns: Some((final_truth.time_s * 1e9) as u64),
                });
            }
            EndRecord {
                final_truth,
                touchdown: None,
            }
        }
    };
    let (summary, series) = fold.finish(&run.meta.scenario_name, run.meta.seed, &end);
    Ok(LogSummary {
        summary,
        series,
        meta: run.meta,
        damage,
    })
}

/// Everything a figure needs from a log, decoded: truth at the truth log rate, every fsw
/// message, the end record and the summary.
#[derive(Debug, Clone)]
pub struct FlightData {
    /// The run's metadata.
    pub meta: LogMetadata,
    /// Plant truth samples, in time order.
    pub truth: Vec<plant::Truth>,
    /// fsw telemetry, every tick.
    pub telemetry: Vec<interfaces::FswTelemetry>,
    /// Actuator commands, every tick.
    pub actuator: Vec<interfaces::ActuatorCommand>,
    /// Navigation telemetry (`NAV_TELEMETRY_RATE_HZ`).
    pub nav: Vec<interfaces::NavTelemetry>,
    /// Atmosphere telemetry (`ATMOSPHERE_TELEMETRY_RATE_HZ`).
    pub atmosphere: Vec<interfaces::AtmosphereTelemetry>,
    /// Landing-planner telemetry (`LANDING_TELEMETRY_RATE_HZ`, mode `landing_site` only).
    pub landing: Vec<interfaces::LandingTelemetry>,
    /// Motor telemetry (pulley angles, currents).
    pub motor: Vec<interfaces::MotorTelemetry>,
    /// The payload camera's target observations (`[plant.target_camera]` only).
    pub target_observations: Vec<interfaces::TargetObservation>,
    /// The fix-bias filter's updates (`[fsw.camera_nav]` only).
    pub camera_nav: Vec<interfaces::CameraNavTelemetry>,
    /// Starts and ends of the injected faults (`/faults/injected`; none without faults).
    pub faults: Vec<plant::faults::FaultEvent>,
    /// The end-of-flight record (`None` for a log cut short).
    pub end: Option<EndRecord>,
    /// The summary computed from the log.
    pub summary: Summary,
    /// Where and why the log stopped early.
    pub damage: Option<Damage>,
}

/// Decode a whole log for figures (see [`FlightData`]).
pub fn load_flight(path: &Path) -> Result<FlightData, ReviewError> {
    let s = summary_from_log(path)?;
    let mut data = FlightData {
        meta: s.meta,
        truth: Vec::new(),
        telemetry: Vec::new(),
        actuator: Vec::new(),
        nav: Vec::new(),
        atmosphere: Vec::new(),
        landing: Vec::new(),
        motor: Vec::new(),
        target_observations: Vec::new(),
        camera_nav: Vec::new(),
        faults: Vec::new(),
        end: None,
        summary: s.summary,
        damage: s.damage,
    };
    stream_fallible(path, |item| {
        let LogItem::Message(m) = item else {
            return CONTINUE;
        };
        {
            if m.bus_topic().is_some() {
                match log::decode_bus(m.data).map_err(|e| bad_message(path, &m, e.to_string()))? {
                    BusMessage::Telemetry(t) => data.telemetry.push(t),
                    BusMessage::Actuator(a) => data.actuator.push(a),
                    BusMessage::Nav(n) => data.nav.push(n),
                    BusMessage::Atmosphere(a) => data.atmosphere.push(a),
                    BusMessage::Landing(l) => data.landing.push(l),
                    BusMessage::Motor(mt) => data.motor.push(mt),
                    BusMessage::TargetObservation(o) => data.target_observations.push(o),
                    BusMessage::CameraNav(c) => data.camera_nav.push(c),
                    _ => {}
                }
            } else if m.topic == log::FAULTS_TOPIC {
                data.faults
                    .push(serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?);
            } else if m.topic == TRUTH_TOPIC {
                data.truth
                    .push(serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?);
            } else if m.topic == END_TOPIC {
                data.end = Some(serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?);
            }
        }
        CONTINUE
    })?;
    Ok(data)
}
