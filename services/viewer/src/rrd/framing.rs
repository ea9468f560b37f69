//! The .rrd framing, checked before the SDK's decoder sees the file. The decoder trusts the
//! lengths in the file: it allocates what a message header or a compressed chunk claims (a
//! flipped bit in a length aborts the process for want of memory) and indexes past a footer that
//! claims more than one entry (a panic). These checks refuse such a file with an [`RrdError`]
//! instead; everything else about it is the decoder's to judge.
//!
//! A stream is a 12-byte stream header (`RRF2`, version, options), then messages of a 16-byte
//! header (kind, length; little-endian u64 each) and a payload; an end message (kind 0) is followed
//! by a 32-byte stream footer. Streams may be concatenated.

use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use super::RrdError;

const STREAM_HEADER_BYTES: u64 = 12;
const MESSAGE_HEADER_BYTES: u64 = 16;
const STREAM_FOOTER_BYTES: u64 = 32;
const KIND_END: u64 = 0;
const KIND_ARROW_MSG: u64 = 2;
/// A message kind above this is no message header: the decoder looks for a new stream there.
const KIND_MAX: u64 = 3;
/// An LZ4 block expands at most ~255-fold; a chunk that claims more is damaged.
const LZ4_MAX_RATIO: u64 = 256;

/// Walks the framing of `path` (`len` bytes) and refuses a length the file cannot hold.
pub fn check(path: &Path, len: u64) -> Result<(), RrdError> {
    let io = |source| RrdError::Io { path: path.to_path_buf(), source };
    let mut file = BufReader::new(std::fs::File::open(path).map_err(io)?);
    let mut pos = 0u64;
    'streams: while len - pos >= STREAM_HEADER_BYTES {
        // Not a stream header: the decoder refuses it (or, after a whole stream, stops there).
        let mut magic = [0u8; 4];
        file.seek(SeekFrom::Start(pos)).map_err(io)?;
        file.read_exact(&mut magic).map_err(io)?;
        if &magic != b"RRF2" {
            break;
        }
        pos += STREAM_HEADER_BYTES;
        while len - pos >= MESSAGE_HEADER_BYTES {
            let mut header = [0u8; 16];
            file.seek(SeekFrom::Start(pos)).map_err(io)?;
            file.read_exact(&mut header).map_err(io)?;
            let kind = u64::from_le_bytes(header[..8].try_into().unwrap_or_default());
            let size = u64::from_le_bytes(header[8..].try_into().unwrap_or_default());
            if kind > KIND_MAX {
                continue 'streams;
            }
            let at = pos;
            pos += MESSAGE_HEADER_BYTES;
            if size > len - pos {
                return Err(RrdError::Oversized { path: path.to_path_buf(), offset: at, claimed: size, remaining: len - pos });
            }
            if kind == KIND_ARROW_MSG {
                let mut message = vec![0u8; size as usize];
                file.read_exact(&mut message).map_err(io)?;
                check_chunk_sizes(&message).map_err(|problem| RrdError::Malformed { path: path.to_path_buf(), offset: at, problem })?;
            }
            pos += size;
            if kind == KIND_END {
                if len - pos >= STREAM_FOOTER_BYTES {
                    let mut footer = [0u8; 32];
                    file.seek(SeekFrom::Start(pos)).map_err(io)?;
                    file.read_exact(&mut footer).map_err(io)?;
                    let entries = u32::from_le_bytes(footer[28..].try_into().unwrap_or_default());
                    if &footer[20..28] == b"RRF2FOOT" && entries > 1 {
                        return Err(RrdError::Malformed {
                            path: path.to_path_buf(),
                            offset: pos,
                            problem: format!("its stream footer claims {entries} entries, but has room for one"),
                        });
                    }
                }
                pos = (pos + STREAM_FOOTER_BYTES).min(len);
                continue 'streams;
            }
        }
        break;
    }
    Ok(())
}

/// A chunk message (protobuf `ArrowMsg`: field 3 the uncompressed size, field 5 the payload)
/// must not claim more than its payload can expand to.
fn check_chunk_sizes(message: &[u8]) -> Result<(), String> {
    let mut at = 0usize;
    let (mut uncompressed, mut payload) = (0u64, 0u64);
    while at < message.len() {
        let key = varint(message, &mut at).ok_or("a field key runs past the message")?;
        match key & 7 {
            0 => {
                let value = varint(message, &mut at).ok_or("a number runs past the message")?;
                if key >> 3 == 3 {
                    uncompressed = value;
                }
            }
            1 => at += 8,
            2 => {
                let size = varint(message, &mut at).ok_or("a length runs past the message")?;
                if key >> 3 == 5 {
                    payload = size;
                }
                at = at.saturating_add(usize::try_from(size).unwrap_or(usize::MAX));
            }
            5 => at += 4,
            wire => return Err(format!("field {} has the unknown wire type {wire}", key >> 3)),
        }
    }
    if at > message.len() {
        return Err(format!("a field runs {} bytes past the message", at - message.len()));
    }
    if uncompressed > payload.saturating_mul(LZ4_MAX_RATIO).saturating_add(4096) {
        return Err(format!("its chunk claims {uncompressed} bytes uncompressed from {payload} compressed"));
    }
    Ok(())
}

/// A protobuf varint at `at`, advancing past it; `None` if it runs past the end or 10 bytes.
fn varint(bytes: &[u8], at: &mut usize) -> Option<u64> {
    let mut value = 0u64;
    for shift in 0..10 {
        let byte = *bytes.get(*at)?;
        *at += 1;
        value |= u64::from(byte & 0x7f) << (7 * shift);
        if byte & 0x80 == 0 {
            return Some(value);
        }
    }
    None
}

/// Whether `path` ends in an end-of-stream marker: the stream footer (its last 12 bytes are
/// `RRF2`, `FOOT` and the entry count) or, in a recording without chunks, an empty end message
/// (kind 0, length 0: 16 zero bytes). The decoder takes a stream cut at a message boundary for a
/// whole one.
pub fn ends_with_end_of_stream(path: &Path, len: u64) -> std::io::Result<bool> {
    if len < 16 {
        return Ok(false);
    }
    let mut file = std::fs::File::open(path)?;
    file.seek(SeekFrom::Start(len - 16))?;
    let mut tail = [0u8; 16];
    file.read_exact(&mut tail)?;
    Ok(&tail[4..12] == b"RRF2FOOT" || tail == [0u8; 16])
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_decode_and_stop_at_the_end() {
        let mut at = 0;
        assert_eq!(varint(&[0xac, 0x02, 0x05], &mut at), Some(300));
        assert_eq!(at, 2);
        assert_eq!(varint(&[0x80, 0x80], &mut 0), None);
    }

    #[test]
    fn a_chunk_may_not_claim_more_than_lz4_can_expand_to() {
        // uncompressed_size (field 3) = 1000, payload (field 5) of 10 bytes.
        let mut message = vec![3 << 3, 0xe8, 0x07, (5 << 3) | 2, 10];
        message.extend([0u8; 10]);
        assert_eq!(check_chunk_sizes(&message), Ok(()));
        let mut huge = vec![3 << 3, 0xff, 0xff, 0xff, 0xff, 0x0f, (5 << 3) | 2, 10];
        huge.extend([0u8; 10]);
        assert!(check_chunk_sizes(&huge).err().unwrap_or_default().contains("uncompressed"));
        assert!(check_chunk_sizes(&[(5 << 3) | 2, 10, 0]).err().unwrap_or_default().contains("past the message"));
    }
}
