//! `sil export --csv`: every channel of a log as CSV, one file per channel.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde_json::Value as Json;

use crate::log::{self, Damage, LogItem};

use super::diff::{bus_json, flatten_json};
use super::{bad_message, stream_fallible, ReviewError, CONTINUE};

/// What [`export_csv`] wrote.
#[derive(Debug, Clone)]
pub struct ExportReport {
    /// (file, rows) per channel.
    pub files: Vec<(PathBuf, u64)>,
    /// Where and why the log stopped early.
    pub damage: Option<Damage>,
}

/// One CSV file per channel in `dir` (`fsw_telemetry.csv`, `plant_truth.csv`, …): a
/// `time_s` column, then one column per field (`position_ned_m[0]`, …); NaN as an empty
/// cell. No file written is the log itself (by path, `..` and symbolic links resolved,
/// or by device and inode: a hard link) or another channel's file
/// ([`crate::outputs::Inputs`]): such a file is refused before it is opened.
pub fn export_csv(path: &Path, dir: &Path) -> Result<ExportReport, ReviewError> {
    let out_err = |p: &Path, e: &dyn fmt::Display| ReviewError::Output {
        path: p.to_owned(),
        message: e.to_string(),
    };
    let mut guard = crate::outputs::Inputs::new();
    guard.add("the log", path);
    guard.check("--csv", dir).map_err(|e| out_err(dir, &e.reason()))?;
    std::fs::create_dir_all(dir).map_err(|e| out_err(dir, &format!("cannot create the directory: {e}")))?;
    let mut writers: BTreeMap<String, (PathBuf, csv::Writer<std::fs::File>, Vec<String>, u64)> = BTreeMap::new();
    let end = stream_fallible(path, |item| {
        let LogItem::Message(m) = item else {
            return CONTINUE;
        };
        {
            let value = if m.bus_topic().is_some() {
                bus_json(&log::decode_bus(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?)
            } else {
                serde_json::from_slice(m.data).map_err(|e| bad_message(path, &m, e.to_string()))?
            };
            let leaves = flatten_json(&value);
            if !writers.contains_key(m.topic) {
                let name = format!("{}.csv", m.topic.trim_start_matches('/').replace('/', "_"));
                let file = dir.join(name);
                guard.claim("--csv", &file).map_err(|e| out_err(&file, &e.reason()))?;
                let mut w = csv::Writer::from_path(&file).map_err(|e| out_err(&file, &e))?;
                // A record's own `time_s` (a fault event's) is the log time's column.
                let columns: Vec<String> = leaves
                    .iter()
                    .map(|(k, _)| k.clone())
                    .filter(|k| k != "time_s")
                    .collect();
                let mut header = vec!["time_s".to_owned()];
                header.extend(columns.iter().cloned());
                w.write_record(&header).map_err(|e| out_err(&file, &e))?;
                writers.insert(m.topic.to_owned(), (file, w, columns, 0));
            }
            let Some((file, w, columns, rows)) = writers.get_mut(m.topic) else {
                return CONTINUE;
            };
            let by_key: BTreeMap<&str, &Json> = leaves.iter().map(|(k, v)| (k.as_str(), v)).collect();
            let mut record = vec![format!("{}", m.log_time_ns as f64 * 1e-9)];
            for c in columns.iter() {
                record.push(match by_key.get(c.as_str()) {
                    Some(Json::Null) | None => String::new(),
                    Some(Json::String(s)) => s.clone(),
                    Some(v) => v.to_string(),
                });
            }
            w.write_record(&record).map_err(|e| out_err(file, &e))?;
            *rows += 1;
        }
        CONTINUE
    })?;
    let mut files = Vec::new();
    for (_, (file, mut w, _, rows)) in writers {
        w.flush().map_err(|e| out_err(&file, &e))?;
        files.push((file, rows));
    }
    Ok(ExportReport {
        files,
        damage: end.damage,
    })
}
