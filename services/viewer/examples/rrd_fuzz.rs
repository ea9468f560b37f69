//! Damaged input for the .rrd reader (`read_rrd`, what `pneuservo-viewer inspect` reads):
//! arbitrary bytes, a stream header followed by arbitrary bytes, every truncation and bit flips
//! of a real small recording. No input may panic; a refused one must be an error naming the file,
//! and a truncated recording must never read as a whole one: refused, or read up to its last
//! whole message and marked unfinished (what a killed bridge leaves).
//!
//! ```sh
//! cargo run --release -p pneuservo-viewer --example rrd_fuzz               # ≤ 60 s or 100 000 cases per target
//! cargo run --release -p pneuservo-viewer --example rrd_fuzz -- 10 1000    # seconds, cases per target
//! ```
//!
//! Prints, per target, the cases run, how many were read (whole, or unfinished) and refused (and of those, how many
//! after a panic of the SDK's decoder that the reader caught and reported), the failures (a wrong
//! outcome) and the panics that escaped the reader, and the rate. `tests/rrd_fuzz.rs` runs the same targets with
//! proptest's case count (`PROPTEST_CASES`, default 64 there).

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::strategy::ValueTree as _;
use proptest::test_runner::TestRunner;

use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_viewer::rrd::{read_rrd, RrdError};
use pneuservo_viewer::{record_run, Recorder, RecorderOptions, ViewerMode};

/// What one input did.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Read as a whole recording.
    Read,
    /// Read up to where it is cut, and marked unfinished.
    ReadUnfinished,
    /// Refused with an error that names the file.
    Refused,
    /// Refused so, after the decoder panicked inside the reader (caught there: a damaged chunk).
    RefusedAfterDecoderPanic,
    /// The wrong outcome: read as whole although it is cut, or an error without the file's name.
    Failure(String),
    /// The reader panicked.
    Panic(String),
}

/// The messages of panics caught by [`check`] (the default hook would print each one).
static PANICS: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Replaces the panic hook by one that keeps the message for [`check`].
pub fn quiet_panics() {
    std::panic::set_hook(Box::new(|info| {
        let text = format!("{info}");
        if let Ok(mut panics) = PANICS.lock() {
            panics.push(text);
        }
    }));
}

/// Writes `bytes` to `path` and reads it back; `cut`: reading it as a whole recording is a
/// failure.
pub fn check(bytes: &[u8], path: &Path, cut: bool) -> Outcome {
    if let Err(e) = std::fs::write(path, bytes) {
        return Outcome::Failure(format!("cannot write the case to {}: {e}", path.display()));
    }
    let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| read_rrd(path)));
    let escaped = PANICS.lock().ok().and_then(|mut p| {
        let last = p.pop();
        p.clear();
        last
    });
    match outcome {
        Ok(Ok(c)) if c.unfinished.is_some() => Outcome::ReadUnfinished,
        Ok(Ok(_)) if cut => Outcome::Failure(format!("{} bytes read as a whole recording", bytes.len())),
        Ok(Ok(_)) => Outcome::Read,
        Ok(Err(e)) if e.to_string().contains(&path.display().to_string()) => match e {
            RrdError::DecoderPanic { .. } => Outcome::RefusedAfterDecoderPanic,
            _ => Outcome::Refused,
        },
        Ok(Err(e)) => Outcome::Failure(format!("the error does not name the file: {e}")),
        Err(payload) => {
            let message = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_default();
            let located = escaped.unwrap_or(message);
            Outcome::Panic(format!("{} bytes: {located}", bytes.len()))
        }
    }
}

/// A real small recording: 0.05 s of a step under the simulator (43 cycles, every series, the
/// reference event, the default blueprint), as the recorder saves it.
pub fn small_recording(dir: &Path) -> Vec<u8> {
    let built = || -> Result<Vec<u8>, Box<dyn std::error::Error>> {
        let params = Params::designed(&Config::default())?;
        let trajectory = Trajectory::parse("step:0.1")?;
        let run = simulate(&params, &trajectory, Some(0.05))?;
        let path = dir.join("small.rrd");
        let mut options = RecorderOptions::new("rrd-fuzz");
        options.overwrite = true;
        let mut recorder = Recorder::open(&ViewerMode::Save(path.clone()), &options)?;
        record_run(&mut recorder, &run, &trajectory, params.period.ns)?;
        recorder.finish(Duration::from_secs(10))?;
        Ok(std::fs::read(&path)?)
    };
    built().unwrap_or_else(|e| panic!("cannot record the small recording: {e}"))
}

/// A target: its name, whether every input is cut (never a whole recording), and its inputs built from the
/// small recording.
#[derive(Debug)]
pub struct Target {
    pub name: &'static str,
    pub cut: bool,
    pub inputs: fn(&[u8]) -> BoxedStrategy<Vec<u8>>,
}

/// Up to 4 KiB of noise from a generated seed (proptest's own byte vectors cost ~1 ms a case to
/// generate, more than reading them).
fn noise() -> impl Strategy<Value = Vec<u8>> {
    (any::<u64>(), 0..4096usize).prop_map(|(seed, len)| {
        let mut state = seed | 1;
        (0..len)
            .map(|_| {
                // xorshift64
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 56) as u8
            })
            .collect()
    })
}

fn arbitrary(_: &[u8]) -> BoxedStrategy<Vec<u8>> {
    prop_oneof![1 => proptest::collection::vec(any::<u8>(), 0..64), 9 => noise()].boxed()
}

/// The recording's stream header (magic, version, options), then garbage: past the first check.
fn header_then_arbitrary(base: &[u8]) -> BoxedStrategy<Vec<u8>> {
    let header = base[..12].to_vec();
    noise().prop_map(move |tail| [header.clone(), tail].concat()).boxed()
}

fn truncations(base: &[u8]) -> BoxedStrategy<Vec<u8>> {
    let base = base.to_vec();
    (0..base.len()).prop_map(move |n| base[..n].to_vec()).boxed()
}

fn bit_flips(base: &[u8]) -> BoxedStrategy<Vec<u8>> {
    let base = base.to_vec();
    proptest::collection::vec((0..base.len(), 0u8..8), 1..8)
        .prop_map(move |flips| {
            let mut bytes = base.clone();
            for (at, bit) in flips {
                bytes[at] ^= 1 << bit;
            }
            bytes
        })
        .boxed()
}

pub const TARGETS: [Target; 4] = [
    Target { name: "arbitrary bytes", cut: false, inputs: arbitrary },
    Target { name: "header + arbitrary", cut: false, inputs: header_then_arbitrary },
    Target { name: "truncations", cut: true, inputs: truncations },
    Target { name: "bit flips", cut: false, inputs: bit_flips },
];

/// Counts of one target's run.
#[derive(Debug, Default)]
pub struct Tally {
    pub cases: u64,
    pub read: u64,
    /// Of them, read up to a cut and marked unfinished.
    pub unfinished: u64,
    pub refused: u64,
    /// Of them, refused after a decoder panic the reader caught.
    pub caught: u64,
    pub failures: Vec<String>,
    pub panics: Vec<String>,
}

/// Runs `target` on fresh inputs until `cases` ran or `budget` is spent.
pub fn run_target(target: &Target, base: &[u8], path: &Path, cases: u64, budget: Duration) -> Tally {
    let strategy = (target.inputs)(base);
    let mut runner = TestRunner::default();
    let started = Instant::now();
    let mut tally = Tally::default();
    while tally.cases < cases && started.elapsed() < budget {
        let bytes = match strategy.new_tree(&mut runner) {
            Ok(tree) => tree.current(),
            Err(e) => panic!("{}: cannot generate an input: {e}", target.name),
        };
        tally.cases += 1;
        match check(&bytes, path, target.cut) {
            Outcome::Read => tally.read += 1,
            Outcome::ReadUnfinished => {
                tally.read += 1;
                tally.unfinished += 1;
            }
            Outcome::Refused => tally.refused += 1,
            Outcome::RefusedAfterDecoderPanic => {
                tally.refused += 1;
                tally.caught += 1;
            }
            Outcome::Failure(f) => tally.failures.push(f),
            Outcome::Panic(p) => tally.panics.push(p),
        }
    }
    tally
}

/// A directory of its own for this process's cases.
pub fn work_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pneuservo-rrd-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    dir
}

fn main() {
    let seconds: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(60.0);
    let cases: u64 = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(100_000);
    let dir = work_dir();
    let base = small_recording(&dir);
    println!("small recording: {} bytes; at most {cases} cases or {seconds} s per target", base.len());
    quiet_panics();
    println!(
        "{:20} {:>8} {:>8} {:>10} {:>8} {:>8} {:>8} {:>7} {:>7} {:>9}",
        "target", "cases", "read", "unfinished", "refused", "(caught)", "failures", "panics", "wall s", "cases/s"
    );
    let mut bad = 0;
    for target in &TARGETS {
        let started = Instant::now();
        let tally = run_target(target, &base, &dir.join("case.rrd"), cases, Duration::from_secs_f64(seconds));
        let wall = started.elapsed().as_secs_f64();
        println!(
            "{:20} {:>8} {:>8} {:>10} {:>8} {:>8} {:>8} {:>7} {:>7.1} {:>9.0}",
            target.name,
            tally.cases,
            tally.read,
            tally.unfinished,
            tally.refused,
            tally.caught,
            tally.failures.len(),
            tally.panics.len(),
            wall,
            tally.cases as f64 / wall.max(1e-9)
        );
        for problem in tally.failures.iter().chain(&tally.panics).take(5) {
            eprintln!("  {}: {problem}", target.name);
        }
        bad += tally.failures.len() + tally.panics.len();
    }
    let _ = std::fs::remove_dir_all(&dir);
    std::process::exit(i32::from(bad > 0));
}
