//! The writer: bus blocks, chunks ended by flight time (with their message indexes),
//! syncs to the disk, and the bound on what a crash can lose.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use interfaces::Topic;
use mcap::records::{MessageHeader, Metadata};
use serde::Serialize;

use super::canonical::canonicalize_summary;
use super::{
    LogError, LogMetadata, MessageRef, BUS_BLOCK_ENCODING, BUS_BLOCK_SCHEMA_ENCODING, BUS_BLOCK_SCHEMA_NAME, BUS_TOPIC,
    END_SCHEMA_NAME, END_TOPIC, METADATA_NAME, SUMMARY_NAME, TRUTH_SCHEMA_NAME, TRUTH_TOPIC,
};
use crate::bus_block::{BlockBuilder, BLOCK_RECORDS};

/// Records a run into an MCAP file.
pub struct LogWriter {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    bus_channel: u16,
    truth_channel: u16,
    end_channel: u16,
    /// Replayed fsw outputs are recorded (what-if logs).
    replay_records: bool,
    bus_block: BlockBuilder,
    /// Blocks written so far (their `sequence`).
    blocks_written: u32,
    /// Messages of other channels held back until the open block is written:
    /// (channel, log time \[ns\], sequence, bytes).
    deferred: Vec<(u16, u64, u32, Vec<u8>)>,
    scratch: Vec<u8>,
    /// \[ns\] log time of the first message of the open chunk (`None`: no chunk open).
    chunk_start_ns: Option<u64>,
    /// The log file (a second handle on it), synced to the disk by [`LogWriter::flush`].
    sync_file: File,
    /// When the file was last synced to the disk.
    last_sync: std::time::Instant,
}

/// \[ns\] Flight time a chunk spans at most: the writer ends the open chunk (and hands it
/// to the OS) before a message this much later than the chunk's first. What a crash
/// (SIGKILL, a full disk) can take is the open chunk, so this sets the bound of
/// [`CRASH_LOSS_BOUND_S`]. Chosen by flight time, not by size, so that the bound is the
/// same for every scenario; and by log time, so that the file stays a function of the
/// recorded messages alone. 5 s cost 4 % of a `blast_of_wind` log against 4 MiB chunks
/// (2 s would cost 23 %: the bus blocks, which end with their chunk, compress worse
/// when short).
pub const CHUNK_SPAN_NS: u64 = 5_000_000_000;

/// \[s\] The most flight time a `sil run` log can lose when the process dies without
/// finishing it (SIGKILL, power cut after the OS wrote it, a full disk): one chunk span
/// ([`CHUNK_SPAN_NS`], 5 s) plus what the lockstep has handed the recorder thread and it
/// has not written yet (`sil::run`: batches of 0.5 s, four queued, one being written,
/// one being filled: 3 s).
/// The reader also recovers the complete records of the unfinished chunk, so usually less
/// is lost. A power cut can take what the OS had not yet written to the disk as well:
/// the writer syncs the file at most [`SYNC_INTERVAL`] apart.
pub const CRASH_LOSS_BOUND_S: f64 = 8.0;

/// Wall time between two syncs of the log to the disk (`File::sync_data`) at chunk ends.
pub const SYNC_INTERVAL: std::time::Duration = std::time::Duration::from_secs(1);

impl fmt::Debug for LogWriter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LogWriter")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl LogWriter {
    /// Create (or truncate) the log at `path` and write the metadata, schemas and channels.
    pub fn create(path: &Path, meta: &LogMetadata) -> Result<LogWriter, LogError> {
        // Read access too: finish() reads the summary section back to reorder it.
        let file = File::options()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)
            .map_err(|source| LogError::Io {
                path: path.to_owned(),
                action: "creating the log file",
                source,
            })?;
        let wr = |action: &'static str| {
            move |source| LogError::Write {
                path: path.to_owned(),
                action,
                source,
            }
        };
        let options = mcap::WriteOptions::new()
            .profile("")
            .library(format!("titan-sil {}", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            // Message index records after each chunk (the MCAP default): the indexed
            // readers of Foxglove and Lichtblick (`@mcap/core`'s McapIndexedReader)
            // refuse a chunk with messages that has none. Few records are left outside
            // the bus blocks, so they add little (see docs/logs.md).
            .emit_message_indexes(true)
            // Chunks end by flight time ([`CHUNK_SPAN_NS`], `LogWriter::end_chunk_if_due`);
            // this size is only a backstop.
            .chunk_size(Some(4 * 1024 * 1024))
            .compression_level(1)
            // Single-threaded zstd: the output must not depend on the machine.
            .compression_threads(0);
        let sync_file = file.try_clone().map_err(|source| LogError::Io {
            path: path.to_owned(),
            action: "opening the log file for syncing",
            source,
        })?;
        let mut writer = options.create(BufWriter::new(file)).map_err(wr("writing the header"))?;
        writer
            .write_metadata(&Metadata {
                name: METADATA_NAME.to_owned(),
                metadata: meta.to_map(),
            })
            .map_err(wr("writing the run metadata"))?;
        let mut channel_meta = BTreeMap::new();
        channel_meta.insert("schema_version".to_owned(), interfaces::SCHEMA_VERSION.to_string());
        let schema = writer
            .add_schema(
                BUS_BLOCK_SCHEMA_NAME,
                BUS_BLOCK_SCHEMA_ENCODING,
                bus_block_schema_text().as_bytes(),
            )
            .map_err(wr("adding the bus-block schema"))?;
        let bus_channel = writer
            .add_channel(schema, BUS_TOPIC, BUS_BLOCK_ENCODING, &channel_meta)
            .map_err(wr("adding the bus channel"))?;
        let mut log = LogWriter {
            writer,
            path: path.to_owned(),
            bus_channel,
            truth_channel: 0,
            end_channel: 0,
            replay_records: false,
            bus_block: BlockBuilder::default(),
            blocks_written: 0,
            deferred: Vec::new(),
            scratch: Vec::new(),
            chunk_start_ns: None,
            sync_file,
            last_sync: std::time::Instant::now(),
        };
        log.truth_channel = log.add_json_channel(TRUTH_TOPIC, TRUTH_SCHEMA_NAME, &crate::foxglove::truth_schema())?;
        log.end_channel = log.add_json_channel(END_TOPIC, END_SCHEMA_NAME, &crate::foxglove::end_schema())?;
        Ok(log)
    }

    /// The log file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Write a message of a channel other than the bus: now, or after the open block when
    /// bus messages are waiting in it (the block notes where it goes between them).
    fn write(&mut self, channel_id: u16, time_us: u64, seq: u32, data: &[u8]) -> Result<(), LogError> {
        let time_ns = time_us.checked_mul(1000).ok_or_else(|| LogError::TimeOverflow {
            path: self.path.clone(),
            time_us,
        })?;
        self.write_ns(channel_id, time_ns, seq, data)
    }

    fn write_ns(&mut self, channel_id: u16, time_ns: u64, seq: u32, data: &[u8]) -> Result<(), LogError> {
        self.end_chunk_if_due(time_ns)?;
        if self.bus_block.is_empty() {
            self.write_now(channel_id, time_ns, seq, data, "writing a message")
        } else {
            self.bus_block.interleave_here();
            self.deferred.push((channel_id, time_ns, seq, data.to_vec()));
            Ok(())
        }
    }

    fn write_now(
        &mut self,
        channel_id: u16,
        time_ns: u64,
        seq: u32,
        data: &[u8],
        action: &'static str,
    ) -> Result<(), LogError> {
        let header = MessageHeader {
            channel_id,
            sequence: seq,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|source| LogError::Write {
                path: self.path.clone(),
                action,
                source,
            })
    }

    /// End the open chunk when a message at `time_ns` would make it span more than
    /// [`CHUNK_SPAN_NS`] of flight; note the first time of a new one.
    fn end_chunk_if_due(&mut self, time_ns: u64) -> Result<(), LogError> {
        match self.chunk_start_ns {
            Some(start) if time_ns.saturating_sub(start) >= CHUNK_SPAN_NS => {
                self.flush()?;
                self.chunk_start_ns = Some(time_ns);
            }
            Some(_) => {}
            None => self.chunk_start_ns = Some(time_ns),
        }
        Ok(())
    }

    /// Write the open block and the messages held back behind it.
    fn close_blocks(&mut self) -> Result<(), LogError> {
        if !self.bus_block.is_empty() {
            let time_ns = self.bus_block.first_time_ns();
            let mut bytes = core::mem::take(&mut self.scratch);
            self.bus_block.encode(&mut bytes);
            let seq = self.blocks_written;
            let written = self.write_now(self.bus_channel, time_ns, seq, &bytes, "writing a bus block");
            self.scratch = bytes;
            written?;
            self.blocks_written = seq.wrapping_add(1);
            self.bus_block.clear();
        }
        for (channel, time_ns, seq, data) in core::mem::take(&mut self.deferred) {
            self.write_now(channel, time_ns, seq, &data, "writing a message")?;
        }
        Ok(())
    }

    /// Put a postcard body of `topic` (a recorded or a replayed message) into the block.
    fn push_body(&mut self, topic: Topic, body: &[u8], replay: bool) -> Result<(), LogError> {
        // The header is decoded once: for the chunk's span here and for the block.
        let header = BlockBuilder::check(topic, body).map_err(|e| LogError::Encode {
            path: self.path.clone(),
            topic: topic.name(),
            reason: e.to_string(),
        })?;
        self.end_chunk_if_due(header.time_us.saturating_mul(1000))?;
        self.bus_block.push_checked(topic, replay, body, &header);
        if self.bus_block.len() >= BLOCK_RECORDS {
            self.close_blocks()?;
        }
        Ok(())
    }

    /// Record one bus message, as its postcard body (in the open bus block).
    pub fn write_bus(&mut self, msg: &interfaces::BusMessage) -> Result<(), LogError> {
        self.write_body(msg, false)
    }

    fn write_body(&mut self, msg: &interfaces::BusMessage, replay: bool) -> Result<(), LogError> {
        let mut buf = [0u8; interfaces::wire::MAX_MESSAGE_LEN];
        let body = postcard::to_slice(msg, &mut buf).map_err(|e| LogError::Encode {
            path: self.path.clone(),
            topic: msg.topic().name(),
            reason: e.to_string(),
        })?;
        self.push_body(msg.topic(), body, replay)
    }

    /// Record `body`, the postcard body of a bus message of `topic`, as given (its time and
    /// sequence are its header's). `Err` when it has no message header or is too long.
    pub fn write_bus_body(&mut self, topic: Topic, body: &[u8]) -> Result<(), LogError> {
        self.push_body(topic, body, false)
    }

    /// Record, from now on, the fsw outputs [`LogWriter::write_replay_bus`] is given: a
    /// what-if log's outputs replayed with changed parameters, beside the recorded ones.
    /// They go into the bus blocks flagged as replayed; the reader hands them back on
    /// `/replay/fsw/...` topics.
    pub fn record_replayed_outputs(&mut self) {
        self.replay_records = true;
    }

    /// Record a replayed fsw output (see [`LogWriter::record_replayed_outputs`]; ignored
    /// before that call).
    pub fn write_replay_bus(&mut self, msg: &interfaces::BusMessage) -> Result<(), LogError> {
        if !self.replay_records {
            return Ok(());
        }
        self.write_body(msg, true)
    }

    /// Copy a message read from another SIL log into this log (bus, truth and end
    /// messages; messages of other channels are left out).
    pub fn copy_message(&mut self, m: &MessageRef<'_>) -> Result<(), LogError> {
        let channel = match m.bus_topic() {
            Some(t) => return self.push_body(t, m.data, false),
            None if m.topic == TRUTH_TOPIC => self.truth_channel,
            None if m.topic == END_TOPIC => self.end_channel,
            None => return Ok(()),
        };
        self.write_ns(channel, m.log_time_ns, m.sequence, m.data)
    }

    /// Write a metadata record (after the open blocks).
    pub fn write_metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result<(), LogError> {
        self.close_blocks()?;
        self.writer
            .write_metadata(&Metadata {
                name: name.to_owned(),
                metadata,
            })
            .map_err(|source| LogError::Write {
                path: self.path.clone(),
                action: "writing a metadata record",
                source,
            })
    }

    /// Add a JSON channel `topic` with a JSON Schema named `schema_name`; returns its id.
    pub fn add_json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &serde_json::Value,
    ) -> Result<u16, LogError> {
        let wr = |action: &'static str| {
            let path = self.path.clone();
            move |source| LogError::Write { path, action, source }
        };
        let text = serde_json::to_vec(schema).map_err(|source| self.json_error(source))?;
        let schema_id = self
            .writer
            .add_schema(schema_name, "jsonschema", &text)
            .map_err(wr("adding a JSON schema"))?;
        self.writer
            .add_channel(schema_id, topic, "json", &BTreeMap::new())
            .map_err(wr("adding a JSON channel"))
    }

    /// Record JSON `bytes` on a channel of [`LogWriter::add_json_channel`].
    pub fn write_json_bytes(&mut self, channel: u16, time_us: u64, seq: u32, bytes: &[u8]) -> Result<(), LogError> {
        self.write(channel, time_us, seq, bytes)
    }

    /// The error of a value that does not serialize to JSON.
    #[must_use]
    pub fn json_error(&self, source: serde_json::Error) -> LogError {
        LogError::Truth {
            path: self.path.clone(),
            source,
        }
    }

    /// Record the end-of-flight record (once, last) at `time_us`.
    pub fn write_end<T: Serialize + ?Sized>(&mut self, time_us: u64, end: &T) -> Result<(), LogError> {
        let json = serde_json::to_vec(end).map_err(|source| LogError::Truth {
            path: self.path.clone(),
            source,
        })?;
        self.write(self.end_channel, time_us, 0, &json)
    }

    /// Record one plant truth record, as JSON, on [`TRUTH_TOPIC`].
    pub fn write_truth<T: Serialize + ?Sized>(&mut self, time_us: u64, seq: u32, truth: &T) -> Result<(), LogError> {
        let json = serde_json::to_vec(truth).map_err(|source| LogError::Truth {
            path: self.path.clone(),
            source,
        })?;
        self.write(self.truth_channel, time_us, seq, &json)
    }

    /// End the current chunk and hand everything written so far to the OS: a crash of the
    /// process after this loses nothing before it. The file is also synced to the disk
    /// when the last sync is [`SYNC_INTERVAL`] ago (what a power cut would keep).
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.close_blocks()?;
        self.writer.flush().map_err(|source| LogError::Write {
            path: self.path.clone(),
            action: "ending a chunk",
            source,
        })?;
        self.chunk_start_ns = None;
        if self.last_sync.elapsed() >= SYNC_INTERVAL {
            self.sync_file.sync_data().map_err(|source| LogError::Io {
                path: self.path.clone(),
                action: "syncing the log to the disk",
                source,
            })?;
            self.last_sync = std::time::Instant::now();
        }
        Ok(())
    }

    /// Write the run summary as the `summary` metadata record (call once, at the end).
    pub fn write_summary<K, V>(&mut self, entries: impl IntoIterator<Item = (K, V)>) -> Result<(), LogError>
    where
        K: Into<String>,
        V: Into<String>,
    {
        let metadata = entries.into_iter().map(|(k, v)| (k.into(), v.into())).collect();
        self.close_blocks()?;
        self.writer
            .write_metadata(&Metadata {
                name: SUMMARY_NAME.to_owned(),
                metadata,
            })
            .map_err(|source| LogError::Write {
                path: self.path.clone(),
                action: "writing the run summary",
                source,
            })
    }

    /// Finish the file: last chunk, summary section, footer. Without this the file has no
    /// summary (dropping the writer lets mcap finish it, but errors are then lost and the
    /// summary order is not canonical).
    pub fn finish(mut self) -> Result<(), LogError> {
        self.close_blocks()?;
        let path = self.path.clone();
        self.writer.finish().map_err(|source| LogError::Write {
            path: path.clone(),
            action: "writing the summary section",
            source,
        })?;
        let io = |action: &'static str| {
            let path = path.clone();
            move |source| LogError::Io { path, action, source }
        };
        let mut file = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| e.into_error())
            .map_err(io("flushing the log file"))?;
        canonicalize_summary(&mut file).map_err(io("ordering the summary section"))?;
        file.flush().map_err(io("flushing the log file"))
    }
}

/// The schema text of the bus-block channels: the layout and the topic table.
fn bus_block_schema_text() -> String {
    let mut text = format!(
        "Bus blocks, block format {}, interfaces::SCHEMA_VERSION = {}.\n\
         Each message is a block of consecutive bus messages in bus order (layout: \
         sil::bus_block, sil/src/bus_block.rs): u8 format, u32 LE record count R, R topic \
         indices, R body lengths, then per topic (in index order) the bodies XOR-delta coded \
         and byte-plane shuffled. Each body is postcard(interfaces::BusMessage) (decode with \
         postcard::from_bytes::<interfaces::BusMessage>); on the bus it travelled as the \
         frame COBS(body ++ CRC-32 little-endian) ++ 0x00 (interfaces::wire::encode).\n\
         Topic indices:\n",
        crate::bus_block::BLOCK_FORMAT,
        interfaces::SCHEMA_VERSION
    );
    for (i, t) in Topic::ALL.iter().enumerate() {
        text.push_str(&format!("{i} {} {}\n", t.name(), t.type_name()));
    }
    text
}
