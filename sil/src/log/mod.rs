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
//! - Channel [`FAULTS_TOPIC`]: each start and end of an injected fault
//!   (`plant::faults::FaultEvent`, JSON with its schema), when the scenario has faults.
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
//!
//! [`Topic::name`]: interfaces::Topic::name

mod canonical;
mod error;
mod reader;
mod walker;
mod writer;

use std::collections::BTreeMap;

pub use error::LogError;
pub use reader::{
    decode_bus, read_log, stream_log, Damage, LogContents, LogItem, LoggedMessage, MessageRef, StreamEnd,
};
pub use writer::{LogWriter, CHUNK_SPAN_NS, CRASH_LOSS_BOUND_S, SYNC_INTERVAL};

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
/// Channel of the injected faults' starts and ends (`plant::faults::FaultEvent` as JSON;
/// added with the first event, so a flight without faults has none).
pub const FAULTS_TOPIC: &str = "/faults/injected";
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
        LANDING_TELEMETRY_RATE_HZ,
        TARGET_CAMERA_RATE_HZ,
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
