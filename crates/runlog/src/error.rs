//! Why a log cannot be written, or read at all (a damaged record is no error: see
//! [`crate::LogEnd`]).

use crate::frame::FrameError;
use crate::header::{FORMAT_VERSION, MAGIC, PREAMBLE_LEN};

#[derive(Debug, thiserror::Error)]
pub enum LogError {
    // The io::Error is the source: `{:#}` prints it after the path, so it is not repeated here.
    #[error("{path}")]
    Io { path: String, source: std::io::Error },
    #[error("{path}: not a pneuservo log (bad magic: the file does not start with {:?})", String::from_utf8_lossy(MAGIC))]
    Magic { path: String },
    #[error("{path}: {len} bytes, shorter than a log's {PREAMBLE_LEN}-byte preamble (magic and version)")]
    Short { path: String, len: usize },
    #[error("{path}: log format version {found}, this build reads {FORMAT_VERSION} and 7 to 2")]
    Version { path: String, found: u32 },
    #[error("{path}: the header at offset {PREAMBLE_LEN} is damaged ({why})")]
    Header { path: String, why: HeaderDamage },
    #[error("encode record: {0}")]
    Encode(#[from] postcard::Error),
}

/// What is wrong with a header frame.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HeaderDamage {
    #[error("frame {0}")]
    Frame(FrameError),
    #[error("does not decode: {0}")]
    Decode(String),
}
