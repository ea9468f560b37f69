//! What is wrong with an .rrd file [`read_rrd`](super::read_rrd) cannot read: each names the
//! file, where in it reading stopped, and why.

use std::path::PathBuf;

use re_log_encoding::rrd::DecodeError;

/// Why [`read_rrd`] could not read a file.
#[derive(Debug, thiserror::Error)]
pub enum RrdError {
    #[error("cannot read {path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path} is empty: not an .rrd (a recording starts with the `RRF2` stream header)")]
    Empty { path: PathBuf },
    #[error("{path} is not a readable .rrd: the message at byte {offset} does not decode: {source}")]
    Decode { path: PathBuf, offset: u64, source: DecodeError },
    #[error("{path} is not a readable .rrd: the chunk of the message at byte {offset} is invalid: {source}")]
    Chunk { path: PathBuf, offset: u64, source: rerun::log::ChunkError },
    #[error("{path} is damaged: the message at byte {offset} is malformed: {problem}")]
    Malformed { path: PathBuf, offset: u64, problem: String },
    #[error("{path} is damaged: the decoder gave up on the message at byte {offset}: {message}")]
    DecoderPanic { path: PathBuf, offset: u64, message: String },
    #[error("{path} is cut short or has trailing bytes: its messages end at byte {offset} of {len} (a partial message or garbage follows)")]
    Incomplete { path: PathBuf, offset: u64, len: u64 },
}
