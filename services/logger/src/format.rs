//! The log file of a run.
//!
//! ```text
//! magic          8 bytes  "PNEULOG\0"
//! version        u32 LE   FORMAT_VERSION
//! header_len     u32 LE
//! header_crc     u32 LE   CRC32 (IEEE) of the header bytes
//! header         postcard(LogHeader): format version, domain, start time, the config TOML
//! record*        len u32 LE | crc u32 LE (CRC32 of the payload) | payload = postcard(Record)
//! ```
//! postcard (not bincode: its last release is a tombstone) writes f64 as its 8 little-endian
//! bytes, so a logged value keeps its bits. A reader tolerates a truncated last record (power
//! cut, SIGKILL) and reports it; a record with a bad CRC ends the readable part and is reported.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use pneuservo_interfaces::topics::{CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, IO_STATUS, MEASUREMENT, OBSERVER_FRICTION, PLANT_TRUTH};
use pneuservo_interfaces::{
    ControllerTrace, EstimatorState, IoStatus, Measurement, ObserverFriction, OperatorTrajectory, PlantTruth, ValveCommand,
};
use serde::{Deserialize, Serialize};

pub const MAGIC: &[u8; 8] = b"PNEULOG\0";
pub const FORMAT_VERSION: u32 = 2;
/// Largest record accepted by the reader (a larger length field is corruption).
pub const MAX_RECORD_LEN: usize = 1 << 20;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogHeader {
    pub format_version: u32,
    /// Wall-clock start of the log, ms since the Unix epoch.
    pub created_unix_ms: u64,
    pub domain: String,
    /// The config as the services read it (empty: the built-in defaults).
    pub config_toml: String,
    /// `pneuservo-logger <version>`.
    pub writer: String,
}

impl LogHeader {
    /// The validated parameters of the config stored in the header: what the run ran with.
    pub fn params(&self) -> Result<pneuservo_core::params::Params, StoredConfigError> {
        let config = pneuservo_core::config::Config::from_toml_str(&self.config_toml)?;
        Ok(pneuservo_core::params::Params::new(&config)?)
    }
}

/// The config stored in a log header does not parse or validate (a log of another version).
#[derive(Debug, thiserror::Error)]
pub enum StoredConfigError {
    #[error("config stored in the log: {0}")]
    Parse(#[from] toml::de::Error),
    #[error("config stored in the log: {0}")]
    Invalid(#[from] pneuservo_core::params::ParamError),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryRecord {
    pub generation: u64,
    pub start_seq: u64,
    pub spec: String,
}

impl From<&OperatorTrajectory> for TrajectoryRecord {
    fn from(t: &OperatorTrajectory) -> Self {
        TrajectoryRecord { generation: t.generation, start_seq: t.header.seq, spec: t.spec_str().to_string() }
    }
}

/// Samples lost on one topic, as the logger counted them from seq gaps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicLoss {
    pub topic: String,
    pub received: u64,
    pub lost: u64,
}

/// Written by the logger when it stops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoggerStats {
    pub records: u64,
    pub topics: Vec<TopicLoss>,
}

/// One logged sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Record {
    Measurement(Measurement),
    Truth(PlantTruth),
    State(EstimatorState),
    Friction(ObserverFriction),
    Command(ValveCommand),
    Trace(ControllerTrace),
    Status(IoStatus),
    Trajectory(TrajectoryRecord),
    Stats(LoggerStats),
}

impl Record {
    /// The topic's short name and the sample's sequence number: `seq` for the clock master's
    /// topics (published every cycle), the publish count for the stages' (a stage can skip a cycle
    /// it never received, which is no loss of the log).
    pub fn topic_seq(&self) -> Option<(&'static str, u64)> {
        Some(match self {
            Record::Measurement(s) => (MEASUREMENT.short_name(), s.header.seq),
            Record::Truth(s) => (PLANT_TRUTH.short_name(), s.header.seq),
            Record::State(s) => (ESTIMATOR_STATE.short_name(), s.publish_count),
            Record::Friction(s) => (OBSERVER_FRICTION.short_name(), s.publish_count),
            Record::Command(s) => (CONTROLLER_COMMAND.short_name(), s.publish_count),
            Record::Trace(s) => (CONTROLLER_TRACE.short_name(), s.publish_count),
            Record::Status(s) => (IO_STATUS.short_name(), s.header.seq),
            Record::Trajectory(_) | Record::Stats(_) => return None,
        })
    }
}

#[derive(Debug, thiserror::Error)]
pub enum LogError {
    // The io::Error is the source: `{:#}` prints it after the path, so it is not repeated here.
    #[error("{path}")]
    Io { path: String, source: std::io::Error },
    #[error("{path}: not a pneuservo log (bad magic)")]
    Magic { path: String },
    #[error("{path}: log format version {found}, this build reads {FORMAT_VERSION}")]
    Version { path: String, found: u32 },
    #[error("{path}: the header is damaged ({why})")]
    Header { path: String, why: String },
    #[error("encode record: {0}")]
    Encode(#[from] postcard::Error),
}

/// Appends framed records to a log file.
#[derive(Debug)]
pub struct LogWriter {
    out: BufWriter<File>,
    path: String,
    scratch: Vec<u8>,
    records: u64,
}

impl LogWriter {
    /// Creates the file (it must not exist) and writes the header.
    pub fn create(path: &Path, header: &LogHeader) -> Result<LogWriter, LogError> {
        let p = path.display().to_string();
        let io = |source| LogError::Io { path: p.clone(), source };
        let file = std::fs::OpenOptions::new().write(true).create_new(true).open(path).map_err(io)?;
        let mut out = BufWriter::with_capacity(1 << 16, file);
        let bytes = postcard::to_stdvec(header)?;
        out.write_all(MAGIC).map_err(io)?;
        out.write_all(&FORMAT_VERSION.to_le_bytes()).map_err(io)?;
        out.write_all(&(bytes.len() as u32).to_le_bytes()).map_err(io)?;
        out.write_all(&crc32fast::hash(&bytes).to_le_bytes()).map_err(io)?;
        out.write_all(&bytes).map_err(io)?;
        out.flush().map_err(io)?;
        Ok(LogWriter { out, path: p, scratch: Vec::with_capacity(512), records: 0 })
    }

    pub fn write(&mut self, record: &Record) -> Result<(), LogError> {
        self.scratch.clear();
        let payload = postcard::to_extend(record, std::mem::take(&mut self.scratch))?;
        let io = |source| LogError::Io { path: self.path.clone(), source };
        self.out.write_all(&(payload.len() as u32).to_le_bytes()).map_err(io)?;
        self.out.write_all(&crc32fast::hash(&payload).to_le_bytes()).map_err(io)?;
        self.out.write_all(&payload).map_err(io)?;
        self.scratch = payload;
        self.records += 1;
        Ok(())
    }

    pub fn records(&self) -> u64 {
        self.records
    }

    /// Hands the buffered records to the OS.
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.out.flush().map_err(|source| LogError::Io { path: self.path.clone(), source })
    }

    /// Flushes and waits until the data is on disk.
    pub fn sync(&mut self) -> Result<(), LogError> {
        self.flush()?;
        self.out.get_ref().sync_data().map_err(|source| LogError::Io { path: self.path.clone(), source })
    }
}

/// How the readable part of a log ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogEnd {
    /// Every byte belongs to a whole, valid record.
    Clean,
    /// The last record is cut short (power cut, SIGKILL): `bytes` bytes at `offset` ignored.
    Truncated { offset: u64, bytes: u64 },
    /// A record failed its CRC or did not decode: the rest from `offset` is ignored.
    Corrupt { offset: u64, why: String },
}

/// A log as read.
#[derive(Debug, Clone)]
pub struct Log {
    pub header: LogHeader,
    pub records: Vec<Record>,
    pub end: LogEnd,
}

/// Per-topic count of samples and of seq gaps, over the records as read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicCount {
    pub topic: &'static str,
    pub received: u64,
    pub lost: u64,
    pub first_seq: u64,
    pub last_seq: u64,
}

impl Log {
    pub fn read(path: &Path) -> Result<Log, LogError> {
        let p = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| LogError::Io { path: p.clone(), source })?;
        Log::parse(&bytes, &p)
    }

    pub fn parse(bytes: &[u8], path: &str) -> Result<Log, LogError> {
        if bytes.len() < 20 || &bytes[..8] != MAGIC {
            return Err(LogError::Magic { path: path.to_string() });
        }
        let u32_at = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let version = u32_at(8);
        if version != FORMAT_VERSION {
            return Err(LogError::Version { path: path.to_string(), found: version });
        }
        let header_len = u32_at(12) as usize;
        let header_crc = u32_at(16);
        let header_err = |why: String| LogError::Header { path: path.to_string(), why };
        let header_bytes = bytes.get(20..20 + header_len).ok_or_else(|| header_err("cut short".into()))?;
        if crc32fast::hash(header_bytes) != header_crc {
            return Err(header_err("CRC mismatch".into()));
        }
        let header: LogHeader = postcard::from_bytes(header_bytes).map_err(|e| header_err(e.to_string()))?;
        let mut records = Vec::new();
        let mut at = 20 + header_len;
        let end = loop {
            let rest = bytes.len() - at;
            if rest == 0 {
                break LogEnd::Clean;
            }
            if rest < 8 {
                break LogEnd::Truncated { offset: at as u64, bytes: rest as u64 };
            }
            let len = u32_at(at) as usize;
            let crc = u32_at(at + 4);
            if len > MAX_RECORD_LEN {
                break LogEnd::Corrupt { offset: at as u64, why: format!("record length {len}") };
            }
            if rest - 8 < len {
                break LogEnd::Truncated { offset: at as u64, bytes: rest as u64 };
            }
            let payload = &bytes[at + 8..at + 8 + len];
            if crc32fast::hash(payload) != crc {
                break LogEnd::Corrupt { offset: at as u64, why: "CRC mismatch".into() };
            }
            match postcard::from_bytes::<Record>(payload) {
                Ok(r) => records.push(r),
                Err(e) => break LogEnd::Corrupt { offset: at as u64, why: e.to_string() },
            }
            at += 8 + len;
        };
        Ok(Log { header, records, end })
    }

    /// Samples and seq gaps per per-cycle topic (topics never seen are left out).
    pub fn topic_counts(&self) -> Vec<TopicCount> {
        let mut counts: Vec<TopicCount> = Vec::new();
        let mut seqs: Vec<Vec<u64>> = Vec::new();
        for r in &self.records {
            if let Some((topic, seq)) = r.topic_seq() {
                let i = match counts.iter().position(|c| c.topic == topic) {
                    Some(i) => i,
                    None => {
                        counts.push(TopicCount { topic, received: 0, lost: 0, first_seq: seq, last_seq: seq });
                        seqs.push(Vec::new());
                        counts.len() - 1
                    }
                };
                seqs[i].push(seq);
            }
        }
        for (c, s) in counts.iter_mut().zip(seqs.iter_mut()) {
            s.sort_unstable();
            s.dedup();
            c.received = s.len() as u64;
            c.first_seq = s.first().copied().unwrap_or(0);
            c.last_seq = s.last().copied().unwrap_or(0);
            c.lost = s.windows(2).map(|w| w[1] - w[0] - 1).sum();
        }
        counts
    }

    /// Samples lost on all topics: seq gaps, plus cycles the clock master ran whose samples of a
    /// chain topic never reached the log.
    pub fn lost(&self) -> u64 {
        self.topic_counts().iter().map(|c| c.lost).sum()
    }

    /// The logger's own statistics record, if it stopped cleanly.
    pub fn logger_stats(&self) -> Option<&LoggerStats> {
        self.records.iter().rev().find_map(|r| match r {
            Record::Stats(s) => Some(s),
            _ => None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_interfaces::CycleHeader;

    fn sample_log(dir: &Path) -> std::path::PathBuf {
        let path = dir.join("t.pnlog");
        let _ = std::fs::remove_file(&path);
        let header = LogHeader { format_version: FORMAT_VERSION, created_unix_ms: 1, domain: "d".into(), config_toml: "[rig]\n".into(), writer: "test".into() };
        let mut w = LogWriter::create(&path, &header).expect("create");
        for seq in [0u64, 1, 2, 4] {
            let m = Measurement { header: CycleHeader { seq, t_ns: seq * 10 }, position_m: 0.1 + 0.2, velocity_m_s: f64::NAN, ..Default::default() };
            w.write(&Record::Measurement(m)).expect("write");
        }
        w.sync().expect("sync");
        path
    }

    #[test]
    fn round_trip_counts_gaps_and_tolerates_a_truncated_tail() {
        let dir = std::env::temp_dir().join(format!("pneuservo-logfmt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = sample_log(&dir);
        let log = Log::read(&path).expect("read");
        assert_eq!(log.end, LogEnd::Clean);
        assert_eq!(log.header.config_toml, "[rig]\n");
        assert_eq!(log.records.len(), 4);
        let Record::Measurement(m) = &log.records[0] else { panic!("measurement") };
        assert_eq!(m.position_m.to_bits(), (0.1f64 + 0.2).to_bits());
        assert!(m.velocity_m_s.is_nan());
        assert_eq!(log.topic_counts()[0].lost, 1);

        // Cut the file in the middle of the last record.
        let bytes = std::fs::read(&path).expect("bytes");
        let cut = &bytes[..bytes.len() - 5];
        let log = Log::parse(cut, "cut").expect("parse");
        assert_eq!(log.records.len(), 3);
        assert!(matches!(log.end, LogEnd::Truncated { .. }), "{:?}", log.end);

        // Flip a payload byte of the second record.
        let mut bad = bytes.clone();
        let header_len = u32::from_le_bytes([bad[12], bad[13], bad[14], bad[15]]) as usize;
        let first_len = u32::from_le_bytes([bad[20 + header_len], bad[21 + header_len], bad[22 + header_len], bad[23 + header_len]]) as usize;
        let second = 20 + header_len + 8 + first_len;
        bad[second + 10] ^= 0xff;
        let log = Log::parse(&bad, "bad").expect("parse");
        assert_eq!(log.records.len(), 1);
        assert!(matches!(log.end, LogEnd::Corrupt { .. }));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
