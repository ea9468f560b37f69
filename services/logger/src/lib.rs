//! The logger process: every sample of every topic, appended to one file per run (the format
//! of [`pneuservo_runlog`]), flushed every `logger.flush_interval_ms` and on shutdown.
//!
//! It needs no per-cycle wake-up: its subscribers have [`LOGGER_BUFFER`]-sample buffers, which it
//! drains every [`DRAIN_INTERVAL`]. Sequence gaps are counted per topic, logged and written into
//! the final [`LoggerStats`] record, never silently skipped.

use std::path::Path;
use std::time::{Duration, Instant};

use pneuservo_interfaces::ports::{Ports, Subscriber};
use pneuservo_runtime::stop::Stop;
use pneuservo_interfaces::topics::{
    CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, IO_STATUS, LOGGER_BUFFER, MEASUREMENT, OBSERVER_FRICTION, OPERATOR_CHANGE,
    OPERATOR_TRAJECTORY, PLANT_TRUTH,
};
use pneuservo_interfaces::{Role, ZeroCopySend};

// Readers that predate the log crate name these through the logger.
pub use pneuservo_runlog::{Log, LogEnd, LogHeader, LogWriter, Record};
use pneuservo_runlog::{ChangeRecord, LoggerStats, TopicLoss, TrajectoryRecord, FORMAT_VERSION};

/// How often the buffers are drained. At 30 k cycles/s a 4096-sample buffer lasts 140 ms.
pub const DRAIN_INTERVAL: Duration = Duration::from_millis(2);

#[derive(Debug, Clone)]
pub struct LoggerOptions {
    pub flush_interval: Duration,
    /// The config text to store in the header.
    pub config_toml: String,
    /// The design the run's services run, to store in the header.
    pub design: pneuservo_core::config::params::ResolvedDesign,
    /// The log file's mode (e.g. 0o640) and group (None: this process's group).
    pub file_mode: u32,
    pub group: Option<String>,
}

struct Tracked<T: std::fmt::Debug + ZeroCopySend + 'static> {
    name: &'static str,
    sub: Subscriber<T>,
    last_seq: Option<u64>,
    received: u64,
    lost: u64,
}

impl<T: std::fmt::Debug + Copy + ZeroCopySend + 'static> Tracked<T> {
    fn new(ports: &Ports, topic: &pneuservo_interfaces::Topic<T>) -> anyhow::Result<Tracked<T>> {
        let short = topic.name.trim_start_matches("pneuservo/");
        Ok(Tracked { name: short, sub: ports.subscriber(topic, LOGGER_BUFFER)?, last_seq: None, received: 0, lost: 0 })
    }

    /// Writes every pending sample; returns how many.
    fn drain(&mut self, log: &mut LogWriter, seq_of: impl Fn(&T) -> Option<u64>, record: impl Fn(&T) -> Record) -> anyhow::Result<usize> {
        let mut n = 0;
        while let Some(sample) = self.sub.receive().map_err(|e| anyhow::anyhow!("receive {}: {e:?}", self.name))? {
            let v = *sample.payload();
            drop(sample);
            if let Some(seq) = seq_of(&v) {
                if let Some(last) = self.last_seq {
                    if seq > last + 1 {
                        let gap = seq - last - 1;
                        self.lost += gap;
                        tracing::warn!(topic = self.name, seq, lost = gap, "samples lost (sequence gap)");
                    }
                }
                self.last_seq = Some(seq);
            }
            self.received += 1;
            log.write(&record(&v)).map_err(write_failed)?;
            n += 1;
        }
        Ok(n)
    }

    fn loss(&self) -> TopicLoss {
        TopicLoss { topic: self.name.to_string(), received: self.received, lost: self.lost }
    }
}

/// A failed write of the log, saying so plainly when the disk (or the file size limit) is full:
/// the service then exits with [`pneuservo_runtime::cli::EXIT_NO_SPACE`], which the launcher names.
fn write_failed(e: pneuservo_runlog::LogError) -> anyhow::Error {
    let e = anyhow::Error::new(e);
    if pneuservo_runtime::cli::is_no_space(&e) {
        e.context("cannot write the log: no space left (disk full, quota or file size limit); the log is readable up to its last whole record")
    } else {
        e.context("cannot write the log")
    }
}

/// Logs into `out` (created; it must not exist) until `stop` is set (by SIGTERM/SIGINT in the
/// service).
pub fn run(opts: &LoggerOptions, out: &Path, domain: &str, iceoryx2_config: Option<&Path>, stop: &Stop) -> anyhow::Result<LoggerStats> {
    let ports = Ports::new(domain, Role::Logger.name(), iceoryx2_config)?;
    let mut measurement = Tracked::new(&ports, &MEASUREMENT)?;
    let mut truth = Tracked::new(&ports, &PLANT_TRUTH)?;
    let mut state = Tracked::new(&ports, &ESTIMATOR_STATE)?;
    let mut friction = Tracked::new(&ports, &OBSERVER_FRICTION)?;
    let mut command = Tracked::new(&ports, &CONTROLLER_COMMAND)?;
    let mut trace = Tracked::new(&ports, &CONTROLLER_TRACE)?;
    let mut status = Tracked::new(&ports, &IO_STATUS)?;
    let mut trajectory = Tracked::new(&ports, &OPERATOR_TRAJECTORY)?;
    let mut change = Tracked::new(&ports, &OPERATOR_CHANGE)?;

    let created_unix_ms = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_millis() as u64);
    let header = LogHeader {
        format_version: FORMAT_VERSION,
        created_unix_ms,
        domain: domain.to_string(),
        config_toml: opts.config_toml.clone(),
        writer: format!("pneuservo-logger {}", env!("CARGO_PKG_VERSION")),
        design: Some(opts.design),
    };
    let mut log = LogWriter::create(out, &header)?;
    pneuservo_runtime::file_access::restrict(out, opts.file_mode, opts.group.as_deref())?;
    let lifecycle = ports.lifecycle_notifier()?;
    ports.announce_ready(&lifecycle, Role::Logger);
    tracing::info!(out = %out.display(), domain, "logger up");

    let mut last_flush = Instant::now();
    loop {
        // Read the token first: after it is set, one more full drain catches everything sent.
        let stopping = stop.requested();
        let mut n = 0;
        n += trajectory.drain(&mut log, |_| None, |t| Record::Trajectory(TrajectoryRecord::from(t)))?;
        n += change.drain(&mut log, |_| None, |c| Record::Change(ChangeRecord::from(c)))?;
        n += measurement.drain(&mut log, |s| Some(s.header.seq), |s| Record::Measurement(*s))?;
        n += truth.drain(&mut log, |s| Some(s.header.seq), |s| Record::Truth(*s))?;
        n += state.drain(&mut log, |s| Some(s.publish_count), |s| Record::State(*s))?;
        n += friction.drain(&mut log, |s| Some(s.publish_count), |s| Record::Friction(*s))?;
        n += trace.drain(&mut log, |s| Some(s.publish_count), |s| Record::Trace(*s))?;
        n += command.drain(&mut log, |s| Some(s.publish_count), |s| Record::Command(*s))?;
        n += status.drain(&mut log, |s| Some(s.header.seq), |s| Record::Status(*s))?;
        if stopping {
            break;
        }
        if last_flush.elapsed() >= opts.flush_interval {
            log.sync().map_err(write_failed)?;
            last_flush = Instant::now();
        }
        if n < LOGGER_BUFFER / 8 {
            std::thread::sleep(DRAIN_INTERVAL);
        }
    }
    let stats = LoggerStats {
        records: log.records(),
        topics: vec![measurement.loss(), truth.loss(), state.loss(), friction.loss(), command.loss(), trace.loss(), status.loss(), trajectory.loss(), change.loss()],
    };
    log.write(&Record::Stats(stats.clone())).map_err(write_failed)?;
    log.sync().map_err(write_failed)?;
    let lost: u64 = stats.topics.iter().map(|t| t.lost).sum();
    tracing::info!(records = stats.records, lost, "logger stopped");
    Ok(stats)
}
