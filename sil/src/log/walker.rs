//! [`super::stream_log`]'s walk over the records: channels, blocks expanded back into
//! bus order, chunk CRCs, damage detection, and the complete records of a chunk the
//! writer never ended.

use std::collections::BTreeMap;
use std::io::Read;
use std::ops::ControlFlow;

use interfaces::Topic;
use mcap::records::Record;

use super::reader::RECORD_LENGTH_LIMIT;
use super::{Damage, LogItem, MessageRef, StreamEnd, BUS_BLOCK_ENCODING};
use crate::bus_block::{decode_block, BlockRecord};

/// `/replay` + the topic's name, for the replayed records of a bus block (a message that
/// `sil replay` recomputed, [`BlockRecord::replayed`]).
fn replay_topic_name(topic: Topic) -> &'static str {
    static NAMES: std::sync::LazyLock<Vec<String>> =
        std::sync::LazyLock::new(|| Topic::ALL.iter().map(|t| format!("/replay{}", t.name())).collect());
    let i = Topic::ALL.iter().position(|t| *t == topic).unwrap_or_default();
    NAMES.get(i).map_or("/replay", String::as_str)
}

/// A channel as the reader sees it.
pub(super) struct ChannelInfo {
    topic: String,
    /// A bus-block channel.
    block: bool,
}

/// A bus message of a block, waiting for its turn: its body is `arena[range]`.
pub(super) struct Pending {
    topic: &'static str,
    time_ns: u64,
    seq: u32,
    range: std::ops::Range<usize>,
}

/// State of [`stream_log`](super::stream_log)'s walk over the records.
pub(super) struct Walker {
    pub(super) channels: BTreeMap<u16, ChannelInfo>,
    pub(super) end: StreamEnd,
    pub(super) last_time_ns: Option<u64>,
    pub(super) file_len: u64,
    pub(super) saw_header: bool,
    /// Bus messages of the last block not yet handed over, in order.
    pub(super) pending: std::collections::VecDeque<Pending>,
    /// Where the messages still expected after the last block go: how many of its
    /// records precede each.
    pub(super) points: std::collections::VecDeque<u32>,
    /// Records of the last block handed over.
    pub(super) released: u32,
    /// Bodies of the last block.
    pub(super) arena: Vec<u8>,
    pub(super) decoded: Vec<BlockRecord>,
    pub(super) decoded_points: Vec<u32>,
    /// The `sequence` the next bus block must have.
    pub(super) next_block_seq: u32,
}

impl Walker {
    pub(super) fn damage(&mut self, offset: u64, reason: String) {
        if self.end.damage.is_none() && !self.end.stopped_by_caller {
            self.end.damage = Some(Damage {
                offset,
                file_len: self.file_len,
                reason,
                last_time_ns: self.last_time_ns,
            });
        }
    }

    pub(super) fn record(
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
                if let Some(known) = self.channels.get(&c.id) {
                    if known.topic != c.topic || known.block != block {
                        // The writer declares each channel once; a second, different
                        // declaration is a damaged record read as a channel.
                        self.damage(
                            offset,
                            format!(
                                "channel {} is declared again as {:?} (it was {:?}): a damaged record",
                                c.id, c.topic, known.topic
                            ),
                        );
                        return ControlFlow::Break(());
                    }
                }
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
    pub(super) fn release(&mut self, on_item: &mut impl FnMut(LogItem<'_>) -> ControlFlow<()>) -> ControlFlow<()> {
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
    pub(super) fn chunk(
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
    /// The record length these fields give: the fixed fields, the compression name, the
    /// compressed size field and the data.
    fn record_len(&self) -> Option<u64> {
        (CHUNK_FIXED_FIELDS_LEN + self.compression.len() as u64 + 8).checked_add(self.compressed_size)
    }

    /// This is the placeholder header the mcap writer puts before a chunk's data while it
    /// writes it (sizes and CRC all ones), to be replaced when the chunk ends.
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
