//! `sil inspect`: what a log holds, counted twice.
//!
//! - [`topic_counts`]: the harness' own reader ([`crate::log::stream_log`]), the bus
//!   blocks expanded into their topics: the metadata records, the messages of each topic
//!   with their first and last log time, and where the log is damaged.
//! - [`mcap_counts`]: the Rust `mcap` crate's reader, which knows nothing of bus blocks:
//!   the MCAP message records of each channel as stored in the file (`/bus` counts
//!   blocks), the count that Foxglove, Lichtblick and every other MCAP tool see. They are
//!   counted three ways and must agree: a full [`mcap::MessageStream`] over the data
//!   section, the summary's statistics record, and the message index records of the
//!   chunks (when the writer emits them). `tools/mcap-readers/check.sh` compares these
//!   counts with those of the TypeScript (`@mcap/core`) and Python (`mcap`) readers.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;

use serde::Serialize;

use crate::log::{stream_log, Damage, LogError, LogItem};

/// The messages of one topic, as the harness' reader hands them over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct TopicCount {
    /// Messages of the topic.
    pub messages: u64,
    /// \[ns\] smallest log time of the topic.
    pub first_time_ns: u64,
    /// \[ns\] largest log time of the topic.
    pub last_time_ns: u64,
}

/// What the harness' reader finds in a log.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TopicCounts {
    /// Metadata records by name (`sil`, `summary`, …), each a string map (the last
    /// record of a name when there are several).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages per topic, bus blocks expanded into their topics.
    pub topics: BTreeMap<String, TopicCount>,
    /// Where and why reading stopped early (`None` for an intact log).
    pub damage: Option<Damage>,
}

/// Count the messages of every topic with [`stream_log`], without keeping them.
///
/// `Err` when the file cannot be read or is not MCAP at all.
pub fn topic_counts(path: &Path) -> Result<TopicCounts, LogError> {
    let mut counts = TopicCounts::default();
    let end = stream_log(path, |item| {
        match item {
            LogItem::Metadata(name, map) => {
                counts.metadata.insert(name.to_owned(), map.clone());
            }
            LogItem::Message(m) => {
                let t = m.log_time_ns;
                if let Some(c) = counts.topics.get_mut(m.topic) {
                    c.messages += 1;
                    c.first_time_ns = c.first_time_ns.min(t);
                    c.last_time_ns = c.last_time_ns.max(t);
                } else {
                    counts.topics.insert(
                        m.topic.to_owned(),
                        TopicCount {
                            messages: 1,
                            first_time_ns: t,
                            last_time_ns: t,
                        },
                    );
                }
            }
        }
        ControlFlow::Continue(())
    })?;
    counts.damage = end.damage;
    Ok(counts)
}

/// The MCAP message records of one channel topic, counted by the `mcap` crate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct McapChannelCount {
    /// Message records streamed by [`mcap::MessageStream`] (the whole data section).
    pub messages: u64,
    /// The count of the summary's statistics record (`None`: the file has none).
    pub statistics: Option<u64>,
    /// Entries of the chunks' message index records (`None`: no chunk has a message
    /// index for this channel).
    pub message_index: Option<u64>,
}

/// What the `mcap` crate's reader finds in a log.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct McapCounts {
    /// Per channel topic as stored in the file (several channels of one topic add up).
    pub channels: BTreeMap<String, McapChannelCount>,
    /// Chunk index records of the summary (`None`: no summary could be read).
    pub chunks: Option<u64>,
    /// Chunks whose chunk index points at message index records: an indexed reader
    /// (`@mcap/core`'s `McapIndexedReader`, Foxglove, Lichtblick) refuses a chunk
    /// without them that holds messages (a chunk of only schema and channel records,
    /// message times both zero, needs none).
    pub chunks_with_message_indexes: Option<u64>,
    /// Disagreements between the three counts, and where a reader failed; empty for a
    /// sound file.
    pub errors: Vec<String>,
}

impl McapCounts {
    /// The streamed count of each channel topic.
    #[must_use]
    pub fn streamed(&self) -> BTreeMap<&str, u64> {
        self.channels.iter().map(|(t, c)| (t.as_str(), c.messages)).collect()
    }
}

/// Count the MCAP message records of every channel with the `mcap` crate: a full
/// [`mcap::MessageStream`], the summary's statistics and the chunks' message indexes,
/// compared with one another (every disagreement is in [`McapCounts::errors`]).
///
/// `Err` only when the file cannot be read.
pub fn mcap_counts(path: &Path) -> Result<McapCounts, LogError> {
    let bytes = std::fs::read(path).map_err(|source| LogError::Io {
        path: path.to_owned(),
        action: "reading the log file",
        source,
    })?;
    Ok(mcap_counts_of(&bytes))
}

/// [`mcap_counts`] of a file's bytes.
#[must_use]
pub fn mcap_counts_of(bytes: &[u8]) -> McapCounts {
    let mut out = McapCounts::default();
    // The stream: every message record of the data section, by channel id.
    let mut streamed: BTreeMap<u16, (String, u64)> = BTreeMap::new();
    let mut stream_ok = false;
    match mcap::MessageStream::new(bytes) {
        Err(e) => out
            .errors
            .push(format!("the mcap crate's MessageStream cannot open the file: {e}")),
        Ok(stream) => {
            stream_ok = true;
            let mut n = 0u64;
            for m in stream {
                match m {
                    Ok(m) => {
                        n += 1;
                        streamed
                            .entry(m.channel.id)
                            .or_insert_with(|| (m.channel.topic.clone(), 0))
                            .1 += 1;
                    }
                    Err(e) => {
                        stream_ok = false;
                        out.errors.push(format!(
                            "the mcap crate's MessageStream stopped after {n} message records: {e}"
                        ));
                        break;
                    }
                }
            }
        }
    }
    for (topic, n) in streamed.values() {
        out.channels.entry(topic.clone()).or_default().messages += n;
    }

    let summary = match mcap::Summary::read(bytes) {
        Ok(Some(s)) => s,
        Ok(None) => {
            out.errors
                .push("the file has no summary section (no statistics, no chunk indexes)".to_owned());
            return out;
        }
        Err(e) => {
            out.errors
                .push(format!("the mcap crate cannot read the summary section: {e}"));
            return out;
        }
    };
    // Channels declared in the summary but without a message count as 0.
    let topic_of = |id: u16| -> Option<String> {
        summary
            .channels
            .get(&id)
            .map(|c| c.topic.clone())
            .or_else(|| streamed.get(&id).map(|(t, _)| t.clone()))
    };
    for c in summary.channels.values() {
        out.channels.entry(c.topic.clone()).or_default();
    }

    // The statistics record.
    match &summary.stats {
        None => out.errors.push("the summary has no statistics record".to_owned()),
        Some(stats) => {
            for c in out.channels.values_mut() {
                c.statistics = Some(0);
            }
            for (&id, &n) in &stats.channel_message_counts {
                match topic_of(id) {
                    Some(topic) => {
                        let c = out.channels.entry(topic).or_default();
                        c.statistics = Some(c.statistics.unwrap_or(0) + n);
                    }
                    None => out.errors.push(format!(
                        "the statistics count {n} messages on channel {id}, which no channel record declares"
                    )),
                }
            }
            let total: u64 = streamed.values().map(|(_, n)| n).sum();
            if stream_ok && stats.message_count != total {
                out.errors.push(format!(
                    "the statistics count {} messages in all, the stream {total}",
                    stats.message_count
                ));
            }
            if stats.chunk_count as usize != summary.chunk_indexes.len() {
                out.errors.push(format!(
                    "the statistics count {} chunks, the summary has {} chunk indexes",
                    stats.chunk_count,
                    summary.chunk_indexes.len()
                ));
            }
        }
    }

    // The message indexes of the chunks.
    out.chunks = Some(summary.chunk_indexes.len() as u64);
    let mut indexed = 0u64;
    // Chunks without message indexes whose message times are not both zero: `@mcap/core`
    // takes a chunk without message indexes for one without messages only when both
    // times are zero (a chunk of schema and channel records), and refuses any other.
    let mut unplayable = 0u64;
    for (k, index) in summary.chunk_indexes.iter().enumerate() {
        if index.message_index_offsets.is_empty() {
            if index.message_start_time != 0 || index.message_end_time != 0 {
                unplayable += 1;
            }
            continue;
        }
        indexed += 1;
        match summary.read_message_indexes(bytes, index) {
            Ok(entries) => {
                for (channel, list) in entries {
                    let c = out.channels.entry(channel.topic.clone()).or_default();
                    c.message_index = Some(c.message_index.unwrap_or(0) + list.len() as u64);
                }
            }
            Err(e) => out.errors.push(format!(
                "the message indexes of chunk {k} (at byte {}) cannot be read: {e}",
                index.chunk_start_offset
            )),
        }
    }
    out.chunks_with_message_indexes = Some(indexed);
    if indexed > 0 {
        // A chunk with message indexes lists every channel it holds; a channel absent
        // from all of them has none in an indexed chunk.
        for c in out.channels.values_mut() {
            c.message_index.get_or_insert(0);
        }
    }

    // The three counts agree.
    if stream_ok {
        for (topic, c) in &out.channels {
            if let Some(s) = c.statistics.filter(|&s| s != c.messages) {
                out.errors.push(format!(
                    "{topic}: the stream has {} message records, the statistics count {s}",
                    c.messages
                ));
            }
            if unplayable == 0 {
                if let Some(i) = c.message_index.filter(|&i| i != c.messages) {
                    out.errors.push(format!(
                        "{topic}: the stream has {} message records, the message indexes list {i}",
                        c.messages
                    ));
                }
            }
        }
    }
    if unplayable > 0 {
        out.errors.push(format!(
            "{unplayable} of the {} chunks hold messages but no message indexes (Foxglove's indexed reader refuses them)",
            summary.chunk_indexes.len()
        ));
    }
    out
}

/// The whole report of `sil inspect --json`.
#[derive(Debug, Clone, Serialize)]
pub struct InspectReport {
    /// Metadata records by name, each a string map.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages per topic as the harness reads them (bus blocks expanded).
    pub topics: BTreeMap<String, TopicReport>,
    /// MCAP message records per channel topic as stored (`/bus` counts blocks),
    /// streamed by the `mcap` crate.
    pub mcap_channels: BTreeMap<String, u64>,
    /// The `mcap` crate's counts in detail: stream, statistics, message indexes, and
    /// their disagreements.
    pub mcap: McapCounts,
    /// Where and why the harness' reader stopped early (`null` for an intact log).
    pub damage: Option<DamageReport>,
}

/// One topic of [`InspectReport::topics`].
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TopicReport {
    /// Messages of the topic.
    pub messages: u64,
    /// \[s\] first log time.
    pub first_time_s: f64,
    /// \[s\] last log time.
    pub last_time_s: f64,
    /// \[ns\] first log time.
    pub first_time_ns: u64,
    /// \[ns\] last log time.
    pub last_time_ns: u64,
}

/// [`Damage`] for JSON.
#[derive(Debug, Clone, Serialize)]
pub struct DamageReport {
    /// \[bytes\] how far the reader had got.
    pub offset: u64,
    /// \[bytes\] length of the file.
    pub file_len: u64,
    /// What is wrong.
    pub reason: String,
    /// \[ns\] log time of the last message read before the damage.
    pub last_time_ns: Option<u64>,
    /// The whole sentence, as `sil inspect` prints it.
    pub message: String,
}

impl InspectReport {
    /// Both readers' counts of the log at `path`.
    ///
    /// `Err` when the file cannot be read or is not MCAP at all.
    pub fn of(path: &Path) -> Result<InspectReport, LogError> {
        let counts = topic_counts(path)?;
        let mcap = mcap_counts(path)?;
        Ok(InspectReport::new(counts, mcap))
    }

    /// The report of both readers' counts.
    #[must_use]
    pub fn new(counts: TopicCounts, mcap: McapCounts) -> InspectReport {
        InspectReport {
            metadata: counts.metadata,
            topics: counts
                .topics
                .into_iter()
                .map(|(t, c)| {
                    (
                        t,
                        TopicReport {
                            messages: c.messages,
                            first_time_s: c.first_time_ns as f64 * 1e-9,
                            last_time_s: c.last_time_ns as f64 * 1e-9,
                            first_time_ns: c.first_time_ns,
                            last_time_ns: c.last_time_ns,
                        },
                    )
                })
                .collect(),
            mcap_channels: mcap.streamed().into_iter().map(|(t, n)| (t.to_owned(), n)).collect(),
            mcap,
            damage: counts.damage.map(|d| DamageReport {
                offset: d.offset,
                file_len: d.file_len,
                reason: d.reason.clone(),
                last_time_ns: d.last_time_ns,
                message: d.to_string(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_that_are_not_mcap_are_errors_not_panics() {
        let c = mcap_counts_of(b"not an mcap file at all");
        assert!(c.channels.is_empty());
        assert!(!c.errors.is_empty());
        let c = mcap_counts_of(&[]);
        assert!(!c.errors.is_empty());
    }
}
