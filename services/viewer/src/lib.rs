//! pneuservo viewer bridge: the loop's traces in a Rerun viewer.
//!
//! The bridge process subscribes to the topics of docs/design.md §6, joins their samples by `seq`
//! ([`pneuservo_runlog::CycleJoin`]), makes one [`ViewerCycle`] of each cycle and hands it to a [`Recorder`], which batches cycles and sends them column-wise
//! (`send_columns`) on a cycle-time and a `seq` timeline, with optional decimation, styled series
//! and a default blueprint. Where the data goes is a [`ViewerMode`]:
//! `spawn | connect[=URL] | save=FILE | off`.
//!
//! ```no_run
//! use pneuservo_viewer::{Recorder, RecorderOptions, ViewerCycle, ViewerMode};
//! # fn main() -> Result<(), pneuservo_viewer::ViewerError> {
//! let mode: ViewerMode = "save=run.rrd".parse()?;
//! let mut rec = Recorder::open(&mode, &RecorderOptions::new("run-2024-06-01T10-00-00"))?;
//! eprintln!("viewer: {}", rec.destination());
//! rec.push(&ViewerCycle::empty(0, 0))?;
//! rec.finish(std::time::Duration::from_secs(5))?;
//! # Ok(()) }
//! ```

use std::path::PathBuf;

pub mod batch;
pub mod blueprint;
pub mod cli;
pub mod cpu;
pub mod cycle;
pub mod from_log;
pub mod inspect;
pub mod live;
pub mod mode;
pub mod offline;
pub mod recorder;
pub mod rrd;
pub mod series;

pub use crate::blueprint::{default_blueprint, default_layout, send_default_blueprint};
pub use crate::cycle::ViewerCycle;
pub use crate::from_log::log_to_rrd;
pub use crate::live::{run_live, LiveStats};
pub use crate::offline::record_run;
pub use crate::mode::{ModeError, ViewerMode};
pub use crate::recorder::{
    new_recording_id, BlueprintPolicy, Destination, Recorder, RecorderOptions, RecorderStats, APPLICATION_ID, TIMELINE_SEQ, TIMELINE_TIME,
};
pub use crate::series::{Series, SERIES};
pub use crate::cli::{run, Cli};
pub use crate::rrd::RrdError;

/// Everything that can go wrong in the viewer bridge.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    #[error(transparent)]
    Mode(#[from] ModeError),
    #[error("rerun: {0}")]
    Recording(#[from] rerun::RecordingStreamError),
    #[error("rerun serialization: {0}")]
    Serialization(#[from] rerun::SerializationError),
    #[error("rerun sink flush: {0}")]
    Flush(#[from] rerun::sink::SinkFlushError),
    #[error("rerun chunk: {0}")]
    Chunk(#[from] rerun::log::ChunkError),
    #[error(transparent)]
    Rrd(#[from] RrdError),
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("blueprint: {0}")]
    Blueprint(String),
    #[error("config {path}: {message}")]
    Config { path: PathBuf, message: String },
    /// The bridge's own `--config`/`--set` do not resolve (the text names file, key and value).
    #[error("{0}")]
    Settings(String),
    #[error("{0}")]
    Ipc(String),
}
