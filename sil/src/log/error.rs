//! Why a log could not be written or read.

use std::fmt;
use std::path::PathBuf;

use mcap::McapError;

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
