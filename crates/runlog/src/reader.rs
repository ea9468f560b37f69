//! Reads a whole log: the header, then every record up to the end or the first damaged one.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::error::{HeaderDamage, LogError};
use crate::{format_v2, format_v3, format_v4, format_v5, format_v6, format_v7};
use crate::frame::{read_frame, FrameError, FRAME_HEAD_LEN, MAX_RECORD_LEN};
use crate::header::{preamble_version, LogHeader, LogHeaderWithoutDesign, PreambleError, FORMAT_VERSION, FORMAT_VERSION_WITHOUT_DESIGN, PREAMBLE_LEN};
use crate::record::Record;

/// How the readable part of a log ended. `record` is the index of the first record not read
/// (the number read), `offset` where its frame starts in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogEnd {
    /// Every byte belongs to a whole, valid record.
    Clean,
    /// The last record is cut short (power cut, SIGKILL): its frame needs `needed` bytes and
    /// the file has `bytes` from `offset` on; they are ignored.
    Truncated { record: u64, offset: u64, bytes: u64, needed: u64 },
    /// A record failed its CRC or did not decode: the rest from `offset` is ignored.
    Corrupt { record: u64, offset: u64, why: String },
}

impl std::fmt::Display for LogEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LogEnd::Clean => write!(f, "the log ends cleanly"),
            LogEnd::Truncated { record, offset, bytes, needed } => {
                write!(f, "the log ends in a truncated record (record {record} at offset {offset}: {bytes} of its {needed} bytes, ignored)")
            }
            LogEnd::Corrupt { record, offset, why } => write!(f, "the log is damaged at record {record}, offset {offset} ({why}): the rest is ignored"),
        }
    }
}

/// A log as read.
#[derive(Debug, Clone)]
pub struct Log {
    pub header: LogHeader,
    /// The records before [`Log::end`], in file order.
    pub records: Vec<Record>,
    pub end: LogEnd,
}

impl Log {
    pub fn read(path: &Path) -> Result<Log, LogError> {
        let p = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| LogError::Io { path: p.clone(), source })?;
        Log::parse(&bytes, &p)
    }

    /// The log in `bytes`; `path` names it in errors. A damaged preamble or header is an error;
    /// a damaged record ends the records, and [`Log::end`] says where and why.
    pub fn parse(bytes: &[u8], path: &str) -> Result<Log, LogError> {
        let version = preamble_version(bytes).map_err(|e| match e {
            PreambleError::Magic => LogError::Magic { path: path.to_string() },
            PreambleError::Short { len } => LogError::Short { path: path.to_string(), len },
        })?;
        let decode_record = match version {
            FORMAT_VERSION => decode_exact::<Record>,
            format_v7::VERSION => format_v7::decode,
            format_v6::VERSION => format_v6::decode,
            format_v5::VERSION => format_v5::decode,
            format_v4::VERSION => format_v4::decode,
            format_v3::VERSION => format_v3::decode,
            format_v2::VERSION => format_v2::decode,
            found => return Err(LogError::Version { path: path.to_string(), found }),
        };
        let header_err = |why| LogError::Header { path: path.to_string(), why };
        let header_bytes = read_frame(bytes, PREAMBLE_LEN, u32::MAX as usize).map_err(|e| header_err(HeaderDamage::Frame(e)))?;
        let header: LogHeader = if version == FORMAT_VERSION_WITHOUT_DESIGN {
            decode_exact::<LogHeaderWithoutDesign>(header_bytes).map(LogHeader::from)
        } else {
            decode_exact(header_bytes)
        }
        .map_err(|e| header_err(HeaderDamage::Decode(e)))?;
        let mut records = Vec::new();
        let mut at = PREAMBLE_LEN + FRAME_HEAD_LEN + header_bytes.len();
        let end = loop {
            if at == bytes.len() {
                break LogEnd::Clean;
            }
            let (record, offset) = (records.len() as u64, at as u64);
            let payload = match read_frame(bytes, at, MAX_RECORD_LEN) {
                Ok(payload) => payload,
                Err(FrameError::Short { bytes, needed }) => break LogEnd::Truncated { record, offset, bytes, needed },
                Err(e) => break LogEnd::Corrupt { record, offset, why: e.to_string() },
            };
            match decode_record(payload) {
                Ok(r) => records.push(r),
                Err(why) => break LogEnd::Corrupt { record, offset, why },
            }
            at += FRAME_HEAD_LEN + payload.len();
        };
        Ok(Log { header, records, end })
    }
}

/// A value that fills `payload` exactly: bytes left over mean the frame is not what the writer
/// wrote (it never pads), however well its start decodes.
pub(crate) fn decode_exact<T: DeserializeOwned>(payload: &[u8]) -> Result<T, String> {
    match postcard::take_from_bytes::<T>(payload) {
        Ok((value, [])) => Ok(value),
        Ok((_, rest)) => Err(format!("{} bytes left after the value in a {}-byte payload", rest.len(), payload.len())),
        Err(e) => Err(format!("payload does not decode: {e}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::header::MAGIC;
    use crate::writer::LogWriter;
    use pneuservo_interfaces::{CycleHeader, Measurement};

    fn sample_log(dir: &Path) -> std::path::PathBuf {
        let path = dir.join("t.pnlog");
        let _ = std::fs::remove_file(&path);
        let header = LogHeader { format_version: FORMAT_VERSION, created_unix_ms: 1, domain: "d".into(), config_toml: "[rig]\n".into(), writer: "test".into(), design: None };
        let mut w = LogWriter::create(&path, &header).expect("create");
        for seq in [0u64, 1, 2, 4] {
            let m = Measurement { header: CycleHeader { seq, t_ns: seq * 10 }, position_m: 0.1 + 0.2, velocity_m_s: f64::NAN, ..Default::default() };
            w.write(&Record::Measurement(m)).expect("write");
        }
        w.sync().expect("sync");
        path
    }

    #[test]
    fn a_version_2_log_reads_without_a_design_and_a_designed_one_keeps_its_own() {
        #[derive(serde::Serialize)]
        struct V2<'a>(u32, u64, &'a str, &'a str, &'a str);
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&FORMAT_VERSION_WITHOUT_DESIGN.to_le_bytes());
        let header = postcard::to_stdvec(&V2(FORMAT_VERSION_WITHOUT_DESIGN, 1, "d", "", "old")).expect("encode");
        crate::frame::write_frame(&mut bytes, &header).expect("frame");
        let log = Log::parse(&bytes, "old.pnlog").expect("a version 2 log still reads");
        assert_eq!((log.header.writer.as_str(), log.header.design, log.end), ("old", None, LogEnd::Clean));
        let designed = pneuservo_core::config::params::Params::designed(&pneuservo_core::config::Config::default()).expect("valid");
        assert_eq!(log.header.params().expect("designed on reading"), designed);
        // A stored design is what the run ran, whatever the design step would say today.
        let mut pinned = designed.design();
        pinned.tau_z_per_s *= 2.0;
        let header = LogHeader { design: Some(pinned), ..log.header };
        assert_eq!(header.params().expect("stored design").tau_z_per_s, pinned.tau_z_per_s);
        bytes[MAGIC.len()..PREAMBLE_LEN].copy_from_slice(&1u32.to_le_bytes());
        assert!(matches!(Log::parse(&bytes, "older.pnlog"), Err(LogError::Version { found: 1, .. })));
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
        assert!(matches!(log.end, LogEnd::Truncated { record: 3, .. }), "{:?}", log.end);

        // Flip a payload byte of the second record.
        let mut bad = bytes.clone();
        let header_len = u32::from_le_bytes([bad[12], bad[13], bad[14], bad[15]]) as usize;
        let first_len = u32::from_le_bytes([bad[20 + header_len], bad[21 + header_len], bad[22 + header_len], bad[23 + header_len]]) as usize;
        let second = 20 + header_len + 8 + first_len;
        bad[second + 10] ^= 0xff;
        let log = Log::parse(&bad, "bad").expect("parse");
        assert_eq!(log.records.len(), 1);
        assert!(matches!(&log.end, LogEnd::Corrupt { record: 1, offset, why } if *offset == second as u64 && why.contains("CRC")), "{:?}", log.end);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_damaged_start_names_what_is_wrong() {
        let err = |bytes: &[u8]| Log::parse(bytes, "f").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(err(b"GIF89a..........").contains("bad magic"));
        assert!(err(b"PNEU").contains("4 bytes, shorter"));
        let mut v = MAGIC.to_vec();
        v.extend_from_slice(&99u32.to_le_bytes());
        assert!(err(&v).contains("version 99"));
        let mut v = MAGIC.to_vec();
        v.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        v.extend_from_slice(&100u32.to_le_bytes());
        assert!(err(&v).contains("header at offset 12 is damaged (frame cut short: 4 of 8 bytes)"), "{}", err(&v));
    }
}
