//! One frame: `len u32 LE | crc u32 LE | payload`, the CRC32 (IEEE) of the payload. The header
//! and every record are framed alike.

use std::io::Write;

/// The length and CRC fields before a payload.
pub const FRAME_HEAD_LEN: usize = 8;
/// Largest record accepted by the reader (a larger length field is corruption).
pub const MAX_RECORD_LEN: usize = 1 << 20;

/// Why no whole, valid frame starts at an offset.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// The file ends inside the frame: `bytes` are there of the `needed` it takes.
    #[error("cut short: {bytes} of {needed} bytes")]
    Short { bytes: u64, needed: u64 },
    #[error("length field {len} over the limit of {max} bytes")]
    TooLong { len: u64, max: u64 },
    #[error("CRC mismatch (stored {stored:#010x}, payload's {computed:#010x})")]
    Crc { stored: u32, computed: u32 },
}

/// Writes `payload` as one frame.
pub fn write_frame(out: &mut impl Write, payload: &[u8]) -> std::io::Result<()> {
    out.write_all(&(payload.len() as u32).to_le_bytes())?;
    out.write_all(&crc32fast::hash(payload).to_le_bytes())?;
    out.write_all(payload)
}

/// The payload of the frame at `bytes[at..]`, whose length may be at most `max_len`.
pub fn read_frame(bytes: &[u8], at: usize, max_len: usize) -> Result<&[u8], FrameError> {
    let rest = bytes.get(at..).unwrap_or_default();
    let Some(head) = rest.get(..FRAME_HEAD_LEN) else {
        return Err(FrameError::Short { bytes: rest.len() as u64, needed: FRAME_HEAD_LEN as u64 });
    };
    let len = u32::from_le_bytes([head[0], head[1], head[2], head[3]]) as usize;
    let stored = u32::from_le_bytes([head[4], head[5], head[6], head[7]]);
    if len > max_len {
        return Err(FrameError::TooLong { len: len as u64, max: max_len as u64 });
    }
    let Some(payload) = rest.get(FRAME_HEAD_LEN..FRAME_HEAD_LEN + len) else {
        return Err(FrameError::Short { bytes: rest.len() as u64, needed: (FRAME_HEAD_LEN + len) as u64 });
    };
    let computed = crc32fast::hash(payload);
    if computed != stored {
        return Err(FrameError::Crc { stored, computed });
    }
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_reads_back_and_each_damage_is_named() {
        let mut bytes = Vec::new();
        write_frame(&mut bytes, b"hello").expect("write");
        assert_eq!(read_frame(&bytes, 0, 16), Ok(&b"hello"[..]));
        assert_eq!(read_frame(&bytes, 0, 4), Err(FrameError::TooLong { len: 5, max: 4 }));
        assert_eq!(read_frame(&bytes[..3], 0, 16), Err(FrameError::Short { bytes: 3, needed: 8 }));
        assert_eq!(read_frame(&bytes[..10], 0, 16), Err(FrameError::Short { bytes: 10, needed: 13 }));
        bytes[9] ^= 1;
        assert!(matches!(read_frame(&bytes, 0, 16), Err(FrameError::Crc { .. })));
        assert_eq!(read_frame(&bytes, 99, 16), Err(FrameError::Short { bytes: 0, needed: 8 }));
    }
}
