//! The targets of `examples/rrd_fuzz.rs` (damaged .rrd input: arbitrary bytes, truncations, bit
//! flips) with a small case count: `PROPTEST_CASES` (default 64) per target. The example runs
//! up to 100 000 per target and prints the table.

#[path = "../examples/rrd_fuzz.rs"]
#[allow(dead_code)]
mod rrd_fuzz;

use std::path::PathBuf;
use std::sync::OnceLock;

use pneuservo_proptest_harness::{cases_from_env, report, runner};
use proptest::test_runner::TestCaseError;
use rrd_fuzz::{check, Outcome};

fn base() -> &'static (PathBuf, Vec<u8>) {
    static BASE: OnceLock<(PathBuf, Vec<u8>)> = OnceLock::new();
    BASE.get_or_init(|| {
        let dir = rrd_fuzz::work_dir();
        let base = rrd_fuzz::small_recording(&dir);
        (dir, base)
    })
}

fn check_target(name: &str) {
    let target = rrd_fuzz::TARGETS.iter().find(|t| t.name == name).unwrap_or_else(|| panic!("no target {name}"));
    let (dir, base) = base();
    let path = dir.join(format!("{}.rrd", name.replace(' ', "-")));
    let outcome = runner(cases_from_env(64)).run(&(target.inputs)(base), |bytes| match check(&bytes, &path, target.cut) {
        Outcome::Read | Outcome::ReadUnfinished | Outcome::Refused | Outcome::RefusedAfterDecoderPanic => Ok(()),
        Outcome::Failure(f) => Err(TestCaseError::fail(f)),
        Outcome::Panic(p) => Err(TestCaseError::fail(format!("panic: {p}"))),
    });
    if let Err(e) = report(outcome) {
        panic!("{name}: {e}");
    }
}

#[test]
fn the_whole_small_recording_reads_and_names_its_series() {
    let (dir, base) = base();
    let path = dir.join("whole.rrd");
    assert_eq!(check(base, &path, false), Outcome::Read);
    let contents = pneuservo_viewer::rrd::read_rrd(&path).expect("reads");
    assert!(contents.series.len() >= 18, "{:?}", contents.series.keys());
}

#[test]
fn arbitrary_bytes_are_refused_without_a_panic() {
    check_target("arbitrary bytes");
}

#[test]
fn a_stream_header_then_garbage_is_refused_without_a_panic() {
    check_target("header + arbitrary");
}

#[test]
fn no_truncation_of_a_recording_reads_as_a_whole_one() {
    check_target("truncations");
}

#[test]
fn bit_flips_in_a_recording_never_panic() {
    check_target("bit flips");
}

#[test]
fn the_errors_say_what_is_wrong() {
    let (dir, base) = base();
    let path = dir.join("messages.rrd");
    let message = |bytes: &[u8]| {
        std::fs::write(&path, bytes).expect("write");
        pneuservo_viewer::rrd::read_rrd(&path).err().map(|e| e.to_string()).unwrap_or_default()
    };
    let name = path.display().to_string();
    for (bytes, says) in [
        (&b""[..], "is empty: not an .rrd"),
        (&b"not a recording at all"[..], "does not decode"),
        (&[&base[..], &b"trailing"[..]].concat()[..], "trailing bytes"),
    ] {
        let m = message(bytes);
        assert!(m.contains(&name) && m.contains(says), "{m:?} lacks {says:?}");
    }
    // A recording cut short (its writer killed) reads up to the cut and says so.
    std::fs::write(&path, &base[..base.len() / 2]).expect("write");
    let half = pneuservo_viewer::rrd::read_rrd(&path).expect("the whole messages before the cut read");
    let why = half.unfinished.expect("marked unfinished");
    assert!(why.contains("cut short at byte") || why.contains("no end-of-stream marker"), "{why}");
    assert!(!half.series.is_empty(), "the first half holds series");
    let missing = pneuservo_viewer::rrd::read_rrd(&dir.join("nonexistent.rrd")).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(missing.contains("cannot read") && missing.contains("nonexistent.rrd"), "{missing}");
}
