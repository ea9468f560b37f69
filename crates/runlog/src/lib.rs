//! The log file of a run, and the one join of its samples into cycles.
//!
//! ```text
//! magic          8 bytes  "PNEULOG\0"
//! version        u32 LE   FORMAT_VERSION
//! header frame   len u32 LE | crc u32 LE (CRC32 IEEE of the bytes) | postcard(LogHeader)
//! record frame*  len u32 LE | crc u32 LE (CRC32 IEEE of the payload) | payload = postcard(Record)
//! ```
//! postcard (not bincode: its last release is a tombstone) writes f64 as its 8 little-endian
//! bytes, so a logged value keeps its bits. A reader tolerates a truncated last record (power
//! cut, SIGKILL) and reports it; a record with a bad CRC ends the readable part and is reported.
//! Either way the records before it are returned.
//!
//! The writer is the logger's ([`LogWriter`]); the readers are `pneuservo log export`, the
//! launcher's reports and `pneuservo-viewer log to-rrd`. All of them see a run as
//! [`JoinedCycle`]s: the samples of one `seq`, from [`Log::cycles`] or, live, from a
//! [`CycleJoin`], with what a cycle lacks named by [`Topics`].

mod counts;
mod error;
mod format_v2;
mod old_record;
mod format_v3;
mod format_v4;
mod format_v5;
mod format_v6;
mod format_v7;
mod frame;
mod header;
mod join;
mod offline;
mod projection;
mod reader;
mod record;
mod topics;
mod writer;

pub use counts::TopicCount;
pub use error::{HeaderDamage, LogError};
pub use frame::{read_frame, write_frame, FrameError, FRAME_HEAD_LEN, MAX_RECORD_LEN};
pub use header::{LogHeader, StoredConfigError, FORMAT_VERSION, MAGIC, PREAMBLE_LEN};
pub use join::{CycleJoin, CycleSample, Cycles, JoinedCycle};
pub use projection::TRACE_ROW_NEEDS;
pub use reader::{Log, LogEnd};
pub use record::{ChangeRecord, LoggerStats, Record, TopicLoss, TrajectoryRecord};
pub use topics::Topics;
pub use writer::LogWriter;
