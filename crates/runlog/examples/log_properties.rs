//! Property checks of the log reader, run with many generated cases:
//!
//! ```sh
//! cargo run --release -p pneuservo-runlog --example log_properties            # 100 000 cases per target
//! cargo run --release -p pneuservo-runlog --example log_properties -- 1000    # fewer
//! ```
//!
//! Prints, per target, the cases run and the failures (a panic is a failure). The same targets
//! run with proptest's default count in `cargo test` (`tests/properties.rs` includes this file).
//! The damaged logs are made from a real one: an offline run's cycles logged as the process set
//! logs them.

use std::path::PathBuf;
use std::sync::OnceLock;

use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use pneuservo_proptest_harness::report;

use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::{CycleHeader, IoStatus};
use pneuservo_runlog::{read_frame, write_frame, JoinedCycle, Log, LogEnd, LogHeader, LogWriter, Record, FORMAT_VERSION, PREAMBLE_LEN};

#[path = "../tests/common/records.rs"]
mod records;

/// A real log's bytes, its records and where each of its frames starts.
#[derive(Debug)]
pub struct RealLog {
    pub bytes: Vec<u8>,
    pub records: Vec<Record>,
    /// End of the header frame: where the first record starts.
    pub header_end: usize,
    /// Offset and length (head included) of each record's frame.
    pub frames: Vec<(usize, usize)>,
}

fn temp_path(what: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    std::env::temp_dir().join(format!("pneuservo-log-properties-{}-{what}-{n}.pnlog", std::process::id()))
}

/// Writes `records` through the logger's writer and returns the file's bytes.
pub fn write_log(header: &LogHeader, records: &[Record]) -> Vec<u8> {
    let path = temp_path("log");
    let mut w = LogWriter::create(&path, header).unwrap_or_else(|e| panic!("create {}: {e}", path.display()));
    for r in records {
        w.write(r).unwrap_or_else(|e| panic!("write: {e}"));
    }
    w.flush().unwrap_or_else(|e| panic!("flush: {e}"));
    drop(w);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("read back {}: {e}", path.display()));
    let _ = std::fs::remove_file(&path);
    bytes
}

pub fn real_log() -> &'static RealLog {
    static LOG: OnceLock<RealLog> = OnceLock::new();
    LOG.get_or_init(|| {
        let params = Params::designed(&Config::default()).unwrap_or_else(|e| panic!("built-in config: {e}"));
        let spec = "sine:0.15,0.1,0.5";
        let trajectory = Trajectory::parse(spec).unwrap_or_else(|e| panic!("{spec}: {e}"));
        let run = pneuservo_core::simulation::closed_loop::simulate(&params, &trajectory, Some(0.02)).unwrap_or_else(|e| panic!("offline run: {e}"));
        let mut records = vec![Record::Trajectory(pneuservo_runlog::TrajectoryRecord { generation: 1, start_seq: 0, spec: spec.into() })];
        for r in &run.records {
            let c = JoinedCycle::from_record(r, params.period.ns);
            records.extend(c.measurement.map(Record::Measurement));
            records.extend(c.truth.map(Record::Truth));
            records.extend(c.state.map(Record::State));
            records.extend(c.friction.map(Record::Friction));
            records.extend(c.trace.map(Record::Trace));
            records.extend(c.command.map(Record::Command));
            let header = CycleHeader::new(r.seq, params.period.ns);
            records.push(Record::Status(IoStatus { header, command_latency_ns: 40_000 + r.seq, ..IoStatus::default() }));
        }
        records.push(Record::Stats(pneuservo_runlog::LoggerStats { records: records.len() as u64, topics: Vec::new() }));
        let header = LogHeader { format_version: FORMAT_VERSION, created_unix_ms: 1, domain: "properties".into(), config_toml: String::new(), writer: "properties".into(), design: None };
        let bytes = write_log(&header, &records);
        let u32_at = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]) as usize;
        let header_end = PREAMBLE_LEN + 8 + u32_at(PREAMBLE_LEN);
        let mut frames = Vec::new();
        let mut at = header_end;
        while at < bytes.len() {
            frames.push((at, 8 + u32_at(at)));
            at += 8 + u32_at(at);
        }
        assert_eq!(frames.len(), records.len(), "one frame per record");
        RealLog { bytes, records, header_end, frames }
    })
}

/// What holds of any parse: an error names the file; the end is consistent with the bytes.
fn check_parse(bytes: &[u8]) -> Result<Option<Log>, TestCaseError> {
    let log = match Log::parse(bytes, "case.pnlog") {
        Ok(log) => log,
        Err(e) => {
            prop_assert!(e.to_string().starts_with("case.pnlog: "), "{e}");
            return Ok(None);
        }
    };
    let read = log.records.len() as u64;
    match &log.end {
        LogEnd::Clean => {}
        LogEnd::Truncated { record, offset, bytes: rest, needed } => {
            prop_assert!(*record == read && *offset + *rest == bytes.len() as u64 && rest < needed, "{:?} of {} bytes", log.end, bytes.len());
        }
        LogEnd::Corrupt { record, offset, why } => {
            prop_assert!(*record == read && *offset < bytes.len() as u64 && !why.is_empty(), "{:?} of {} bytes", log.end, bytes.len());
        }
    }
    Ok(Some(log))
}

fn same_records(got: &[Record], want: &[Record]) -> Result<(), TestCaseError> {
    prop_assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let (g, w) = (postcard::to_stdvec(g), postcard::to_stdvec(w));
        prop_assert!(g.is_ok() && g == w, "record {i} differs");
    }
    Ok(())
}

/// Any bytes, short or long, and any bytes after a valid start: never a panic.
fn arbitrary_bytes(runner: &mut TestRunner) -> Result<(), String> {
    let start = real_log().bytes[..real_log().header_end].to_vec();
    let strategy = prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..64),
        proptest::collection::vec(any::<u8>(), 0..4096),
        proptest::collection::vec(any::<u8>(), 0..512).prop_map(move |tail| [start.clone(), tail].concat()),
    ];
    report(runner.run(&strategy, |bytes| check_parse(&bytes).map(|_| ())))
}

/// Frames with valid CRCs around arbitrary payloads: each decodes exactly or ends the log there.
fn framed_garbage(runner: &mut TestRunner) -> Result<(), String> {
    let start = real_log().bytes[..real_log().header_end].to_vec();
    let strategy = proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..200), 0..8);
    report(runner.run(&strategy, |payloads| {
        let mut bytes = start.clone();
        let mut offsets = Vec::new();
        for p in &payloads {
            offsets.push(bytes.len() as u64);
            write_frame(&mut bytes, p).map_err(|e| TestCaseError::fail(e.to_string()))?;
        }
        let log = check_parse(&bytes)?.ok_or_else(|| TestCaseError::fail("a valid start was refused"))?;
        let decodes = |p: &[u8]| matches!(postcard::take_from_bytes::<Record>(p), Ok((_, [])));
        let k = payloads.iter().position(|p| !decodes(p));
        prop_assert_eq!(log.records.len(), k.unwrap_or(payloads.len()));
        match k {
            None => prop_assert_eq!(&log.end, &LogEnd::Clean),
            Some(k) => prop_assert!(
                matches!(&log.end, LogEnd::Corrupt { record, offset, why } if *record == k as u64 && *offset == offsets[k] && (why.contains("decode") || why.contains("left after"))),
                "{:?}",
                log.end
            ),
        }
        Ok(())
    }))
}

/// One to three bits flipped: the preamble or header is refused naming it, or the records
/// before the first damaged frame are returned and the end names that frame.
fn bit_flips(runner: &mut TestRunner) -> Result<(), String> {
    let real = real_log();
    let strategy = proptest::collection::vec(any::<proptest::sample::Index>(), 1..=3);
    report(runner.run(&strategy, |flips| {
        let mut bytes = real.bytes.clone();
        let bits: Vec<usize> = flips.iter().map(|i| i.index(bytes.len() * 8)).collect();
        for b in &bits {
            bytes[b / 8] ^= 1 << (b % 8);
        }
        // The first byte changed (a bit flipped twice is no change).
        let Some(first) = bytes.iter().zip(&real.bytes).position(|(a, b)| a != b) else { return Ok(()) };
        let result = Log::parse(&bytes, "case.pnlog");
        if first < real.header_end {
            let e = match result {
                Err(e) => e.to_string(),
                Ok(_) => return Err(TestCaseError::fail(format!("byte {first} of the start flipped, yet the log was read"))),
            };
            let names = if first < 8 { "bad magic" } else if first < PREAMBLE_LEN { "version" } else { "header at offset 12" };
            prop_assert!(e.contains(names), "byte {first}: {e}");
            return Ok(());
        }
        let log = check_parse(&bytes)?.ok_or_else(|| TestCaseError::fail("a damaged record made the whole log unreadable"))?;
        let k = real.frames.iter().position(|(at, len)| first < at + len).unwrap_or(real.frames.len());
        same_records(&log.records, &real.records[..k])?;
        let at = real.frames[k].0 as u64;
        let text = log.end.to_string();
        prop_assert!(matches!(&log.end, LogEnd::Truncated { offset, .. } | LogEnd::Corrupt { offset, .. } if *offset == at), "{:?}", log.end);
        prop_assert!(text.contains(&format!("record {k}")) && text.contains(&format!("offset {at}")), "{text}");
        Ok(())
    }))
}

/// The log cut at any length: refused while the header is incomplete, then every whole record
/// before the cut, and the cut frame reported with what it needed.
fn truncations(runner: &mut TestRunner) -> Result<(), String> {
    let real = real_log();
    report(runner.run(&(0..=real.bytes.len()), |cut| {
        let bytes = &real.bytes[..cut];
        let result = check_parse(bytes)?;
        if cut < real.header_end {
            prop_assert!(result.is_none(), "a log cut at {cut}, inside its header, was read");
            let e = Log::parse(bytes, "c").err().map(|e| e.to_string()).unwrap_or_default();
            prop_assert!(e.contains(if cut < PREAMBLE_LEN { "shorter than a log's 12-byte preamble" } else { "cut short" }), "cut {cut}: {e}");
            return Ok(());
        }
        let log = result.ok_or_else(|| TestCaseError::fail(format!("cut at {cut}: refused")))?;
        let whole = real.frames.iter().take_while(|(at, len)| at + len <= cut).count();
        same_records(&log.records, &real.records[..whole])?;
        match real.frames.get(whole) {
            Some(&(at, len)) if at < cut => {
                let needed = if cut - at < 8 { 8 } else { len as u64 };
                let want = LogEnd::Truncated { record: whole as u64, offset: at as u64, bytes: (cut - at) as u64, needed };
                prop_assert_eq!(&log.end, &want);
            }
            _ => prop_assert_eq!(&log.end, &LogEnd::Clean),
        }
        Ok(())
    }))
}

/// Arbitrary records through the logger's writer read back bit for bit, and their join has one
/// cycle per seq, in order.
fn records_round_trip(runner: &mut TestRunner) -> Result<(), String> {
    let strategy = (proptest::collection::vec(records::any_record(), 0..16), ".{0,40}", ".{0,200}");
    report(runner.run(&strategy, |(records, domain, config_toml)| {
        let header = LogHeader { format_version: FORMAT_VERSION, created_unix_ms: 7, domain, config_toml, writer: "properties".into(), design: None };
        let bytes = write_log(&header, &records);
        let log = check_parse(&bytes)?.ok_or_else(|| TestCaseError::fail("a written log was refused"))?;
        prop_assert_eq!(&log.header, &header);
        prop_assert_eq!(&log.end, &LogEnd::Clean);
        same_records(&log.records, &records)?;
        let seqs: Vec<u64> = log.cycles().map(|c| c.seq).collect();
        let mut want: Vec<u64> = records.iter().filter_map(records::cycle_seq).collect();
        want.sort_unstable();
        want.dedup();
        prop_assert_eq!(seqs, want);
        Ok(())
    }))
}

/// Arbitrary payloads framed and read back in sequence; reading a frame at any offset of any
/// bytes never panics.
fn frames_round_trip(runner: &mut TestRunner) -> Result<(), String> {
    let strategy = (proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..300), 0..20), any::<proptest::sample::Index>());
    report(runner.run(&strategy, |(payloads, probe)| {
        let mut bytes = Vec::new();
        for p in &payloads {
            write_frame(&mut bytes, p).map_err(|e| TestCaseError::fail(e.to_string()))?;
        }
        let mut at = 0;
        for p in &payloads {
            let got = read_frame(&bytes, at, 300).map_err(|e| TestCaseError::fail(format!("frame at {at}: {e}")))?;
            prop_assert_eq!(got, &p[..]);
            at += 8 + p.len();
        }
        prop_assert_eq!(at, bytes.len());
        let _ = read_frame(&bytes, probe.index(bytes.len() + 16), 300);
        Ok(())
    }))
}

pneuservo_proptest_harness::property_targets! {
    "arbitrary bytes" => arbitrary_bytes,
    "framed garbage" => framed_garbage,
    "bit flips" => bit_flips,
    "truncations" => truncations,
    "records round trip" => records_round_trip,
    "frames round trip" => frames_round_trip,
}
