//! The summary section put into a canonical order, with its CRC recomputed, so that the
//! file does not depend on mcap's `HashMap` order.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};

use mcap::records::op;

/// mcap 0.24 writes the summary's schema and channel records in `HashMap` order (random per
/// process). Sort each run of them by id and recompute the summary CRC; offsets and lengths
/// are unchanged since only the order within each group changes.
pub(super) fn canonicalize_summary(file: &mut File) -> std::io::Result<()> {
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
