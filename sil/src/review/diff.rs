//! Comparing recorded and replayed fsw messages: field by field and per signal.

use std::collections::BTreeMap;

use interfaces::{BusMessage, Topic};
use serde_json::Value as Json;

use super::replayer::SignalDiff;

/// The fields of a bus message as JSON (the variant's struct, not the enum wrapper).
#[must_use]
pub fn bus_json(msg: &BusMessage) -> Json {
    match serde_json::to_value(msg) {
        Ok(Json::Object(map)) if map.len() == 1 => map.into_iter().next().map_or(Json::Null, |(_, v)| v),
        Ok(other) => other,
        Err(e) => Json::String(format!("<{e}>")),
    }
}

/// Leaves of a JSON value as (`a.b[2]`, value), in field order.
#[must_use]
pub fn flatten_json(v: &Json) -> Vec<(String, Json)> {
    fn go(v: &Json, prefix: &str, out: &mut Vec<(String, Json)>) {
        match v {
            Json::Object(m) => {
                for (k, v) in m {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    go(v, &key, out);
                }
            }
            Json::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    go(v, &format!("{prefix}[{i}]"), out);
                }
            }
            other => out.push((prefix.to_owned(), other.clone())),
        }
    }
    let mut out = Vec::new();
    go(v, "", &mut out);
    out
}

/// The first field that differs between two messages of the same topic, as
/// (field, recorded, replayed).
pub(super) fn first_field_difference(recorded: &BusMessage, replayed: &BusMessage) -> Option<(String, String, String)> {
    let a = flatten_json(&bus_json(recorded));
    let b = flatten_json(&bus_json(replayed));
    for ((ka, va), (kb, vb)) in a.iter().zip(&b) {
        if ka != kb {
            return Some(("field layout".to_owned(), ka.clone(), kb.clone()));
        }
        if va != vb {
            return Some((ka.clone(), va.to_string(), vb.to_string()));
        }
    }
    None
}

pub(super) fn topic_prefix(topic: Topic) -> &'static str {
    match topic {
        Topic::Actuator => "actuator",
        Topic::Telemetry => "telemetry",
        Topic::PayloadTorque => "payload_torque",
        Topic::Nav => "nav",
        Topic::Atmosphere => "atmosphere",
        Topic::Landing => "landing",
        _ => "message",
    }
}

/// Running per-signal differences of a what-if.
#[derive(Default)]
pub(super) struct DiffTable {
    signals: BTreeMap<String, SignalDiff>,
}

impl DiffTable {
    pub(super) fn add(&mut self, topic: Topic, time_s: f64, recorded: &BusMessage, replayed: &BusMessage) {
        let a = flatten_json(&bus_json(recorded));
        let b = flatten_json(&bus_json(replayed));
        for ((key, va), (_, vb)) in a.iter().zip(&b) {
            if key.starts_with("header") || va == vb {
                continue;
            }
            let d = match (va.as_f64(), vb.as_f64()) {
                (Some(x), Some(y)) => (x - y).abs(),
                _ => 1.0,
            };
            let e = self
                .signals
                .entry(format!("{}.{key}", topic.name()))
                .or_insert_with(|| SignalDiff {
                    signal: format!("{}.{key}", topic.name()),
                    max_abs_diff: 0.0,
                    at_time_s: time_s,
                    samples_differing: 0,
                });
            e.samples_differing += 1;
            if d > e.max_abs_diff || e.max_abs_diff.is_nan() {
                e.max_abs_diff = d;
                e.at_time_s = time_s;
            }
        }
    }

    pub(super) fn sorted(self) -> Vec<SignalDiff> {
        let mut v: Vec<SignalDiff> = self.signals.into_values().collect();
        v.sort_by(|a, b| {
            b.max_abs_diff
                .total_cmp(&a.max_abs_diff)
                .then_with(|| a.signal.cmp(&b.signal))
        });
        v
    }
}
