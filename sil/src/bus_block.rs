//! Bus blocks: how a SIL log (log format 3) stores the bus messages.
//!
//! The 100 Hz bus messages are most of a log, and their noisy f32 samples do not
//! compress one message at a time. A bus block holds up to [`BLOCK_RECORDS`] consecutive
//! bus messages (their postcard bodies, in bus order) arranged so that zstd finds what is
//! regular in them: the bodies of one topic are XORed with the previous body of that
//! topic (when of the same length), then stored column by column (byte 0 of each body,
//! byte 1 of each, …: a "byte-plane shuffle"). Signs, exponents and slowly moving values
//! then form long runs. Measured on a `ballistic_gust` descent: 108 MB of bus channels as
//! one message per body, 57 MB as blocks.
//!
//! Layout of one block (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 1 | block format, [`BLOCK_FORMAT`] |
//! | 4 | record count R (u32), 1 ≤ R ≤ [`MAX_BLOCK_RECORDS`] |
//! | 4 | count D (u32) of the log's other messages that follow the block and go between its records |
//! | R | topic of each record: its index in `interfaces::Topic::ALL`, + 0x80 for a replayed fsw output (what-if logs) |
//! | R | body length of each record (u8; bodies are at most `interfaces::wire::MAX_MESSAGE_LEN` bytes) |
//! | 4 D | for each of those D messages, how many of the block's records precede it (u32, non-decreasing, ≤ R) |
//! | Σ lengths | for each topic index in increasing order, that topic's bodies, XOR-delta coded and column-major |
//!
//! The D messages (truth records, JSON mirrors, …) are written right after the block, in
//! order; the reader puts each back between the records where it was recorded, so a log
//! reads in exactly the order it was recorded, and a log cut short yields an exact prefix.
//!
//! XOR-delta: within one topic, in record order, a body of the same length as the
//! topic's previous body is stored as `body[j] ^ previous_body[j]`; otherwise as it is.
//! Column-major: for j = 0, 1, … up to the longest body of the topic, byte j of every
//! (coded) body of the topic that has a byte j, in record order.
//!
//! Each body is a postcard `interfaces::BusMessage`; its time and sequence number are
//! the message header's, which postcard puts right after the variant tag (every message
//! starts with its [`interfaces::Header`]), so the block does not repeat them.

use std::fmt;
use std::ops::Range;

use interfaces::{Header, Topic};

/// Version of the block layout this module writes and reads.
pub const BLOCK_FORMAT: u8 = 1;

/// Records per block when the writer closes one (≈ 10 s of a descent; larger blocks gain
/// < 2 % in size and cost reader memory).
pub const BLOCK_RECORDS: usize = 8192;

/// Largest record count the reader accepts (a damaged count must not allocate gigabytes);
/// also the largest count of interleaved messages.
pub const MAX_BLOCK_RECORDS: usize = 1 << 20;

/// Topic byte flag of a replayed fsw output.
const REPLAYED: u8 = 0x80;

const _: () = assert!(interfaces::wire::MAX_MESSAGE_LEN <= u8::MAX as usize);
const _: () = assert!(Topic::ALL.len() <= u8::MAX as usize);

/// Why a bus message cannot go into a block, or a block cannot be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BlockError {
    /// A body longer than any bus message can be.
    BodyTooLong {
        /// Topic of the body.
        topic: &'static str,
        /// \[bytes\] its length.
        len: usize,
    },
    /// A body that does not start with a postcard message header.
    NoHeader {
        /// Topic of the body.
        topic: &'static str,
    },
    /// A block whose bytes do not follow the layout.
    Malformed(String),
}

impl fmt::Display for BlockError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BlockError::BodyTooLong { topic, len } => write!(
                f,
                "a {topic} body of {len} bytes, longer than any bus message ({} bytes)",
                interfaces::wire::MAX_MESSAGE_LEN
            ),
            BlockError::NoHeader { topic } => {
                write!(f, "a {topic} body that does not start with a message header")
            }
            BlockError::Malformed(reason) => write!(f, "a malformed bus block: {reason}"),
        }
    }
}

impl std::error::Error for BlockError {}

/// The header (sequence, time) of a postcard `BusMessage` body: the variant tag, then the
/// message's leading [`Header`]. `None` when the body does not start with one.
#[must_use]
pub fn body_header(body: &[u8]) -> Option<Header> {
    postcard::take_from_bytes::<(u32, Header)>(body)
        .ok()
        .map(|((_, h), _)| h)
}

fn topic_at(index: u8) -> Option<(Topic, bool)> {
    Topic::ALL
        .get(usize::from(index & !REPLAYED))
        .map(|t| (*t, index & REPLAYED != 0))
}

fn topic_index(topic: Topic) -> u8 {
    Topic::ALL.iter().position(|t| *t == topic).unwrap_or_default() as u8
}

/// A block being filled by the writer.
#[derive(Debug, Default, Clone)]
pub struct BlockBuilder {
    topics: Vec<u8>,
    lens: Vec<u8>,
    bodies: Vec<u8>,
    first_time_ns: u64,
    interleaved: Vec<u32>,
}

impl BlockBuilder {
    /// Append one message body of `topic` (`replayed`: a replayed fsw output of a what-if
    /// log). Checks its length and that it has a header.
    pub fn push(&mut self, topic: Topic, replayed: bool, body: &[u8]) -> Result<(), BlockError> {
        let header = Self::check(topic, body)?;
        self.push_checked(topic, replayed, body, &header);
        Ok(())
    }

    /// The header of a body [`BlockBuilder::push`] would take: `Err` when it is too long
    /// or has no header.
    pub fn check(topic: Topic, body: &[u8]) -> Result<Header, BlockError> {
        if body.len() > interfaces::wire::MAX_MESSAGE_LEN {
            return Err(BlockError::BodyTooLong {
                topic: topic.name(),
                len: body.len(),
            });
        }
        body_header(body).ok_or(BlockError::NoHeader { topic: topic.name() })
    }

    /// [`BlockBuilder::push`] of a body whose `header` [`BlockBuilder::check`] gave.
    pub fn push_checked(&mut self, topic: Topic, replayed: bool, body: &[u8], header: &Header) {
        if self.topics.is_empty() {
            self.first_time_ns = header.time_us.saturating_mul(1000);
        }
        self.topics
            .push(topic_index(topic) | if replayed { REPLAYED } else { 0 });
        self.lens.push(body.len() as u8);
        self.bodies.extend_from_slice(body);
    }

    /// Note that one of the log's other messages goes here, after the records so far (the
    /// writer writes it after the block).
    pub fn interleave_here(&mut self) {
        self.interleaved.push(self.topics.len() as u32);
    }

    /// Records in the block.
    #[must_use]
    pub fn len(&self) -> usize {
        self.topics.len()
    }

    /// No record yet.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.topics.is_empty()
    }

    /// \[ns\] time of the first record (0 when empty).
    #[must_use]
    pub fn first_time_ns(&self) -> u64 {
        self.first_time_ns
    }

    /// Start over, empty.
    pub fn clear(&mut self) {
        self.topics.clear();
        self.lens.clear();
        self.bodies.clear();
        self.first_time_ns = 0;
        self.interleaved.clear();
    }

    /// The block's bytes (see the module documentation), replacing `out`'s content.
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.clear();
        out.push(BLOCK_FORMAT);
        out.extend_from_slice(&(self.topics.len() as u32).to_le_bytes());
        out.extend_from_slice(&(self.interleaved.len() as u32).to_le_bytes());
        out.extend_from_slice(&self.topics);
        out.extend_from_slice(&self.lens);
        for p in &self.interleaved {
            out.extend_from_slice(&p.to_le_bytes());
        }
        let starts = record_starts(&self.lens, 0);
        out.reserve(self.bodies.len());
        // Per topic, each record's body and the body it is XORed with (the topic's previous
        // one when of the same length), found once rather than for every column.
        let mut coded: Vec<(&[u8], Option<&[u8]>)> = Vec::new();
        for mine in by_topic(&self.topics).values() {
            coded.clear();
            let mut previous: Option<&[u8]> = None;
            for &i in mine {
                let body = &self.bodies[starts[i]..starts[i] + usize::from(self.lens[i])];
                coded.push((body, previous.filter(|p| p.len() == body.len())));
                previous = Some(body);
            }
            let max_len = coded.iter().map(|(b, _)| b.len()).max().unwrap_or(0);
            for j in 0..max_len {
                for (body, reference) in &coded {
                    if let Some(&byte) = body.get(j) {
                        out.push(byte ^ reference.map_or(0, |r| r[j]));
                    }
                }
            }
        }
    }
}

/// The records of each topic byte, in record order, topic bytes in increasing order.
fn by_topic(topics: &[u8]) -> std::collections::BTreeMap<u8, Vec<usize>> {
    let mut map: std::collections::BTreeMap<u8, Vec<usize>> = std::collections::BTreeMap::new();
    for (i, &t) in topics.iter().enumerate() {
        map.entry(t).or_default().push(i);
    }
    map
}

/// Start offset of each record's body when bodies of `lens` follow each other from `base`.
fn record_starts(lens: &[u8], base: usize) -> Vec<usize> {
    let mut at = base;
    lens.iter()
        .map(|&l| {
            let s = at;
            at += usize::from(l);
            s
        })
        .collect()
}

/// One message of a decoded block; its body is `arena[range]` of [`decode_block`]'s arena.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlockRecord {
    /// Topic.
    pub topic: Topic,
    /// A replayed fsw output (what-if logs).
    pub replayed: bool,
    /// \[ns\] time (the header's `time_us` × 1000).
    pub time_ns: u64,
    /// Header sequence number.
    pub seq: u32,
    /// Where the body is in the arena.
    pub range: Range<usize>,
}

/// Decode `block`: append its bodies to `arena`, one [`BlockRecord`] per message, in
/// bus order, to `records`, and the interleaving table (see the module documentation) to
/// `interleaved`. On error nothing is appended.
pub fn decode_block(
    block: &[u8],
    arena: &mut Vec<u8>,
    records: &mut Vec<BlockRecord>,
    interleaved: &mut Vec<u32>,
) -> Result<(), BlockError> {
    let bad = |s: String| BlockError::Malformed(s);
    let format = *block.first().ok_or_else(|| bad("empty".to_owned()))?;
    if format != BLOCK_FORMAT {
        return Err(bad(format!(
            "block format {format}, this build reads format {BLOCK_FORMAT}"
        )));
    }
    let u32_at = |at: usize, what: &str| -> Result<usize, BlockError> {
        let b: [u8; 4] = block
            .get(at..at + 4)
            .and_then(|b| b.try_into().ok())
            .ok_or_else(|| bad(format!("cut inside {what}")))?;
        Ok(u32::from_le_bytes(b) as usize)
    };
    let n = u32_at(1, "the record count")?;
    if n == 0 || n > MAX_BLOCK_RECORDS {
        return Err(bad(format!(
            "a record count of {n} (1 to {MAX_BLOCK_RECORDS} expected)"
        )));
    }
    let d = u32_at(5, "the count of interleaved messages")?;
    if d > MAX_BLOCK_RECORDS {
        return Err(bad(format!("{d} interleaved messages (at most {MAX_BLOCK_RECORDS})")));
    }
    let topics = block
        .get(9..9 + n)
        .ok_or_else(|| bad(format!("cut inside the topic table of {n} records")))?;
    let lens = block
        .get(9 + n..9 + 2 * n)
        .ok_or_else(|| bad(format!("cut inside the length table of {n} records")))?;
    if let Some(i) = topics.iter().position(|&t| topic_at(t).is_none()) {
        return Err(bad(format!(
            "record {i} has topic index {}, not a bus topic",
            topics[i]
        )));
    }
    let table_start = 9 + 2 * n;
    let mut points: Vec<u32> = Vec::with_capacity(d);
    for k in 0..d {
        let p = u32_at(table_start + 4 * k, "the interleaving table")?;
        if p > n || points.last().is_some_and(|&q: &u32| p < q as usize) {
            return Err(bad(format!(
                "interleaving point {k} is {p} (non-decreasing, at most {n} expected)"
            )));
        }
        points.push(p as u32);
    }
    let payload = &block[table_start + 4 * d..];
    let total: usize = lens.iter().map(|&l| usize::from(l)).sum();
    if total != payload.len() {
        return Err(bad(format!(
            "the lengths add up to {total} body bytes but {} follow",
            payload.len()
        )));
    }
    let base = arena.len();
    arena.resize(base + total, 0);
    let starts = record_starts(lens, base);
    let mut pos = 0usize;
    for mine in by_topic(topics).values() {
        let max_len = mine.iter().map(|&i| usize::from(lens[i])).max().unwrap_or(0);
        for j in 0..max_len {
            let mut previous: Option<usize> = None;
            for &i in mine.iter() {
                let same_len_previous = previous.filter(|&p| lens[p] == lens[i]);
                previous = Some(i);
                if j >= usize::from(lens[i]) {
                    continue;
                }
                // Previous bodies of the topic are already decoded at column j.
                let reference = same_len_previous.map_or(0, |p| arena[starts[p] + j]);
                arena[starts[i] + j] = payload[pos] ^ reference;
                pos += 1;
            }
        }
    }
    let first_new = records.len();
    for i in 0..n {
        let range = starts[i]..starts[i] + usize::from(lens[i]);
        let (topic, replayed) = topic_at(topics[i]).unwrap_or((Topic::Tick, false));
        let Some(header) = body_header(&arena[range.clone()]) else {
            arena.truncate(base);
            records.truncate(first_new);
            return Err(BlockError::NoHeader { topic: topic.name() });
        };
        records.push(BlockRecord {
            topic,
            replayed,
            time_ns: header.time_us.saturating_mul(1000),
            seq: header.seq,
            range,
        });
    }
    interleaved.extend_from_slice(&points);
    Ok(())
}

/// One message of [`split_block`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlockMessage {
    /// Topic.
    pub topic: Topic,
    /// A replayed fsw output (what-if logs).
    pub replayed: bool,
    /// \[ns\] time.
    pub time_ns: u64,
    /// Header sequence number.
    pub seq: u32,
    /// The postcard body (decode with `sil::log::decode_bus`).
    pub body: Vec<u8>,
}

/// Every message of a block, owned: for tools and tests reading a log with the `mcap`
/// crate (the reader of this crate, `sil::log::stream_log`, expands blocks itself).
pub fn split_block(block: &[u8]) -> Result<Vec<BlockMessage>, BlockError> {
    let (mut arena, mut records) = (Vec::new(), Vec::new());
    decode_block(block, &mut arena, &mut records, &mut Vec::new())?;
    Ok(records
        .into_iter()
        .map(|r| BlockMessage {
            topic: r.topic,
            replayed: r.replayed,
            time_ns: r.time_ns,
            seq: r.seq,
            body: arena[r.range].to_vec(),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use interfaces::{BusMessage, TickSync};

    fn body(msg: &BusMessage) -> Vec<u8> {
        postcard::to_allocvec(msg).expect("encodes")
    }

    fn tick(k: u64) -> BusMessage {
        BusMessage::Tick(TickSync {
            header: Header {
                seq: k as u32,
                time_us: k * 10_000,
            },
            tick: k,
        })
    }

    #[test]
    fn header_prefix_is_the_decoded_header() {
        for k in [0u64, 1, 127, 128, 300_000, 1 << 40] {
            let m = tick(k);
            assert_eq!(body_header(&body(&m)), Some(*m.header()));
        }
        assert_eq!(body_header(&[]), None);
    }

    #[test]
    fn blocks_round_trip_with_varying_lengths_and_topics() {
        let mut b = BlockBuilder::default();
        let mut expected = Vec::new();
        // Tick bodies grow by a varint byte at k = 128 (seq) and 13 (time).
        for k in 0..300u64 {
            let m = tick(k * 7);
            b.push(Topic::Tick, false, &body(&m)).unwrap();
            expected.push((Topic::Tick, false, body(&m)));
            if k % 3 == 0 {
                // Another topic's record, with a Tick body: the block does not look inside.
                let other = body(&tick(k));
                b.push(Topic::Gyro, k % 2 == 0, &other).unwrap();
                expected.push((Topic::Gyro, k % 2 == 0, other));
                b.interleave_here();
            }
        }
        assert_eq!(b.first_time_ns(), 0);
        let mut bytes = Vec::new();
        b.encode(&mut bytes);
        let got = split_block(&bytes).unwrap();
        assert_eq!(got.len(), expected.len());
        for (g, (topic, replayed, body)) in got.iter().zip(&expected) {
            assert_eq!((g.topic, g.replayed, &g.body), (*topic, *replayed, body));
            assert_eq!(
                Some(Header {
                    seq: g.seq,
                    time_us: g.time_ns / 1000
                }),
                body_header(body)
            );
        }
        // A second decode into the same arena appends.
        let (mut arena, mut records, mut points) = (vec![9u8; 5], Vec::new(), Vec::new());
        decode_block(&bytes, &mut arena, &mut records, &mut points).unwrap();
        assert_eq!(points.len(), 100);
        assert_eq!(&points[..3], &[2, 6, 10]);
        assert_eq!(records[0].range.start, 5);
        assert_eq!(&arena[records[0].range.clone()], expected[0].2.as_slice());
    }

    #[test]
    fn malformed_blocks_are_errors_not_panics() {
        let mut b = BlockBuilder::default();
        for k in 0..20 {
            b.push(Topic::Tick, false, &body(&tick(k))).unwrap();
        }
        b.interleave_here();
        let mut bytes = Vec::new();
        b.encode(&mut bytes);
        for cut in 0..bytes.len() {
            assert!(split_block(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut wrong_topic = bytes.clone();
        wrong_topic[9] = 100;
        assert!(matches!(split_block(&wrong_topic), Err(BlockError::Malformed(_))));
        let mut wrong_format = bytes.clone();
        wrong_format[0] = 2;
        assert!(split_block(&wrong_format).unwrap_err().to_string().contains("format 2"));
        assert_eq!(
            b.push(Topic::Gyro, false, &[0xff; 200]),
            Err(BlockError::BodyTooLong {
                topic: "/plant/gyro",
                len: 200
            })
        );
        assert_eq!(
            b.push(Topic::Gyro, false, &[0xff]),
            Err(BlockError::NoHeader { topic: "/plant/gyro" })
        );
    }
}
