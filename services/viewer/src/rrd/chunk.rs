//! What a chunk message claims, checked before the SDK decodes it: the LZ4 block's
//! uncompressed size and the lengths in its Arrow IPC stream. The SDK and arrow allocate each
//! claimed size before reading it, so a flipped bit in one aborts the process for want of memory.

use re_log_encoding::external::lz4_flex;
use rerun::external::arrow;

/// `Compression::Lz4` of the protobuf `ArrowMsg`.
const LZ4: u64 = 2;
/// An LZ4 block expands at most ~255-fold; a chunk that claims more is damaged.
const LZ4_MAX_RATIO: u64 = 256;

/// A chunk message (protobuf `ArrowMsg`: field 2 the compression, 3 the uncompressed size, 5 the
/// payload) must not claim more than its payload can expand to, nor an Arrow IPC message longer
/// than what follows it.
pub fn check(message: &[u8]) -> Result<(), String> {
    let mut at = 0usize;
    let (mut compression, mut uncompressed, mut payload) = (0u64, 0u64, 0..0);
    while at < message.len() {
        let key = varint(message, &mut at).ok_or("a field key runs past the message")?;
        match key & 7 {
            0 => {
                let value = varint(message, &mut at).ok_or("a number runs past the message")?;
                match key >> 3 {
                    2 => compression = value,
                    3 => uncompressed = value,
                    _ => {}
                }
            }
            1 => at += 8,
            2 => {
                let size = varint(message, &mut at).ok_or("a length runs past the message")?;
                let end = at.saturating_add(usize::try_from(size).unwrap_or(usize::MAX));
                if key >> 3 == 5 {
                    payload = at..end;
                }
                at = end;
            }
            5 => at += 4,
            wire => return Err(format!("field {} has the unknown wire type {wire}", key >> 3)),
        }
    }
    if at > message.len() {
        return Err(format!("a field runs {} bytes past the message", at - message.len()));
    }
    let payload = &message[payload];
    if compression != LZ4 {
        return check_ipc(payload);
    }
    let most = (payload.len() as u64).saturating_mul(LZ4_MAX_RATIO).saturating_add(4096);
    if uncompressed > most {
        return Err(format!("its chunk claims {uncompressed} bytes uncompressed from {} compressed", payload.len()));
    }
    let ipc = lz4_flex::block::decompress(payload, uncompressed as usize).map_err(|e| format!("its chunk does not decompress: {e}"))?;
    check_ipc(&ipc)
}

/// An Arrow IPC stream: messages of a length-prefixed flatbuffer header (optionally after the
/// 0xFFFFFFFF continuation marker) and a body of the header's `bodyLength`, up to a zero length.
/// Arrow's reader allocates both lengths before reading them.
fn check_ipc(ipc: &[u8]) -> Result<(), String> {
    let mut at = 0usize;
    let word = |at: &mut usize| -> Option<i32> {
        let bytes = ipc.get(*at..*at + 4)?;
        *at += 4;
        Some(i32::from_le_bytes(bytes.try_into().ok()?))
    };
    while at < ipc.len() {
        let mut meta_len = word(&mut at).ok_or("its Arrow data ends inside a message length")?;
        if meta_len == -1 {
            meta_len = word(&mut at).ok_or("its Arrow data ends inside a message length")?;
        }
        if meta_len == 0 {
            break;
        }
        let meta_len = usize::try_from(meta_len).map_err(|_| format!("an Arrow message claims a length of {meta_len}"))?;
        let meta = ipc.get(at..at.saturating_add(meta_len)).ok_or(format!(
            "an Arrow message header claims {meta_len} bytes, {} follow",
            ipc.len() - at
        ))?;
        at += meta_len;
        let message = arrow::ipc::root_as_message(meta).map_err(|e| format!("an Arrow message header does not parse: {e}"))?;
        let body = usize::try_from(message.bodyLength()).map_err(|_| format!("an Arrow message claims a body of {}", message.bodyLength()))?;
        if body > ipc.len() - at {
            return Err(format!("an Arrow message claims a body of {body} bytes, {} follow", ipc.len() - at));
        }
        at += body;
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
        // Uncompressed (no field 2), uncompressed_size (field 3) = 1000, a payload (field 5) of
        // 10 bytes: an empty IPC stream.
        let mut message = vec![3 << 3, 0xe8, 0x07, (5 << 3) | 2, 10];
        message.extend([0u8; 10]);
        assert_eq!(check(&message), Ok(()));
        // LZ4 (field 2 = 2) claiming ~34 GB from 10 bytes.
        let mut huge = vec![2 << 3, 2, 3 << 3, 0xff, 0xff, 0xff, 0xff, 0x7f, (5 << 3) | 2, 10];
        huge.extend([0u8; 10]);
        assert!(check(&huge).err().unwrap_or_default().contains("uncompressed"), "{:?}", check(&huge));
        assert!(check(&[(5 << 3) | 2, 10, 0]).err().unwrap_or_default().contains("past the message"));
    }

    #[test]
    fn an_arrow_message_may_not_claim_more_than_follows() {
        // The continuation marker, then a header length of 2^30 bytes.
        let claim = [0xff, 0xff, 0xff, 0xff, 0x00, 0x00, 0x00, 0x40];
        let mut message = vec![(5 << 3) | 2, claim.len() as u8];
        message.extend(claim);
        assert!(check(&message).err().unwrap_or_default().contains("claims 1073741824 bytes"), "{:?}", check(&message));
    }
}
