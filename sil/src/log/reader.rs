//! The reader: [`stream_log`] walks a log record by record (see [`super::walker`] for
//! the damage checks and the recovery of an unfinished chunk); [`read_log`] loads it.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::Read;
use std::ops::ControlFlow;
use std::path::Path;

use interfaces::Topic;
use mcap::records::op;

use super::walker::Walker;
use super::{LogError, END_TOPIC, TRUTH_TOPIC};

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
pub(super) const RECORD_LENGTH_LIMIT: usize = 256 * 1024 * 1024;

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
        } else if opcode == op::MESSAGE {
            // The writer puts every message in a chunk (CRC-checked); one outside is a
            // record whose opcode byte changed (a message index reads as a message of its
            // channel).
            walker.damage(
                pos,
                format!(
                    "a message record at byte {pos} outside any chunk: a SIL log keeps every message in a chunk, so a record there is damaged"
                ),
            );
            ControlFlow::Break(())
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
