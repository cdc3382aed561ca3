//! MCAP recording and reading.
//!
//! Layout of a SIL log:
//! - Metadata record `sil` ([`METADATA_NAME`], first record after the header): the run's
//!   [`LogMetadata`] as a string map (scenario name and exact TOML, seed, schema version,
//!   every rate of `interfaces::rates`, crate versions, git revision, mode).
//! - One channel per [`Topic`] (in [`Topic::ALL`] order, channel ids 1..=12), message
//!   encoding [`FRAME_ENCODING`]: each message is the exact wire frame,
//!   `COBS(postcard(BusMessage) ++ CRC-32) ++ 0x00`, as it crossed the bus. Schema name is
//!   [`Topic::type_name`], schema encoding [`FRAME_SCHEMA_ENCODING`], schema data a short
//!   UTF-8 text naming the Rust type and [`interfaces::SCHEMA_VERSION`].
//! - Channel [`TRUTH_TOPIC`] (id 9): plant truth records as JSON (`jsonschema` schema).
//! - Metadata record `summary` ([`SUMMARY_NAME`]), written by [`LogWriter::write_summary`]
//!   at the end of the run.
//!
//! Messages have `log_time = publish_time = time_us * 1000` ns (simulated time since
//! release) and `sequence` = the header sequence number.
//!
//! Determinism: the same sequence of calls produces a byte-identical file. Nothing reads a
//! clock, maps are `BTreeMap`s, zstd runs single-threaded, and the summary section (whose
//! schema and channel records mcap 0.24 emits in `HashMap` order) is put back into id
//! order by [`LogWriter::finish`].

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use interfaces::Topic;
use mcap::records::{op, MessageHeader, Metadata, Record};
use mcap::McapError;
use serde::Serialize;

/// Git revision of the build: `git rev-parse HEAD`, `-dirty` when the work tree had
/// changes, `unknown` without git (set by `sil/build.rs`). The dirty flag reflects the
/// work tree when the build script last ran (it reruns when HEAD, the branch ref or the
/// index change).
pub const GIT_REVISION: &str = env!("SIL_GIT_REVISION");

/// Message encoding of the bus channels: the exact wire frame bytes.
pub const FRAME_ENCODING: &str = "cobs-postcard-crc32";
/// Schema encoding of the bus channels.
pub const FRAME_SCHEMA_ENCODING: &str = "rust-postcard";
/// Channel of the plant truth records.
pub const TRUTH_TOPIC: &str = "/plant/truth";
/// Schema name of the truth channel.
pub const TRUTH_SCHEMA_NAME: &str = "plant::Truth";
/// Name of the metadata record holding [`LogMetadata`].
pub const METADATA_NAME: &str = "sil";
/// Name of the metadata record holding the run summary.
pub const SUMMARY_NAME: &str = "summary";

const TRUTH_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"plant truth record","description":"Truth state of the plant (serde JSON of the plant's truth record type)","type":"object"}"#;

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
        ATTITUDE_RATE_HZ,
        NAV_FIX_RATE_HZ,
        AIR_DATA_RATE_HZ,
        MOTOR_TELEMETRY_RATE_HZ,
        WHEEL_TELEMETRY_RATE_HZ,
        ACTUATOR_COMMAND_RATE_HZ,
        FSW_TELEMETRY_RATE_HZ,
        TRUTH_LOG_RATE_HZ,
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
/// `git_revision`, `rate.<NAME>` per rate and `version.<crate>` per crate.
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
    /// A time does not fit the log's nanosecond timestamps.
    TimeOverflow {
        /// The log file.
        path: PathBuf,
        /// [µs] The time given.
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
            LogError::Io { path, action, source } => write!(
                f,
                "{}: {action} failed: {source}\n  = help: check that the path is right, its directory exists and you may read/write it, and that the disk is not full",
                path.display()
            ),
            LogError::Write { path, action, source } => write!(
                f,
                "{}: writing the MCAP log failed while {action}: {source}\n  = help: check free disk space; the file may be incomplete (read_log recovers what was written)",
                path.display()
            ),
            LogError::Truth { path, source } => write!(
                f,
                "{}: the truth record could not be serialized to JSON: {source}\n  = help: the truth record type must serialize to a JSON object (string map keys)",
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
    topic_channels: [u16; Topic::ALL.len()],
    truth_channel: u16,
}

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
            // Per-message indexes (16 bytes per message, uncompressed, outside the
            // chunks) would be ~40 % of a descent's log; the chunk indexes in the summary
            // are what the indexed reader and Foxglove seek by.
            .emit_message_indexes(false)
            .chunk_size(Some(4 * 1024 * 1024))
            .compression_level(1)
            // Single-threaded zstd: the output must not depend on the machine.
            .compression_threads(0);
        let mut writer = options.create(BufWriter::new(file)).map_err(wr("writing the header"))?;
        writer
            .write_metadata(&Metadata {
                name: METADATA_NAME.to_owned(),
                metadata: meta.to_map(),
            })
            .map_err(wr("writing the run metadata"))?;
        let mut channel_meta = BTreeMap::new();
        channel_meta.insert("schema_version".to_owned(), interfaces::SCHEMA_VERSION.to_string());
        let mut topic_channels = [0u16; Topic::ALL.len()];
        for (slot, topic) in topic_channels.iter_mut().zip(Topic::ALL) {
            let schema_text = format!(
                "{ty}\ninterfaces::SCHEMA_VERSION = {v}\n\
                 Each message is one wire frame: \
                 COBS(postcard(interfaces::BusMessage) ++ CRC-32 little-endian) ++ 0x00, \
                 the BusMessage variant carrying {ty}. Decode with interfaces::wire::decode.\n",
                ty = topic.type_name(),
                v = interfaces::SCHEMA_VERSION
            );
            let schema = writer
                .add_schema(topic.type_name(), FRAME_SCHEMA_ENCODING, schema_text.as_bytes())
                .map_err(wr("adding a schema"))?;
            *slot = writer
                .add_channel(schema, topic.name(), FRAME_ENCODING, &channel_meta)
                .map_err(wr("adding a channel"))?;
        }
        let schema = writer
            .add_schema(TRUTH_SCHEMA_NAME, "jsonschema", TRUTH_SCHEMA.as_bytes())
            .map_err(wr("adding the truth schema"))?;
        let truth_channel = writer
            .add_channel(schema, TRUTH_TOPIC, "json", &BTreeMap::new())
            .map_err(wr("adding the truth channel"))?;
        Ok(LogWriter {
            writer,
            path: path.to_owned(),
            topic_channels,
            truth_channel,
        })
    }

    /// The log file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&mut self, channel_id: u16, time_us: u64, seq: u32, data: &[u8]) -> Result<(), LogError> {
        let time_ns = time_us.checked_mul(1000).ok_or_else(|| LogError::TimeOverflow {
            path: self.path.clone(),
            time_us,
        })?;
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
                action: "writing a message",
                source,
            })
    }

    /// Record one wire frame (stored as given) on `topic` at `time_us` with sequence `seq`.
    pub fn write_frame(&mut self, topic: Topic, time_us: u64, seq: u32, frame: &[u8]) -> Result<(), LogError> {
        let index = Topic::ALL.iter().position(|t| *t == topic).unwrap_or_default();
        self.write(self.topic_channels[index], time_us, seq, frame)
    }

    /// Record one plant truth record, as JSON, on [`TRUTH_TOPIC`].
    pub fn write_truth<T: Serialize + ?Sized>(&mut self, time_us: u64, seq: u32, truth: &T) -> Result<(), LogError> {
        let json = serde_json::to_vec(truth).map_err(|source| LogError::Truth {
            path: self.path.clone(),
            source,
        })?;
        self.write(self.truth_channel, time_us, seq, &json)
    }

    /// End the current chunk and hand everything written so far to the OS: a crash after
    /// this loses nothing before it (chunks otherwise close every ~768 KiB of messages).
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.writer.flush().map_err(|source| LogError::Write {
            path: self.path.clone(),
            action: "flushing a chunk",
            source,
        })
    }

    /// Write the run summary as the `summary` metadata record (call once, at the end).
    pub fn write_summary<K, V>(&mut self, entries: impl IntoIterator<Item = (K, V)>) -> Result<(), LogError>
    where
        K: Into<String>,
        V: Into<String>,
    {
        let metadata = entries.into_iter().map(|(k, v)| (k.into(), v.into())).collect();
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
    /// [ns] Log time (simulated time since release).
    pub log_time_ns: u64,
    /// Sequence number.
    pub sequence: u32,
    /// Message bytes (a wire frame, or JSON on the truth channel).
    pub data: Vec<u8>,
}

/// Everything read back from a log.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LogContents {
    /// Metadata records by name (`sil`, `summary`), each a string map.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages sorted by (log time, channel id = channel order); equal keys keep file order.
    pub messages: Vec<LoggedMessage>,
    /// The file is incomplete (no valid summary/footer, e.g. the run crashed): `messages`
    /// and `metadata` hold what could be recovered by reading it from the start.
    pub truncated: bool,
}

/// Read a log: through its summary (chunk and metadata indexes) when the file is complete,
/// else by a linear scan of what is there (`truncated = true`).
pub fn read_log(path: &Path) -> Result<LogContents, LogError> {
    let bytes = std::fs::read(path).map_err(|source| LogError::Io {
        path: path.to_owned(),
        action: "reading the log file",
        source,
    })?;
    if bytes.is_empty() {
        return Err(LogError::Empty { path: path.to_owned() });
    }
    if !bytes.starts_with(mcap::MAGIC) {
        let reason = if bytes.len() < mcap::MAGIC.len() && mcap::MAGIC.starts_with(&bytes) {
            format!("only {} bytes, cut inside the MCAP magic", bytes.len())
        } else {
            "it does not start with the MCAP magic bytes".to_owned()
        };
        return Err(LogError::NotMcap {
            path: path.to_owned(),
            reason,
        });
    }
    if let Some(contents) = read_indexed(&bytes) {
        return Ok(contents);
    }
    read_linear(&bytes).map_err(|reason| LogError::NotMcap {
        path: path.to_owned(),
        reason,
    })
}

/// Indexed read; `None` when the file has no usable summary or anything fails.
fn read_indexed(bytes: &[u8]) -> Option<LogContents> {
    let summary = mcap::Summary::read(bytes).ok()??;
    if summary.chunk_indexes.is_empty() && summary.stats.as_ref().is_none_or(|s| s.message_count > 0) {
        return None;
    }
    // mcap slices the file with these offsets unchecked: a damaged index must not panic.
    let within = |offset: u64, length: u64, header: u64| {
        length >= header && offset.checked_add(length).is_some_and(|end| end <= bytes.len() as u64)
    };
    let mut contents = LogContents::default();
    for index in &summary.metadata_indexes {
        if !within(index.offset, index.length, 0) {
            return None;
        }
        let m = mcap::read::metadata(bytes, index).ok()?;
        contents.metadata.insert(m.name, m.metadata);
    }
    let mut chunks: Vec<_> = summary.chunk_indexes.iter().collect();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    let mut keyed: Vec<(u16, LoggedMessage)> = Vec::new();
    for chunk in chunks {
        if !within(chunk.chunk_start_offset, chunk.chunk_length, 9) {
            return None;
        }
        for message in summary.stream_chunk(bytes, chunk).ok()? {
            let m = message.ok()?;
            keyed.push((
                m.channel.id,
                LoggedMessage {
                    topic: m.channel.topic.clone(),
                    log_time_ns: m.log_time,
                    sequence: m.sequence,
                    data: m.data.into_owned(),
                },
            ));
        }
    }
    // An index that does not account for every message: read the file linearly instead.
    if summary
        .stats
        .as_ref()
        .is_some_and(|s| s.message_count != keyed.len() as u64)
    {
        return None;
    }
    contents.messages = sort_messages(keyed);
    Some(contents)
}

/// Linear read from the start, keeping whatever precedes the first error.
fn read_linear(bytes: &[u8]) -> Result<LogContents, String> {
    let records = mcap::read::ChunkFlattener::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
        .map_err(|e| e.to_string())?;
    let mut contents = LogContents::default();
    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut keyed: Vec<(u16, LoggedMessage)> = Vec::new();
    let mut saw_header = false;
    let mut complete = false;
    for record in records {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                if !saw_header {
                    return Err(format!("no MCAP header record could be read ({e})"));
                }
                break;
            }
        };
        match record {
            Record::Header(_) => saw_header = true,
            Record::Channel(c) => {
                topics.insert(c.id, c.topic);
            }
            Record::Message { header, data } => {
                let Some(topic) = topics.get(&header.channel_id) else {
                    break;
                };
                keyed.push((
                    header.channel_id,
                    LoggedMessage {
                        topic: topic.clone(),
                        log_time_ns: header.log_time,
                        sequence: header.sequence,
                        data: data.into_owned(),
                    },
                ));
            }
            Record::Metadata(m) => {
                contents.metadata.insert(m.name, m.metadata);
            }
            Record::Footer(_) => complete = true,
            _ => {}
        }
    }
    if !saw_header {
        return Err("the file ends before the MCAP header record".to_owned());
    }
    contents.truncated = !(complete && bytes.len() >= 2 * mcap::MAGIC.len() && bytes.ends_with(mcap::MAGIC));
    contents.messages = sort_messages(keyed);
    Ok(contents)
}

fn sort_messages(mut keyed: Vec<(u16, LoggedMessage)>) -> Vec<LoggedMessage> {
    keyed.sort_by_key(|(channel, m)| (m.log_time_ns, *channel));
    keyed.into_iter().map(|(_, m)| m).collect()
}
