//! JSON channels for reviewers, beside the postcard bus channels of a log: what
//! Foxglove (or any MCAP tool) plots without knowing postcard.
//!
//! - `/foxglove/location` (`foxglove.LocationFix`, [`LOCATION_LOG_RATE_HZ`]): latitude,
//!   longitude and altitude of C, for the Map panel (the numbers are Titan's; the map
//!   tiles are Earth's).
//! - `/foxglove/tf` (`foxglove.FrameTransforms`, `TRUTH_LOG_RATE_HZ`): frames `canopy` and
//!   `payload` in `titan_ned` (x North, y East, z down), both at the joint C, rotated by
//!   the canopy and payload attitudes (3-2-1 Euler angles → quaternion), for the 3D panel.
//! - `/json` + the topic's name for every bus topic ([`JSON_LOG_RATE_HZ`], at most the
//!   truth rate): the fields of each message as JSON, NaN as `null`. The fsw's outputs
//!   (`/json/fsw/telemetry`, `/json/fsw/actuator`, `/json/fsw/nav`, `/json/fsw/atmosphere`,
//!   `/json/fsw/payload_torque`: estimates, commands, ψ_cmd, δa, voltages, covariance, wind
//!   and density estimates, counters) and what the fsw saw (`/json/plant/gyro`,
//!   `/json/plant/attitude`, `/json/plant/nav_fix`, `/json/plant/air_data`,
//!   `/json/plant/motor`, `/json/plant/wheels`, `/json/plant/tick`: the sensor samples as
//!   sent), so that a stock viewer shows the fsw's inputs beside the truth; the `/bus`
//!   blocks themselves are ours to decode. The payload camera's
//!   `/json/plant/target_observation` carries every message: its rate
//!   (`TARGET_CAMERA_RATE_HZ`) is below the mirrors', and its capture times (the header's,
//!   the latency before the tick it arrives in) are not all on their grid.
//! - The plant truth (`/plant/truth`, JSON already) carries the truth states,
//!   deflections, line tensions, pointing angles and the true wind.
//!
//! Every channel has a JSON Schema: the Foxglove ones follow foxglove's schemas, the
//! others are derived from the message types ([`schema_of`]): every field, its type,
//! fixed array lengths, no other fields.

use interfaces::rates::{is_due, JSON_LOG_RATE_HZ, LOCATION_LOG_RATE_HZ};
use interfaces::BusMessage;
use serde_json::{json, Value as Json};

use crate::log::{LogError, LogWriter};
use crate::review::bus_json;

/// JSON Schema (draft 2020-12) of a value shaped like `sample`: objects with exactly
/// their fields (all required), arrays of their fixed length, numbers that may be `null`
/// (NaN and ±∞ serialize as `null`), booleans, strings.
#[must_use]
pub fn schema_of(sample: &Json) -> Json {
    match sample {
        Json::Object(map) => {
            let props: serde_json::Map<String, Json> = map.iter().map(|(k, v)| (k.clone(), schema_of(v))).collect();
            let required: Vec<Json> = map.keys().map(|k| Json::String(k.clone())).collect();
            json!({"type": "object", "properties": props, "required": required, "additionalProperties": false})
        }
        Json::Array(items) => {
            let item = items.first().map_or_else(|| json!({}), schema_of);
            json!({"type": "array", "items": item, "minItems": items.len(), "maxItems": items.len()})
        }
        Json::Number(_) | Json::Null => json!({"type": ["number", "null"]}),
        Json::Bool(_) => json!({"type": "boolean"}),
        Json::String(_) => json!({"type": "string"}),
    }
}

/// A top-level schema document.
fn document(title: &str, description: &str, body: Json) -> Json {
    let mut doc = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "description": description,
    });
    if let (Json::Object(d), Json::Object(b)) = (&mut doc, body) {
        d.extend(b);
    }
    doc
}

/// JSON Schema of the `/faults/injected` records (`plant::faults::FaultEvent`).
#[must_use]
pub fn fault_event_schema() -> Json {
    use plant::faults::{FaultComponent, FaultEvent, FaultEventKind, FaultKind};
    let sample = FaultEvent {
        time_s: 0.0,
        index: 0,
        component: FaultComponent::NavFix,
        kind: FaultKind::Off,
        event: FaultEventKind::Start,
        parameter: 0.0,
    };
    let mut body = schema_of(&serde_json::to_value(&sample).unwrap_or(Json::Null));
    let names = |v: Vec<&str>| Json::Array(v.into_iter().map(|s| Json::String(s.to_owned())).collect());
    if let Some(props) = body.get_mut("properties") {
        props["component"] = json!({"enum": names(FaultComponent::ALL.iter().map(|c| c.name()).collect())});
        props["event"] = json!({"enum": ["start", "end", "happened"]});
        props["kind"] = json!({"type": "string"});
        props["index"] = json!({"type": "integer", "minimum": 0});
    }
    document(
        "sil.FaultEvent",
        "A start or end of an injected fault (a scenario's [[fault]] table `index`); `parameter` is its value, factor, ticks or probability (0 without one)",
        body,
    )
}

/// JSON Schema of the plant truth records.
#[must_use]
pub fn truth_schema() -> Json {
    let sample = serde_json::to_value(plant::Truth::default()).unwrap_or(Json::Null);
    document(
        "plant::Truth",
        "Truth state of the plant at TRUTH_LOG_RATE_HZ (units in the field names: _m, _mps, _deg, _dps, _rad, _n, _w, _v, _a, _nm, _nms, _radps)",
        schema_of(&sample),
    )
}

/// JSON Schema of the end-of-flight record.
#[must_use]
pub fn end_schema() -> Json {
    let truth = serde_json::to_value(plant::Truth::default()).unwrap_or(Json::Null);
    let td = serde_json::to_value(crate::fold::TouchdownRecord {
        time_s: 0.0,
        position_ned_m: [0.0; 3],
        latitude_deg: 0.0,
        longitude_deg: 0.0,
        alpha_deg: 0.0,
    })
    .unwrap_or(Json::Null);
    document(
        "sil::fold::EndRecord",
        "How the flight ended: the truth after the last step, and the touchdown (null without one)",
        json!({
            "type": "object",
            "properties": {
                "final_truth": schema_of(&truth),
                "touchdown": {"anyOf": [{"type": "null"}, schema_of(&td)]}
            },
            "required": ["final_truth", "touchdown"],
            "additionalProperties": false
        }),
    )
}

fn time_schema() -> Json {
    json!({
        "type": "object",
        "title": "time",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        },
        "required": ["sec", "nsec"]
    })
}

/// Schema of `foxglove.LocationFix` (the fields of foxglove's schema).
#[must_use]
pub fn location_fix_schema() -> Json {
    document(
        "foxglove.LocationFix",
        "A navigation satellite fix for any Global Navigation Satellite System",
        json!({
            "type": "object",
            "properties": {
                "timestamp": time_schema(),
                "frame_id": {"type": "string"},
                "latitude": {"type": "number", "description": "Latitude in degrees"},
                "longitude": {"type": "number", "description": "Longitude in degrees"},
                "altitude": {"type": "number", "description": "Altitude in meters"},
                "position_covariance": {"type": "array", "items": {"type": "number"}, "minItems": 9, "maxItems": 9},
                "position_covariance_type": {"type": "integer", "enum": [0, 1, 2, 3]}
            },
            "required": ["timestamp", "frame_id", "latitude", "longitude", "altitude", "position_covariance", "position_covariance_type"]
        }),
    )
}

/// Schema of `foxglove.FrameTransforms`.
#[must_use]
pub fn frame_transforms_schema() -> Json {
    let xyz = |names: &[&str]| {
        let props: serde_json::Map<String, Json> = names
            .iter()
            .map(|n| ((*n).to_owned(), json!({"type": "number"})))
            .collect();
        json!({"type": "object", "properties": props, "required": names})
    };
    document(
        "foxglove.FrameTransforms",
        "An array of FrameTransform messages",
        json!({
            "type": "object",
            "properties": {
                "transforms": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "title": "foxglove.FrameTransform",
                        "properties": {
                            "timestamp": time_schema(),
                            "parent_frame_id": {"type": "string"},
                            "child_frame_id": {"type": "string"},
                            "translation": xyz(&["x", "y", "z"]),
                            "rotation": xyz(&["x", "y", "z", "w"])
                        },
                        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]
                    }
                }
            },
            "required": ["transforms"]
        }),
    )
}

/// Quaternion [x, y, z, w] of the body → NED rotation of 3-2-1 Euler angles (φ, θ, ψ) in
/// degrees.
#[must_use]
pub fn quaternion_from_euler_deg(euler_deg: [f64; 3]) -> [f64; 4] {
    let [h_phi, h_theta, h_psi] = euler_deg.map(|a| a.to_radians() * 0.5);
    let (sp, cp) = h_phi.sin_cos();
    let (st, ct) = h_theta.sin_cos();
    let (ss, cs) = h_psi.sin_cos();
    [
        sp * ct * cs - cp * st * ss,
        cp * st * cs + sp * ct * ss,
        cp * ct * ss - sp * st * cs,
        cp * ct * cs + sp * st * ss,
    ]
}

fn timestamp(time_us: u64) -> Json {
    json!({"sec": time_us / 1_000_000, "nsec": (time_us % 1_000_000) * 1000})
}

/// The topics mirrored as JSON: every bus topic, in [`interfaces::Topic::ALL`] order.
const MIRRORED: [interfaces::Topic; interfaces::Topic::ALL.len()] = interfaces::Topic::ALL;

/// The JSON mirror channel of `topic`: `/json` + its name (`/json/plant/gyro`).
#[must_use]
pub fn mirror_channel(topic: interfaces::Topic) -> String {
    format!("/json{}", topic.name())
}

/// A message of `topic` with every field at its default, the sample its schema is
/// derived from.
fn default_message(topic: interfaces::Topic) -> BusMessage {
    use interfaces::Topic;
    match topic {
        Topic::Gyro => BusMessage::Gyro(Default::default()),
        Topic::Attitude => BusMessage::Attitude(Default::default()),
        Topic::NavFix => BusMessage::NavFix(Default::default()),
        Topic::AirData => BusMessage::AirData(Default::default()),
        Topic::Motor => BusMessage::Motor(Default::default()),
        Topic::Wheels => BusMessage::Wheels(Default::default()),
        Topic::Tick => BusMessage::Tick(Default::default()),
        Topic::Actuator => BusMessage::Actuator(Default::default()),
        Topic::Telemetry => BusMessage::Telemetry(Default::default()),
        Topic::PayloadTorque => BusMessage::PayloadTorque(Default::default()),
        Topic::Nav => BusMessage::Nav(Default::default()),
        Topic::Atmosphere => BusMessage::Atmosphere(Default::default()),
        Topic::Landing => BusMessage::Landing(Default::default()),
        Topic::TargetObservation => BusMessage::TargetObservation(Default::default()),
        Topic::CameraNav => BusMessage::CameraNav(Default::default()),
    }
}

/// The reviewer channels of one log and their sequence counters.
#[derive(Debug)]
pub struct JsonChannels {
    location: u16,
    tf: u16,
    mirrors: [u16; MIRRORED.len()],
    seq: [u32; MIRRORED.len() + 2],
}

impl JsonChannels {
    /// Add the channels and their schemas to `writer`.
    pub fn register(writer: &mut LogWriter) -> Result<Self, LogError> {
        let location = writer.add_json_channel("/foxglove/location", "foxglove.LocationFix", &location_fix_schema())?;
        let tf = writer.add_json_channel("/foxglove/tf", "foxglove.FrameTransforms", &frame_transforms_schema())?;
        let mut mirrors = [0u16; MIRRORED.len()];
        for (slot, topic) in mirrors.iter_mut().zip(MIRRORED) {
            let sample = default_message(topic);
            let schema = document(
                topic.type_name(),
                &format!(
                    "The fields of {} as JSON, mirrored from {} at JSON_LOG_RATE_HZ (NaN as null)",
                    topic.type_name(),
                    topic.name()
                ),
                schema_of(&bus_json(&sample)),
            );
            *slot = writer.add_json_channel(&mirror_channel(topic), topic.type_name(), &schema)?;
        }
        Ok(Self {
            location,
            tf,
            mirrors,
            seq: [0; MIRRORED.len() + 2],
        })
    }

    fn next_seq(&mut self, i: usize) -> u32 {
        let s = self.seq[i];
        self.seq[i] = s.wrapping_add(1);
        s
    }

    /// Take one bus message: mirrored when it is due at [`JSON_LOG_RATE_HZ`] (a target
    /// observation always).
    pub fn bus(&mut self, writer: &mut LogWriter, msg: &BusMessage) -> Result<(), LogError> {
        let time_us = msg.header().time_us;
        let every = matches!(msg, BusMessage::TargetObservation(_) | BusMessage::CameraNav(_));
        if !every && !is_due(time_us, JSON_LOG_RATE_HZ) {
            return Ok(());
        }
        let Some(i) = MIRRORED.iter().position(|t| *t == msg.topic()) else {
            return Ok(());
        };
        let bytes = serde_json::to_vec(&bus_json(msg)).map_err(|source| writer.json_error(source))?;
        let seq = self.next_seq(i + 2);
        writer.write_json_bytes(self.mirrors[i], time_us, seq, &bytes)
    }

    /// Take one truth sample at `time_us`: the frame transforms, and the location fix when
    /// due at [`LOCATION_LOG_RATE_HZ`].
    pub fn truth(&mut self, writer: &mut LogWriter, time_us: u64, truth: &plant::Truth) -> Result<(), LogError> {
        let p = truth.position_ned_m;
        let transform = |child: &str, euler: [f64; 3]| {
            let q = quaternion_from_euler_deg(euler);
            json!({
                "timestamp": timestamp(time_us),
                "parent_frame_id": "titan_ned",
                "child_frame_id": child,
                "translation": {"x": p[0], "y": p[1], "z": p[2]},
                "rotation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}
            })
        };
        let tf = json!({"transforms": [
            transform("canopy", truth.euler_canopy_deg),
            transform("payload", truth.euler_payload_deg)
        ]});
        let bytes = serde_json::to_vec(&tf).map_err(|source| writer.json_error(source))?;
        let seq = self.next_seq(1);
        writer.write_json_bytes(self.tf, time_us, seq, &bytes)?;
        if is_due(time_us, LOCATION_LOG_RATE_HZ) {
            let fix = json!({
                "timestamp": timestamp(time_us),
                "frame_id": "C",
                "latitude": truth.latitude_deg,
                "longitude": truth.longitude_deg,
                "altitude": truth.altitude_m,
                "position_covariance": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                "position_covariance_type": 0
            });
            let bytes = serde_json::to_vec(&fix).map_err(|source| writer.json_error(source))?;
            let seq = self.next_seq(0);
            writer.write_json_bytes(self.location, time_us, seq, &bytes)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_of_a_yaw_is_about_down() {
        let q = quaternion_from_euler_deg([0.0, 0.0, 90.0]);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q[2] - h).abs() < 1e-12 && (q[3] - h).abs() < 1e-12 && q[0].abs() < 1e-12 && q[1].abs() < 1e-12);
        // Unit norm for any attitude.
        let q = quaternion_from_euler_deg([10.0, -20.0, 135.0]);
        let n: f64 = q.iter().map(|x| x * x).sum();
        assert!((n - 1.0).abs() < 1e-12);
    }

    #[test]
    fn quaternion_rotates_like_the_euler_matrix() {
        // Body x axis of (φ, θ, ψ) = (0, 30°, 0) points North and up: (cos θ, 0, −sin θ).
        let [x, y, z, w] = quaternion_from_euler_deg([0.0, 30.0, 0.0]);
        // First column of the rotation matrix of q.
        let c = [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ];
        let t = 30f64.to_radians();
        assert!((c[0] - t.cos()).abs() < 1e-12 && c[1].abs() < 1e-12 && (c[2] + t.sin()).abs() < 1e-12);
    }

    #[test]
    fn schema_of_fixes_the_shape() {
        let s = schema_of(&json!({"a": [1.0, 2.0], "b": true, "c": {"d": "x"}}));
        assert_eq!(s["properties"]["a"]["minItems"], 2);
        assert_eq!(s["properties"]["b"]["type"], "boolean");
        assert_eq!(s["properties"]["c"]["required"][0], "d");
        assert_eq!(s["additionalProperties"], false);
    }
}
