//! The logger process: every sample of every topic, appended to one file per run (the format
//! of [`pneuservo_runlog`]), flushed every `logger.flush_interval_ms` and on shutdown.
//!
//! It needs no per-cycle wake-up: its subscribers have [`LOGGER_BUFFER`]-sample buffers, which it
//! drains every [`DRAIN_INTERVAL`]. Sequence gaps are counted per topic, logged and written into
//! the final [`LoggerStats`] record, never silently skipped. The disk is written on a thread of
//! its own ([`disk`]), so a slow disk never holds the drain.

pub mod disk;

use std::path::Path;
use std::time::Duration;

use anyhow::Context as _;

use pneuservo_interfaces::ports::{Ports, Subscriber};
use pneuservo_runtime::stop::Stop;
use pneuservo_interfaces::topics::{
    CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, IO_STATUS, LOGGER_BUFFER, MEASUREMENT, OBSERVER_FRICTION, OPERATOR_CHANGE,
    OPERATOR_TRAJECTORY, PLANT_TRUTH,
};
use pneuservo_interfaces::samples::CycleFlags;
use pneuservo_interfaces::{Role, ZeroCopySend};

// Readers that predate the log crate name these through the logger.
pub use pneuservo_runlog::{Log, LogEnd, LogHeader, LogWriter, Record};
use disk::DiskWriter;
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
    /// Sequence gaps: (the seq after the gap, samples missing).
    gaps: Vec<(u64, u64)>,
}

/// What the logger needs of a sample's sequence.
#[derive(Debug, Clone, Copy)]
struct Sequence {
    seq: u64,
    /// The clock master flagged this cycle `RESUMED`: the cycles before it were never run.
    resumed: bool,
}

impl<T: std::fmt::Debug + Copy + ZeroCopySend + 'static> Tracked<T> {
    fn new(ports: &Ports, topic: &pneuservo_interfaces::Topic<T>) -> anyhow::Result<Tracked<T>> {
        let short = topic.name.trim_start_matches("pneuservo/");
        Ok(Tracked { name: short, sub: ports.subscriber(topic, LOGGER_BUFFER)?, last_seq: None, received: 0, gaps: Vec::new() })
    }

    /// Hands every pending sample to the disk writer; returns how many. A cycle flagged resumed goes into
    /// `resumed`, so that the gap before it counts on no topic.
    fn drain(&mut self, log: &mut DiskWriter, resumed: &mut Vec<u64>, seq_of: impl Fn(&T) -> Option<Sequence>, record: impl Fn(&T) -> Record) -> anyhow::Result<usize> {
        let mut n = 0;
        while let Some(sample) = self.sub.receive().map_err(|e| anyhow::anyhow!("receive {}: {e:?}", self.name))? {
            let v = *sample.payload();
            drop(sample);
            if let Some(Sequence { seq, resumed: here }) = seq_of(&v) {
                if here {
                    resumed.push(seq);
                }
                if let Some(last) = self.last_seq {
                    if seq > last + 1 {
                        let gap = seq - last - 1;
                        self.gaps.push((seq, gap));
                        // The truth of a resumed cycle is sent before its measurement: its gap is
                        // judged once the run is over.
                        if !here && self.name != PLANT_TRUTH.short_name() {
                            tracing::warn!(topic = self.name, seq, lost = gap, "samples lost (sequence gap)");
                        }
                    }
                }
                self.last_seq = Some(seq);
            }
            self.received += 1;
            log.push(record(&v));
            n += 1;
        }
        Ok(n)
    }

    /// The topic's losses: its gaps but those before a cycle the clock master resumed at
    /// (`resumed`: empty for a topic counted by its publisher's own count).
    fn loss(&self, resumed: &[u64]) -> TopicLoss {
        let lost = self.gaps.iter().filter(|(seq, _)| !resumed.contains(seq)).map(|(_, n)| n).sum();
        if lost > 0 && self.name == PLANT_TRUTH.short_name() {
            tracing::warn!(topic = self.name, lost, "samples lost (sequence gaps)");
        }
        TopicLoss { topic: self.name.to_string(), received: self.received, lost }
    }
}

fn cycle_seq(seq: u64) -> Option<Sequence> {
    Some(Sequence { seq, resumed: false })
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
    let log = LogWriter::create(out, &header)?;
    pneuservo_runtime::file_access::restrict(out, opts.file_mode, opts.group.as_deref())?;
    let mut log = DiskWriter::spawn(log, opts.flush_interval).context("cannot start the log's writer thread")?;
    let lifecycle = ports.lifecycle_notifier()?;
    ports.announce_ready(&lifecycle, Role::Logger);
    tracing::info!(out = %out.display(), domain, "logger up");

    // The cycles a restarted clock master picked up at.
    let mut resumed: Vec<u64> = Vec::new();
    loop {
        // Read the token first: after it is set, one more full drain catches everything sent.
        let stopping = stop.requested();
        let mut n = 0;
        n += trajectory.drain(&mut log, &mut resumed, |_| None, |t| Record::Trajectory(TrajectoryRecord::from(t)))?;
        n += change.drain(&mut log, &mut resumed, |_| None, |c| Record::Change(ChangeRecord::from(c)))?;
        n += measurement.drain(&mut log, &mut resumed, |s| Some(Sequence { seq: s.header.seq, resumed: s.status.contains(CycleFlags::RESUMED) }), |s| Record::Measurement(*s))?;
        n += truth.drain(&mut log, &mut resumed, |s| cycle_seq(s.header.seq), |s| Record::Truth(*s))?;
        n += state.drain(&mut log, &mut resumed, |s| cycle_seq(s.publish_count), |s| Record::State(*s))?;
        n += friction.drain(&mut log, &mut resumed, |s| cycle_seq(s.publish_count), |s| Record::Friction(*s))?;
        n += trace.drain(&mut log, &mut resumed, |s| cycle_seq(s.publish_count), |s| Record::Trace(*s))?;
        n += command.drain(&mut log, &mut resumed, |s| cycle_seq(s.publish_count), |s| Record::Command(*s))?;
        n += status.drain(&mut log, &mut resumed, |s| Some(Sequence { seq: s.header.seq, resumed: s.flags.contains(CycleFlags::RESUMED) }), |s| Record::Status(*s))?;
        if stopping {
            break;
        }
        log.send().map_err(write_failed)?;
        if n < LOGGER_BUFFER / 8 {
            std::thread::sleep(DRAIN_INTERVAL);
        }
    }
    let stats = LoggerStats {
        records: log.records(),
        // The stages' topics are counted by their publisher's own count, not by cycle.
        topics: vec![
            measurement.loss(&resumed),
            truth.loss(&resumed),
            state.loss(&[]),
            friction.loss(&[]),
            command.loss(&[]),
            trace.loss(&[]),
            status.loss(&resumed),
            trajectory.loss(&[]),
            change.loss(&[]),
        ],
    };
    log.push(Record::Stats(stats.clone()));
    log.finish().map_err(write_failed)?;
    let lost: u64 = stats.topics.iter().map(|t| t.lost).sum();
    tracing::info!(records = stats.records, lost, "logger stopped");
    Ok(stats)
}
