//! MCAP recording and reading.
//!
//! Layout of a SIL log (log format [`LOG_FORMAT_VERSION`]):
//! - Metadata record `sil` ([`METADATA_NAME`], first record after the header): the run's
//!   [`LogMetadata`] as a string map (scenario name and exact TOML, seed, schema and log
//!   format versions, every rate of `interfaces::rates`, crate versions, git revision,
//!   mode).
//! - Channel [`BUS_TOPIC`] (id 1), message encoding [`BUS_BLOCK_ENCODING`]: every bus
//!   message, as the postcard body of the `interfaces::BusMessage` that crossed the bus,
//!   gathered in blocks of consecutive messages in bus order ([`crate::bus_block`]: XOR
//!   delta and byte-plane shuffle per topic, which halves what zstd leaves of the noisy
//!   sensor samples). The wire frame is `COBS(body ++ CRC-32(body)) ++ 0x00`
//!   (`interfaces::wire::encode`), a function of the body alone. A block's message has
//!   the time of its first record and `sequence` = the block's index.
//! - Channel [`TRUTH_TOPIC`] (id 2): plant truth at `TRUTH_LOG_RATE_HZ` as JSON (exact
//!   f64 round trip), and [`END_TOPIC`] (id 3): one [`crate::fold::EndRecord`] (final
//!   truth, touchdown) as JSON, last.
//! - Metadata record `summary` ([`SUMMARY_NAME`]), written by [`LogWriter::write_summary`]
//!   at the end of the run.
//!
//! The flight is recorded in bus order, tick by tick: the plant's messages of tick k,
//! the fsw's reply, then the truth sample of tick k when one is due. The writer holds
//! every other message back until the block holding the bus messages before it is
//! written; [`stream_log`] expands the blocks and hands every bus message back as a
//! message of its own topic ([`Topic::name`], e.g. `/plant/gyro`), each other message
//! after the bus messages of its time or earlier: the recorded order, and the order the
//! run's summary was folded in ([`crate::fold`]). Bus messages have `log_time =
//! time_us * 1000` ns (simulated time since release) and `sequence` = their header's.
//! The reader still reads log format 2 (one channel per topic, a message per body).
//!
//! Determinism: the same sequence of calls produces a byte-identical file. Nothing reads a
//! clock, maps are `BTreeMap`s, zstd runs single-threaded, and the summary section (whose
//! schema and channel records mcap 0.24 emits in `HashMap` order) is put back into id
//! order by [`LogWriter::finish`].

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use crate::bus_block::{decode_block, BlockBuilder, BlockRecord, BLOCK_RECORDS};
use interfaces::Topic;
use mcap::records::{op, MessageHeader, Metadata, Record};
use mcap::McapError;
use serde::Serialize;

/// Git revision of the build: `git rev-parse HEAD`, `-dirty` when the work tree had
/// changes, `unknown` without git (set by `sil/build.rs`). The dirty flag reflects the
/// work tree when the build script last ran (it reruns when HEAD, the branch ref or the
/// index change).
pub const GIT_REVISION: &str = env!("SIL_GIT_REVISION");

/// Version of the log layout described in the module documentation. 3: the bus
/// messages in blocks on one channel; 2: one channel per topic holding postcard bodies
/// (1 held whole wire frames), truth interleaved in bus order, end record.
pub const LOG_FORMAT_VERSION: u32 = 3;
/// Log formats [`stream_log`] reads and `sil replay` accepts.
pub const READABLE_LOG_FORMATS: [u32; 2] = [2, 3];
/// Channel of the bus blocks.
pub const BUS_TOPIC: &str = "/bus";
/// Message encoding of the bus-block channels ([`crate::bus_block`]).
pub const BUS_BLOCK_ENCODING: &str = "sil-bus-block";
/// Schema name of the bus-block channels.
pub const BUS_BLOCK_SCHEMA_NAME: &str = "sil::bus_block";
/// Schema encoding of the bus-block channels (the schema is a text describing the layout).
pub const BUS_BLOCK_SCHEMA_ENCODING: &str = "sil-bus-block-text";
/// Message encoding of the per-topic bus channels of log format 2: the postcard body.
pub const BUS_ENCODING: &str = "postcard";
/// Channel of the plant truth records.
pub const TRUTH_TOPIC: &str = "/plant/truth";
/// Channel of the end-of-flight record.
pub const END_TOPIC: &str = "/plant/end";
/// Schema name of the end-of-flight channel.
pub const END_SCHEMA_NAME: &str = "sil::fold::EndRecord";
/// Schema name of the truth channel.
pub const TRUTH_SCHEMA_NAME: &str = "plant::Truth";
/// Name of the metadata record holding [`LogMetadata`].
pub const METADATA_NAME: &str = "sil";
/// Name of the metadata record holding the run summary.
pub const SUMMARY_NAME: &str = "summary";
/// Name of the metadata record of a processor-in-the-loop run: the firmware (path,
/// size, CRC-32) and the QEMU version and command line.
pub const PIL_METADATA_NAME: &str = "pil";
/// Name of the metadata record written when a run fails: `reason`.
pub const RUN_ERROR_METADATA_NAME: &str = "run_error";

/// Every constant of [`interfaces::rates`], as (name, value).
#[must_use]
pub fn rates_table() -> Vec<(String, String)> {
    use interfaces::rates::*;
    macro_rules! table {
        ($($name:ident),* $(,)?) => {
            vec![$((stringify!($name).to_owned(), $name.to_string())),*]
        };
    }
    table![
        FSW_RATE_HZ,
        FSW_DT_S,
        FSW_DT_US,
        PLANT_SUBSTEPS_PER_TICK,
        PLANT_RATE_HZ,
        GYRO_RATE_HZ,
        ATTITUDE_FAST_RATE_HZ,
        ATTITUDE_SUBTICKS_PER_TICK,
        ATTITUDE_FAST_DT_US,
        PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK,
        PLANT_FAST_LOOP_RATE_HZ,
        ATTITUDE_RATE_HZ,
        NAV_FIX_RATE_HZ,
        AIR_DATA_RATE_HZ,
        MOTOR_TELEMETRY_RATE_HZ,
        WHEEL_TELEMETRY_RATE_HZ,
        ACTUATOR_COMMAND_RATE_HZ,
        FSW_TELEMETRY_RATE_HZ,
        NAV_TELEMETRY_RATE_HZ,
        ATMOSPHERE_TELEMETRY_RATE_HZ,
        TRUTH_LOG_RATE_HZ,
        JSON_LOG_RATE_HZ,
        LOCATION_LOG_RATE_HZ,
    ]
}

/// Versions of the crates that produced a log. All workspace crates inherit the workspace
/// version (`version.workspace = true`), so interfaces, fsw and plant report the version
/// sil was built with.
#[must_use]
pub fn crate_versions() -> Vec<(String, String)> {
    let v = env!("CARGO_PKG_VERSION");
    ["interfaces", "fsw", "plant", "sil"]
        .iter()
        .map(|c| ((*c).to_owned(), v.to_owned()))
        .collect()
}

/// Description of a run, written as the `sil` metadata record.
///
/// Map keys: `mode`, `scenario.name`, `scenario.source`, `seed`, `schema_version`,
/// `log_format`, `git_revision`, `rate.<NAME>` per rate and `version.<crate>` per crate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMetadata {
    /// Scenario name (`[scenario] name`).
    pub scenario_name: String,
    /// Exact TOML text of the scenario.
    pub scenario_source: String,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// [`interfaces::SCHEMA_VERSION`] of the frames.
    pub schema_version: u32,
    /// [`LOG_FORMAT_VERSION`] of the file.
    pub log_format: u32,
    /// Rates as (name, value); see [`rates_table`].
    pub rates: Vec<(String, String)>,
    /// Crate versions as (crate, version); see [`crate_versions`].
    pub crate_versions: Vec<(String, String)>,
    /// Git revision of the build ([`GIT_REVISION`]).
    pub git_revision: String,
    /// Execution mode, `SIL`.
    pub mode: String,
}

impl LogMetadata {
    /// Metadata of a SIL run of this build: schema version, rates, versions and git
    /// revision filled in.
    #[must_use]
    pub fn new(scenario_name: &str, scenario_source: &str, seed: u64) -> Self {
        Self {
            scenario_name: scenario_name.to_owned(),
            scenario_source: scenario_source.to_owned(),
            seed,
            schema_version: interfaces::SCHEMA_VERSION,
            log_format: LOG_FORMAT_VERSION,
            rates: rates_table(),
            crate_versions: crate_versions(),
            git_revision: GIT_REVISION.to_owned(),
            mode: "SIL".to_owned(),
        }
    }

    /// The string map stored in the log.
    #[must_use]
    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("mode".to_owned(), self.mode.clone());
        m.insert("scenario.name".to_owned(), self.scenario_name.clone());
        m.insert("scenario.source".to_owned(), self.scenario_source.clone());
        m.insert("seed".to_owned(), self.seed.to_string());
        m.insert("schema_version".to_owned(), self.schema_version.to_string());
        m.insert("log_format".to_owned(), self.log_format.to_string());
        m.insert("git_revision".to_owned(), self.git_revision.clone());
        for (k, v) in &self.rates {
            m.insert(format!("rate.{k}"), v.clone());
        }
        for (k, v) in &self.crate_versions {
            m.insert(format!("version.{k}"), v.clone());
        }
        m
    }

    /// Rebuild from the stored map (rates and versions come back sorted by name).
    /// `None` if a required key is missing or `seed`/`schema_version` is not a number.
    #[must_use]
    pub fn from_map(m: &BTreeMap<String, String>) -> Option<Self> {
        let prefixed = |p: &str| -> Vec<(String, String)> {
            m.iter()
                .filter_map(|(k, v)| k.strip_prefix(p).map(|k| (k.to_owned(), v.clone())))
                .collect()
        };
        Some(Self {
            scenario_name: m.get("scenario.name")?.clone(),
            scenario_source: m.get("scenario.source")?.clone(),
            seed: m.get("seed")?.parse().ok()?,
            schema_version: m.get("schema_version")?.parse().ok()?,
            // Logs of format 1 had no such key.
            log_format: m.get("log_format").map_or(Some(1), |v| v.parse().ok())?,
            rates: prefixed("rate."),
            crate_versions: prefixed("version."),
            git_revision: m.get("git_revision")?.clone(),
            mode: m.get("mode")?.clone(),
        })
    }
}

/// Why a log could not be written or read.
#[derive(Debug)]
#[non_exhaustive]
pub enum LogError {
    /// Creating, writing or reading the file failed.
    Io {
        /// The log file.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The cause.
        source: std::io::Error,
    },
    /// The mcap library failed while writing.
    Write {
        /// The log file.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The cause.
        source: McapError,
    },
    /// A truth record could not be serialized to JSON.
    Truth {
        /// The log file.
        path: PathBuf,
        /// The cause.
        source: serde_json::Error,
    },
    /// A bus message could not be encoded (a bug: every message fits `MAX_MESSAGE_LEN`).
    Encode {
        /// The log file.
        path: PathBuf,
        /// Topic of the message.
        topic: &'static str,
        /// Why.
        reason: String,
    },
    /// A time does not fit the log's nanosecond timestamps.
    TimeOverflow {
        /// The log file.
        path: PathBuf,
        /// \[µs\] The time given.
        time_us: u64,
    },
    /// The file is empty.
    Empty {
        /// The log file.
        path: PathBuf,
    },
    /// The file is not an MCAP file, or too damaged to recover anything.
    NotMcap {
        /// The log file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::Io { path, action, source } if is_disk_full(source) => write!(
                f,
                "{}: {action} failed: disk full ({source})\n  = help: free space on that disk or write the log elsewhere; `sil inspect`, `sil summary` and `sil replay` read what was written before",
                path.display()
            ),
            LogError::Io { path, action, source } => write!(
                f,
                "{}: {action} failed: {source}\n  = help: check that the path is right, its directory exists and you may read/write it, and that the disk is not full",
                path.display()
            ),
            LogError::Write { path, action, source } => match source {
                McapError::Io(e) if is_disk_full(e) => write!(
                    f,
                    "{}: writing the MCAP log failed while {action}: disk full ({e})\n  = help: free space on that disk or write the log elsewhere; `sil inspect`, `sil summary` and `sil replay` read what was written before the disk filled",
                    path.display()
                ),
                McapError::Io(e) => write!(
                    f,
                    "{}: writing the MCAP log failed while {action}: {e}\n  = help: check that the disk is not full and the file is writable; `sil inspect`, `sil summary` and `sil replay` read what was written before the failure",
                    path.display()
                ),
                other => write!(
                    f,
                    "{}: writing the MCAP log failed while {action}: {other}\n  = help: `sil inspect`, `sil summary` and `sil replay` read what was written before the failure",
                    path.display()
                ),
            },
            LogError::Truth { path, source } => write!(
                f,
                "{}: the truth record could not be serialized to JSON: {source}\n  = help: the truth record type must serialize to a JSON object (string map keys)",
                path.display()
            ),
            LogError::Encode { path, topic, reason } => write!(
                f,
                "{}: a {topic} message could not be encoded: {reason}\n  = help: this is a bug of the harness; please report it with the scenario",
                path.display()
            ),
            LogError::TimeOverflow { path, time_us } => write!(
                f,
                "{}: time {time_us} µs does not fit a u64 nanosecond log time\n  = help: pass the simulated time since release in µs",
                path.display()
            ),
            LogError::Empty { path } => write!(
                f,
                "{}: the log file is empty (0 bytes)\n  = help: the run stopped before anything was written; run the scenario again",
                path.display()
            ),
            LogError::NotMcap { path, reason } => write!(
                f,
                "{}: not a readable MCAP log: {reason}\n  = help: pass a .mcap file written by the SIL harness",
                path.display()
            ),
        }
    }
}

/// The OS said the disk (or the quota) is full.
fn is_disk_full(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::StorageFull || e.kind() == std::io::ErrorKind::QuotaExceeded
}

impl LogError {
    /// The log could not be written because the disk is full.
    #[must_use]
    pub fn is_disk_full(&self) -> bool {
        match self {
            LogError::Io { source, .. }
            | LogError::Write {
                source: McapError::Io(source),
                ..
            } => is_disk_full(source),
            _ => false,
        }
    }
}

impl std::error::Error for LogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LogError::Io { source, .. } => Some(source),
            LogError::Write { source, .. } => Some(source),
            LogError::Truth { source, .. } => Some(source),
            _ => None,
        }
    }
}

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
            // the bus blocks, so they add little (see the README's log notes).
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

/// `/replay` + the topic's name, for the records of a [`REPLAY_BUS_TOPIC`] block.
fn replay_topic_name(topic: Topic) -> &'static str {
    static NAMES: std::sync::LazyLock<Vec<String>> =
        std::sync::LazyLock::new(|| Topic::ALL.iter().map(|t| format!("/replay{}", t.name())).collect());
    let i = Topic::ALL.iter().position(|t| *t == topic).unwrap_or_default();
    NAMES.get(i).map_or("/replay", String::as_str)
}

/// mcap 0.24 writes the summary's schema and channel records in `HashMap` order (random per
/// process). Sort each run of them by id and recompute the summary CRC; offsets and lengths
/// are unchanged since only the order within each group changes.
fn canonicalize_summary(file: &mut File) -> std::io::Result<()> {
    const MAGIC_LEN: u64 = 8;
    const FOOTER_RECORD_LEN: u64 = 1 + 8 + 20;
    let bad = |what: &str| std::io::Error::other(format!("unexpected MCAP summary layout: {what}"));
    let len = file.seek(SeekFrom::End(0))?;
    if len < MAGIC_LEN * 2 + FOOTER_RECORD_LEN {
        return Err(bad("file too short"));
    }
    let footer_start = len - MAGIC_LEN - FOOTER_RECORD_LEN;
    let mut footer = [0u8; FOOTER_RECORD_LEN as usize];
    file.seek(SeekFrom::Start(footer_start))?;
    file.read_exact(&mut footer)?;
    let le64 = |b: &[u8]| u64::from_le_bytes(b.try_into().unwrap_or([0; 8]));
    if footer[0] != op::FOOTER || le64(&footer[1..9]) != 20 {
        return Err(bad("no footer record"));
    }
    let summary_start = le64(&footer[9..17]);
    let stored_crc = u32::from_le_bytes([footer[25], footer[26], footer[27], footer[28]]);
    if summary_start == 0 {
        return Ok(());
    }
    if summary_start > footer_start {
        return Err(bad("summary start past the footer"));
    }
    // Summary section followed by the footer up to (excluding) its CRC: the CRC'd bytes.
    let mut buf = vec![0u8; (footer_start - summary_start) as usize + 25];
    file.seek(SeekFrom::Start(summary_start))?;
    file.read_exact(&mut buf)?;
    let summary_len = (footer_start - summary_start) as usize;
    if stored_crc != 0 && crc32fast::hash(&buf) != stored_crc {
        return Err(bad("summary CRC mismatch before reordering"));
    }
    // Split the summary section into records and sort runs of schemas / channels by id.
    let mut records: Vec<(u8, &[u8])> = Vec::new();
    let mut pos = 0usize;
    while pos < summary_len {
        if pos + 9 > summary_len {
            return Err(bad("truncated record"));
        }
        let opcode = buf[pos];
        let body_len = usize::try_from(le64(&buf[pos + 1..pos + 9])).map_err(|_| bad("record too long"))?;
        let end = pos
            .checked_add(9 + body_len)
            .filter(|e| *e <= summary_len)
            .ok_or_else(|| bad("record overruns"))?;
        if (opcode == op::SCHEMA || opcode == op::CHANNEL) && body_len < 2 {
            return Err(bad("schema or channel record without id"));
        }
        records.push((opcode, &buf[pos..end]));
        pos = end;
    }
    let id = |r: &[u8]| u16::from_le_bytes([r[9], r[10]]);
    let mut start = 0;
    while start < records.len() {
        let opcode = records[start].0;
        let mut end = start + 1;
        while end < records.len() && records[end].0 == opcode {
            end += 1;
        }
        if opcode == op::SCHEMA || opcode == op::CHANNEL {
            records[start..end].sort_by_key(|(_, r)| id(r));
        }
        start = end;
    }
    let mut out: Vec<u8> = records.iter().flat_map(|(_, r)| r.iter().copied()).collect();
    out.extend_from_slice(&buf[summary_len..]);
    if out == buf {
        return Ok(());
    }
    let crc = if stored_crc == 0 { 0 } else { crc32fast::hash(&out) };
    out.extend_from_slice(&crc.to_le_bytes());
    file.seek(SeekFrom::Start(summary_start))?;
    file.write_all(&out)?;
    Ok(())
}

/// One recorded message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoggedMessage {
    /// Channel topic, e.g. `/plant/gyro` or [`TRUTH_TOPIC`].
    pub topic: String,
    /// \[ns\] Log time (simulated time since release).
    pub log_time_ns: u64,
    /// Sequence number.
    pub sequence: u32,
    /// Message bytes (a postcard body on the bus channels, JSON on the others).
    pub data: Vec<u8>,
}

/// Everything read back from a log.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LogContents {
    /// Metadata records by name (`sil`, `summary`), each a string map.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages sorted by (log time, channel id = channel order); equal keys keep file order.
    pub messages: Vec<LoggedMessage>,
    /// The file is incomplete or damaged: `messages` and `metadata` hold what could be
    /// recovered by reading it from the start up to the damage (see [`LogContents::damage`]).
    pub truncated: bool,
    /// Where and why reading stopped early (`None` for a complete, intact file).
    pub damage: Option<Damage>,
}

/// One message as [`stream_log`] hands it over (borrowed from the reader's buffers).
#[derive(Debug, Clone, Copy)]
pub struct MessageRef<'a> {
    /// Channel topic.
    pub topic: &'a str,
    /// \[ns\] Log time.
    pub log_time_ns: u64,
    /// Sequence number.
    pub sequence: u32,
    /// Message bytes.
    pub data: &'a [u8],
}

impl MessageRef<'_> {
    /// The bus topic of this message's channel, `None` for the truth and other channels.
    #[must_use]
    pub fn bus_topic(&self) -> Option<Topic> {
        Topic::ALL.iter().copied().find(|t| t.name() == self.topic)
    }
}

/// One item of a log, in file order.
#[derive(Debug, Clone, Copy)]
pub enum LogItem<'a> {
    /// A metadata record (name, map).
    Metadata(&'a str, &'a BTreeMap<String, String>),
    /// A message.
    Message(MessageRef<'a>),
}

/// Where and why a log could not be read to its end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Damage {
    /// \[bytes\] how far into the file the reader had got when it stopped (the damaged
    /// record starts at or before this offset).
    pub offset: u64,
    /// \[bytes\] length of the file.
    pub file_len: u64,
    /// What is wrong.
    pub reason: String,
    /// \[ns\] log time of the last message read before the damage.
    pub last_time_ns: Option<u64>,
}

impl fmt::Display for Damage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "reading stopped at byte {} of {} ({:.1} %): {}",
            self.offset,
            self.file_len,
            100.0 * self.offset as f64 / (self.file_len.max(1)) as f64,
            self.reason
        )?;
        match self.last_time_ns {
            Some(t) => write!(f, "; the last intact message is at t = {:.3} s", t as f64 * 1e-9),
            None => write!(f, "; no message precedes the damage"),
        }
    }
}

/// How [`stream_log`] ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StreamEnd {
    /// Messages handed over.
    pub messages: u64,
    /// The callback asked to stop before the end.
    pub stopped_by_caller: bool,
    /// Where and why reading stopped early; `None` when the file was read to its end
    /// magic (or the caller stopped first).
    pub damage: Option<Damage>,
}

/// Largest record the reader accepts: a damaged length field must not make it allocate
/// gigabytes (the writer's chunks hold ≈ 4 MiB).
const RECORD_LENGTH_LIMIT: usize = 256 * 1024 * 1024;

/// Read a log from the start, handing every metadata record and message to `on_item` in
/// file order (for a SIL log: bus order, see the module documentation), one record at
/// a time, without loading the file. Each chunk's CRC is checked before any of its
/// messages is handed over: a damaged chunk yields nothing. A chunk cut short by the end
/// of the file (a run that did not finish writing) yields every message it still holds
/// in full. Reading stops at the first damaged or missing record, and
/// [`StreamEnd::damage`] says where and why. `on_item` returns [`ControlFlow::Break`] to
/// stop early.
///
/// `Err` only when the file cannot be opened or read, or is not MCAP at all.
pub fn stream_log(path: &Path, mut on_item: impl FnMut(LogItem<'_>) -> ControlFlow<()>) -> Result<StreamEnd, LogError> {
    let io = |action: &'static str| {
        move |source| LogError::Io {
            path: path.to_owned(),
            action,
            source,
        }
    };
    let mut file = std::io::BufReader::new(File::open(path).map_err(io("opening the log file"))?);
    let file_len = file
        .get_ref()
        .metadata()
        .map_err(io("reading the log file's size"))?
        .len();
    if file_len == 0 {
        return Err(LogError::Empty { path: path.to_owned() });
    }
    let mut magic = [0u8; 8];
    let n = read_up_to(&mut file, &mut magic).map_err(io("reading the log file"))?;
    if n < mcap::MAGIC.len() || magic != *mcap::MAGIC {
        let reason = if n < mcap::MAGIC.len() && mcap::MAGIC.starts_with(&magic[..n]) {
            format!("only {n} bytes, cut inside the MCAP magic")
        } else {
            "it does not start with the MCAP magic bytes".to_owned()
        };
        return Err(LogError::NotMcap {
            path: path.to_owned(),
            reason,
        });
    }
    let mut walker = Walker {
        channels: BTreeMap::new(),
        end: StreamEnd {
            messages: 0,
            stopped_by_caller: false,
            damage: None,
        },
        last_time_ns: None,
        file_len,
        saw_header: false,
        pending: std::collections::VecDeque::new(),
        points: std::collections::VecDeque::new(),
        released: 0,
        arena: Vec::new(),
        decoded: Vec::new(),
        decoded_points: Vec::new(),
        next_block_seq: 0,
    };
    let mut pos: u64 = 8;
    let mut body = Vec::new();
    // CRC-32 of the data section (the file from its first byte up to the DataEnd record),
    // checked against the one DataEnd stores: the records outside the chunks (the
    // scenario and summary metadata, channels) have no CRC of their own.
    let mut data_section_crc = crc32fast::Hasher::new();
    data_section_crc.update(&magic);
    loop {
        let remaining = file_len - pos;
        if remaining == 0 {
            walker.damage(
                pos,
                "the file ends without a footer record: the writer stopped before it finished the log (killed, a full disk, a power cut)".to_owned(),
            );
            break;
        }
        let mut head = [0u8; 9];
        let got = read_up_to(&mut file, &mut head).map_err(io("reading the log file"))?;
        let opcode = head[0];
        // Opcodes of the MCAP spec (0x01 header … 0x0f data end); private records (≥
        // 0x80) are valid MCAP but no SIL writer writes them, and skipping one would step
        // over whatever record damage turned into it.
        if !(op::HEADER..=op::DATA_END).contains(&opcode) {
            walker.damage(
                pos,
                format!(
                    "byte {pos} starts no MCAP record (opcode 0x{opcode:02x}): the file is damaged there, or bytes that are not MCAP were written into it"
                ),
            );
            break;
        }
        if got < 9 {
            walker.damage(
                file_len,
                format!("the file ends {remaining} bytes into a record header at byte {pos} (cut short)"),
            );
            break;
        }
        let len = u64::from_le_bytes([head[1], head[2], head[3], head[4], head[5], head[6], head[7], head[8]]);
        let available = remaining - 9;
        let cut = len > available;
        if len.min(available) > RECORD_LENGTH_LIMIT as u64 {
            walker.damage(
                pos,
                format!("a record of opcode 0x{opcode:02x} claims {len} bytes, more than any record of a SIL log (damaged length field)"),
            );
            break;
        }
        body.clear();
        body.resize(len.min(available) as usize, 0);
        file.read_exact(&mut body).map_err(io("reading the log file"))?;
        if cut && opcode != op::CHUNK {
            walker.damage(
                file_len,
                format!("the file ends inside the record at byte {pos} (opcode 0x{opcode:02x}, {len} bytes, {available} present): cut short"),
            );
            break;
        }
        if opcode == op::DATA_END {
            let stored = body.get(..4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
            let computed = data_section_crc.clone().finalize();
            if let Some(stored) = stored.filter(|&c| c != 0 && c != computed) {
                walker.damage(
                    pos,
                    format!(
                        "the data section's CRC-32 is {computed:08x}, the log recorded {stored:08x}: a record before byte {pos} is damaged (the scenario, metadata or channel records carry no CRC of their own)"
                    ),
                );
                break;
            }
        } else {
            data_section_crc.update(&head);
            data_section_crc.update(&body);
        }
        let flow = if opcode == op::CHUNK {
            walker.chunk(pos, len, &body, cut, &mut on_item)
        } else if opcode == op::FOOTER {
            let mut tail = [0u8; 8];
            let n = read_up_to(&mut file, &mut tail).map_err(io("reading the log file"))?;
            let magic_end = pos + 9 + len + 8;
            if n < 8 && mcap::MAGIC.starts_with(&tail[..n]) {
                walker.damage(
                    file_len,
                    "the file ends inside the closing MCAP magic (cut short)".to_owned(),
                );
            } else if tail != *mcap::MAGIC {
                walker.damage(
                    pos + 9 + len,
                    format!("the footer record at byte {pos} is not followed by the closing MCAP magic (damaged)"),
                );
            } else if magic_end != file_len {
                walker.damage(
                    magic_end,
                    format!(
                        "{} bytes follow the closing MCAP magic at byte {magic_end}: the footer is a stray copy, or something was appended to the log",
                        file_len - magic_end
                    ),
                );
            }
            break;
        } else {
            match mcap::parse_record(opcode, &body) {
                Ok(record) => walker.record(record, pos, &mut on_item),
                Err(e) => {
                    walker.damage(pos, format!("damaged record of opcode 0x{opcode:02x} ({e})"));
                    ControlFlow::Break(())
                }
            }
        };
        if flow.is_break() || walker.end.damage.is_some() {
            break;
        }
        pos += 9 + len;
    }
    // A complete file: the rest of the last block (none when every interleaved message
    // was there). A damaged one: the records before the next missing message are out
    // already; those after it are withheld, so that what is read is an exact prefix.
    if !walker.end.stopped_by_caller && walker.end.damage.is_none() {
        walker.points.clear();
        let _ = walker.release(&mut on_item);
    }
    if let Some(d) = walker.end.damage.as_mut() {
        d.last_time_ns = walker.last_time_ns;
    }
    if !walker.saw_header {
        let reason = walker
            .end
            .damage
            .as_ref()
            .map_or_else(|| "no MCAP header record".to_owned(), |d| d.reason.clone());
        return Err(LogError::NotMcap {
            path: path.to_owned(),
            reason: format!("no MCAP header record could be read ({reason})"),
        });
    }
    Ok(walker.end)
}

/// A channel as the reader sees it.
struct ChannelInfo {
    topic: String,
    /// A bus-block channel.
    block: bool,
}

/// A bus message of a block, waiting for its turn: its body is `arena[range]`.
struct Pending {
    topic: &'static str,
    time_ns: u64,
    seq: u32,
    range: std::ops::Range<usize>,
}

/// State of [`stream_log`]'s walk over the records.
struct Walker {
    channels: BTreeMap<u16, ChannelInfo>,
    end: StreamEnd,
    last_time_ns: Option<u64>,
    file_len: u64,
    saw_header: bool,
    /// Bus messages of the last block not yet handed over, in order.
    pending: std::collections::VecDeque<Pending>,
    /// Where the messages still expected after the last block go: how many of its
    /// records precede each.
    points: std::collections::VecDeque<u32>,
    /// Records of the last block handed over.
    released: u32,
    /// Bodies of the last block.
    arena: Vec<u8>,
    decoded: Vec<BlockRecord>,
    decoded_points: Vec<u32>,
    /// The `sequence` the next bus block must have.
    next_block_seq: u32,
}

impl Walker {
    fn damage(&mut self, offset: u64, reason: String) {
        if self.end.damage.is_none() && !self.end.stopped_by_caller {
            self.end.damage = Some(Damage {
                offset,
                file_len: self.file_len,
                reason,
                last_time_ns: self.last_time_ns,
            });
        }
    }

    fn record(
        &mut self,
        record: Record<'_>,
        offset: u64,
        on_item: &mut impl FnMut(LogItem<'_>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let flow = match record {
            Record::Header(_) => {
                self.saw_header = true;
                ControlFlow::Continue(())
            }
            Record::Channel(c) => {
                let block = c.message_encoding == BUS_BLOCK_ENCODING;
                self.channels.insert(c.id, ChannelInfo { topic: c.topic, block });
                ControlFlow::Continue(())
            }
            Record::Metadata(m) => {
                // The writer writes a metadata record after the block and its messages.
                self.points.clear();
                if self.release(on_item).is_break() {
                    return ControlFlow::Break(());
                }
                on_item(LogItem::Metadata(&m.name, &m.metadata))
            }
            Record::Message { header, data } => {
                let Some(channel) = self.channels.get(&header.channel_id) else {
                    self.damage(
                        offset,
                        format!(
                            "a message on channel {} that no channel record declared",
                            header.channel_id
                        ),
                    );
                    return ControlFlow::Break(());
                };
                if channel.block {
                    return self.block(&data, header.log_time, header.sequence, offset, on_item);
                }
                self.end.messages += 1;
                self.last_time_ns = Some(header.log_time);
                let flow = on_item(LogItem::Message(MessageRef {
                    topic: &channel.topic,
                    log_time_ns: header.log_time,
                    sequence: header.sequence,
                    data: &data,
                }));
                if flow.is_break() {
                    flow
                } else {
                    // It was the next message the block expected: on to the following one.
                    self.points.pop_front();
                    self.release(on_item)
                }
            }
            _ => ControlFlow::Continue(()),
        };
        if flow.is_break() {
            self.end.stopped_by_caller = true;
        }
        flow
    }

    /// A bus block: the rest of the previous one first (in a complete file there is none),
    /// then this one's records up to its first interleaved message.
    fn block(
        &mut self,
        data: &[u8],
        log_time_ns: u64,
        sequence: u32,
        offset: u64,
        on_item: &mut impl FnMut(LogItem<'_>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        // The writer numbers the blocks 0, 1, 2, …: a gap or a repeat is a chunk lost to
        // damage (read as some other record) or one copied in, whose neighbours must not
        // be joined up as if nothing were missing.
        if sequence != self.next_block_seq {
            self.damage(
                offset,
                format!(
                    "bus block {sequence} at t = {:.3} s follows block {} of the chunk before: a chunk is missing or repeated (a damaged record)",
                    log_time_ns as f64 * 1e-9,
                    i64::from(self.next_block_seq) - 1
                ),
            );
            return ControlFlow::Break(());
        }
        self.next_block_seq = sequence.wrapping_add(1);
        self.points.clear();
        if self.release(on_item).is_break() {
            return ControlFlow::Break(());
        }
        self.arena.clear();
        self.decoded.clear();
        self.decoded_points.clear();
        if let Err(e) = decode_block(data, &mut self.arena, &mut self.decoded, &mut self.decoded_points) {
            self.damage(
                offset,
                format!(
                    "a bus block at t = {:.3} s cannot be read ({e})",
                    log_time_ns as f64 * 1e-9
                ),
            );
            return ControlFlow::Break(());
        }
        self.pending.extend(self.decoded.drain(..).map(|r| Pending {
            topic: if r.replayed {
                replay_topic_name(r.topic)
            } else {
                r.topic.name()
            },
            time_ns: r.time_ns,
            seq: r.seq,
            range: r.range,
        }));
        self.points.extend(self.decoded_points.drain(..));
        self.released = 0;
        self.release(on_item)
    }

    /// Hand over the pending bus messages up to the next interleaved message expected (all
    /// of them when none is).
    fn release(&mut self, on_item: &mut impl FnMut(LogItem<'_>) -> ControlFlow<()>) -> ControlFlow<()> {
        while let Some(p) = self.pending.front() {
            if self.points.front().is_some_and(|&point| self.released >= point) {
                break;
            }
            self.end.messages += 1;
            self.last_time_ns = Some(p.time_ns);
            let flow = on_item(LogItem::Message(MessageRef {
                topic: p.topic,
                log_time_ns: p.time_ns,
                sequence: p.seq,
                data: self.arena.get(p.range.clone()).unwrap_or_default(),
            }));
            self.pending.pop_front();
            self.released += 1;
            if flow.is_break() {
                self.end.stopped_by_caller = true;
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }

    /// One chunk record at `offset` (`cut`: the file ends inside it, `body` is what is there).
    fn chunk(
        &mut self,
        offset: u64,
        declared_len: u64,
        body: &[u8],
        cut: bool,
        on_item: &mut impl FnMut(LogItem<'_>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let Some(chunk) = parse_chunk_header(body) else {
            let reason = if cut {
                format!("the file ends inside the header of a chunk that starts at byte {offset} (cut short)")
            } else {
                format!("the chunk at byte {offset} has a damaged header")
            };
            self.damage(if cut { self.file_len } else { offset }, reason);
            return ControlFlow::Break(());
        };
        // The writer streams a chunk into the file behind a header of placeholders
        // (lengths and CRC all ones) and fills it in when the chunk ends: such a header
        // is a chunk the writer never ended (it was killed, the disk filled, the power
        // went). Its compressed data is there up to where the writer stopped.
        let unfinished = cut && declared_len == u64::MAX && chunk.is_unfinished();
        // A finished chunk's record length is its header's fields plus its compressed
        // size. A length that disagrees is damaged, and must not be taken for a file cut
        // inside the chunk (whose records are read without their CRC).
        if !unfinished && Some(declared_len) != chunk.record_len() {
            self.damage(
                offset,
                format!(
                    "the chunk at byte {offset} has a damaged length field ({declared_len} bytes, its header says {})",
                    chunk
                        .record_len()
                        .map_or_else(|| "more than a file holds".to_owned(), |l| l.to_string())
                ),
            );
            return ControlFlow::Break(());
        }
        if !unfinished && chunk.uncompressed_size > RECORD_LENGTH_LIMIT as u64 {
            self.damage(
                offset,
                format!(
                    "the chunk at byte {offset} claims {} uncompressed bytes (damaged header)",
                    chunk.uncompressed_size
                ),
            );
            return ControlFlow::Break(());
        }
        let records = if cut {
            // Whatever the compressed prefix still gives; its CRC cannot be checked.
            let limit = if unfinished {
                RECORD_LENGTH_LIMIT
            } else {
                chunk.uncompressed_size as usize
            };
            match chunk.compression {
                "zstd" => {
                    let mut out = Vec::new();
                    if let Ok(mut d) = zstd::stream::read::Decoder::new(chunk.data) {
                        let mut buf = [0u8; 64 * 1024];
                        while let Ok(n) = d.read(&mut buf) {
                            if n == 0 || out.len() + n > limit {
                                break;
                            }
                            out.extend_from_slice(&buf[..n]);
                        }
                    }
                    out
                }
                "" => chunk.data[..chunk.data.len().min(limit)].to_vec(),
                _ => Vec::new(),
            }
        } else {
            let decompressed = match chunk.compression {
                "zstd" => {
                    zstd::bulk::decompress(chunk.data, chunk.uncompressed_size as usize).map_err(|e| e.to_string())
                }
                "" => Ok(chunk.data.to_vec()),
                other => Err(format!("compression `{other}` is not one the SIL harness writes")),
            };
            match decompressed {
                Ok(d) if chunk.uncompressed_crc == 0 || crc32fast::hash(&d) == chunk.uncompressed_crc => d,
                Ok(_) => {
                    self.damage(
                        offset,
                        "a chunk fails its CRC (bytes changed on disk): its messages are left out".to_owned(),
                    );
                    return ControlFlow::Break(());
                }
                Err(e) => {
                    self.damage(
                        offset,
                        format!("a chunk does not decompress ({e}): its messages are left out"),
                    );
                    return ControlFlow::Break(());
                }
            }
        };
        let mut pos = 0usize;
        let mut recovered = 0u64;
        while pos + 9 <= records.len() {
            let opcode = records[pos];
            let len = u64::from_le_bytes(records[pos + 1..pos + 9].try_into().unwrap_or([0xff; 8]));
            let Some(end) = usize::try_from(len)
                .ok()
                .and_then(|l| (pos + 9).checked_add(l))
                .filter(|e| *e <= records.len())
            else {
                break;
            };
            match mcap::parse_record(opcode, &records[pos + 9..end]) {
                Ok(record) => {
                    if self.record(record, offset, on_item).is_break() {
                        return ControlFlow::Break(());
                    }
                    recovered += 1;
                }
                Err(e) => {
                    self.damage(offset, format!("a damaged record inside the chunk ({e})"));
                    return ControlFlow::Break(());
                }
            }
            pos = end;
        }
        if cut {
            let reason = if unfinished {
                format!(
                    "unfinished chunk (the writer stopped) at byte {offset}: {recovered} complete records of it were read"
                )
            } else {
                format!(
                    "the file ends inside the chunk that starts at byte {offset} (cut short); {recovered} complete records of it were read"
                )
            };
            self.damage(self.file_len, reason);
            return ControlFlow::Break(());
        }
        if pos != records.len() {
            self.damage(offset, "a chunk whose records do not add up to its length".to_owned());
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}

/// The fields of a chunk record's body (MCAP spec: message start/end time, uncompressed
/// size and CRC, compression, compressed size, then the data); `data` is what is present.
struct ChunkHeader<'a> {
    uncompressed_size: u64,
    uncompressed_crc: u32,
    compression: &'a str,
    compressed_size: u64,
    data: &'a [u8],
}

/// \[bytes\] A chunk record's fields before its compression name: start and end time,
/// uncompressed size, CRC and the name's length.
const CHUNK_FIXED_FIELDS_LEN: u64 = 8 + 8 + 8 + 4 + 4;

impl ChunkHeader<'_> {
    /// The placeholder header the mcap writer puts before a chunk's data while it writes
    /// it (sizes and CRC all ones), to be replaced when the chunk ends.
    /// The record length these fields give: the fixed fields, the compression name, the
    /// compressed size field and the data.
    fn record_len(&self) -> Option<u64> {
        (CHUNK_FIXED_FIELDS_LEN + self.compression.len() as u64 + 8).checked_add(self.compressed_size)
    }

    fn is_unfinished(&self) -> bool {
        self.uncompressed_size == u64::MAX && self.compressed_size == u64::MAX && self.uncompressed_crc == u32::MAX
    }
}

fn parse_chunk_header(body: &[u8]) -> Option<ChunkHeader<'_>> {
    let u64_at = |at: usize| -> Option<u64> { Some(u64::from_le_bytes(body.get(at..at + 8)?.try_into().ok()?)) };
    let u32_at = |at: usize| -> Option<u32> { Some(u32::from_le_bytes(body.get(at..at + 4)?.try_into().ok()?)) };
    let uncompressed_size = u64_at(16)?;
    let uncompressed_crc = u32_at(24)?;
    let name_len = u32_at(28)? as usize;
    let name_end = 32usize.checked_add(name_len)?;
    let compression = std::str::from_utf8(body.get(32..name_end)?).ok()?;
    let compressed_size = u64_at(name_end)?;
    let size = usize::try_from(compressed_size).unwrap_or(usize::MAX);
    let start = name_end + 8;
    let data = body.get(start..)?;
    let data = &data[..size.min(data.len())];
    Some(ChunkHeader {
        uncompressed_size,
        uncompressed_crc,
        compression,
        compressed_size,
        data,
    })
}

fn read_up_to(file: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match file.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// Read a whole log into memory (messages sorted by time, then channel): as far as it is
/// intact, with `truncated` and `damage` saying where it stopped.
pub fn read_log(path: &Path) -> Result<LogContents, LogError> {
    let mut contents = LogContents::default();
    let mut keyed: Vec<(usize, LoggedMessage)> = Vec::new();
    let end = stream_log(path, |item| {
        match item {
            LogItem::Metadata(name, map) => {
                contents.metadata.insert(name.to_owned(), map.clone());
            }
            LogItem::Message(m) => {
                let order = Topic::ALL
                    .iter()
                    .position(|t| t.name() == m.topic)
                    .unwrap_or(match m.topic {
                        TRUTH_TOPIC => Topic::ALL.len(),
                        END_TOPIC => Topic::ALL.len() + 1,
                        _ => Topic::ALL.len() + 2,
                    });
                keyed.push((
                    order,
                    LoggedMessage {
                        topic: m.topic.to_owned(),
                        log_time_ns: m.log_time_ns,
                        sequence: m.sequence,
                        data: m.data.to_vec(),
                    },
                ));
            }
        }
        ControlFlow::Continue(())
    })?;
    keyed.sort_by_key(|(order, m)| (m.log_time_ns, *order));
    contents.messages = keyed.into_iter().map(|(_, m)| m).collect();
    contents.truncated = end.damage.is_some();
    contents.damage = end.damage;
    Ok(contents)
}

/// Decode a bus-channel message body.
pub fn decode_bus(data: &[u8]) -> Result<interfaces::BusMessage, postcard::Error> {
    postcard::from_bytes(data)
}
