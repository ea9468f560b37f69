//! The .rrd framing, checked before the SDK's decoder sees the file. The decoder trusts the
//! lengths in the file: it allocates what a message header or a compressed chunk claims (a
//! flipped bit in a length aborts the process for want of memory) and indexes past a footer that
//! claims more than one entry (a panic). These checks refuse such a file with an [`RrdError`], or
//! say where it is cut so that only the whole messages before are decoded; everything else about
//! it is the decoder's to judge.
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

/// Where a file is cut: the message at byte `offset` claims `claimed` bytes, `remaining` follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cut {
    pub offset: u64,
    pub claimed: u64,
    pub remaining: u64,
}

/// Walks the framing of `path` (`len` bytes). A message that claims more bytes than the file
/// holds is where the file is cut (a writer killed mid-message, or a damaged length): the
/// decoder must stop before it, so it is returned.
pub fn check(path: &Path, len: u64) -> Result<Option<Cut>, RrdError> {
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
                return Ok(Some(Cut { offset: at, claimed: size, remaining: len - pos }));
            }
            if kind == KIND_ARROW_MSG {
                let mut message = vec![0u8; size as usize];
                file.read_exact(&mut message).map_err(io)?;
                super::chunk::check(&message).map_err(|problem| RrdError::Malformed { path: path.to_path_buf(), offset: at, problem })?;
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
    Ok(None)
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
