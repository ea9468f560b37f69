//! What the viewer bridge costs the loop: the process set at 1 kHz real time with the bridge off
//! and on, interleaved (off, on, off, on, ...) in one run so the VM's noise hits both alike.
//!
//! cargo build --release --workspace --bins --examples
//! target/release/examples/viewer_cost [SECONDS] [ROUNDS] [VARIANT ...]
//!
//! VARIANT is a `--viewer` mode of `pneuservo up` (`off`, `save=FILE`, `connect=URL`, ...) or
//! `bridge-only`: the bridge subscribing and assembling as it does live but sending to no sink
//! (`pneuservo-viewer --viewer off live`), which separates IPC from Rerun. Default: off save=….
//! Prints a line per run and the median per variant.

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use pneuservo_core::config::Config;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_process_tests::profile_dir;

const SPEC: &str = "sine:0.15,0.1,0.5";

struct Run {
    missed: u64,
    /// Missed cycles whose clock master woke up on time (≤ 300 µs late): the ones the rest of
    /// the set can have caused; the others follow a stall of the machine's timer itself.
    missed_clock_on_time: u64,
    p50: f64,
    p99: f64,
    p999: f64,
    lost: u64,
}

fn spawn_bridge_only(bins: &std::path::Path, config: &std::path::Path, domain: &str) -> anyhow::Result<Child> {
    Ok(Command::new(bins.join("pneuservo-viewer"))
        .args(["--viewer", "off", "live", "--domain", domain, "--config"])
        .arg(config)
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()?)
}

fn stop(mut child: Child) {
    // SAFETY: kill with the pid of a child we own.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let _ = child.wait();
}

fn run_once(variant: &str, seconds: f64, round: usize) -> anyhow::Result<Run> {
    let toml = "[timing]\nperiod_us = 1000\n[controller]\nkind = \"lugre\"\n".to_string();
    let config = Config::from_toml_str(&toml)?;
    let mut opts = pneuservo_launcher::UpOptions::new(config, toml.clone(), Trajectory::parse(SPEC)?);
    opts.duration_s = Some(seconds);
    opts.log_dir = std::env::temp_dir().join("pneuservo-viewer-cost");
    opts.domain = format!("vcost{}r{round}", std::process::id());
    opts.bin_dir = Some(profile_dir());
    let mut bridge = None;
    let config_file = std::env::temp_dir().join(format!("pneuservo-viewer-cost-{}.toml", std::process::id()));
    if variant == "bridge-only" {
        std::fs::write(&config_file, &toml)?;
        bridge = Some(spawn_bridge_only(&profile_dir(), &config_file, &opts.domain)?);
        // Its subscriptions exist before the loop starts, as with `up --viewer`.
        std::thread::sleep(Duration::from_millis(500));
    } else {
        opts.viewer = variant.to_string();
    }
    let report = pneuservo_launcher::up(&opts);
    if let Some(child) = bridge {
        stop(child);
        let _ = std::fs::remove_file(&config_file);
    }
    let report = report?;
    let log = pneuservo_logger::Log::read(&report.log_path)?;
    let missed_clock_on_time = log
        .records
        .iter()
        .filter(|r| matches!(r, pneuservo_logger::Record::Status(s) if s.command_latency_ns == u64::MAX && s.wake_late_ns <= 300_000))
        .count() as u64;
    let _ = std::fs::remove_file(&report.log_path);
    let _ = std::fs::remove_file(report.log_path.with_extension("rrd"));
    // `save=` never overwrites: remove the file so that every run writes the same name.
    if let Some(file) = variant.strip_prefix("save=") {
        let _ = std::fs::remove_file(file);
    }
    let l = report.latency_us;
    Ok(Run { missed: report.missed_cycles, missed_clock_on_time, p50: l.p50, p99: l.p99, p999: l.p999, lost: report.log.lost })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).map_or(Ok(30.0), |s| s.parse())?;
    let rounds: usize = args.get(2).map_or(Ok(3), |s| s.parse())?;
    let default_save = format!("save={}", std::env::temp_dir().join("pneuservo-viewer-cost.rrd").display());
    let variants: Vec<String> = if args.len() > 3 { args[3..].to_vec() } else { vec!["off".into(), default_save] };
    let mut results: Vec<Vec<Run>> = variants.iter().map(|_| Vec::new()).collect();
    for round in 0..rounds {
        for (i, variant) in variants.iter().enumerate() {
            let run = run_once(variant, seconds, round)?;
            println!(
                "round {round} {variant:<40} missed {:>5} (clock on time {:>4})  latency p50 {:>6.1} us  p99 {:>7.1} us  p99.9 {:>7.1} us  log lost {}",
                run.missed, run.missed_clock_on_time, run.p50, run.p99, run.p999, run.lost
            );
            results[i].push(run);
        }
    }
    println!("median of {rounds} runs of {seconds} s at 1 kHz ({SPEC}, lugre):");
    for (variant, runs) in variants.iter().zip(&results) {
        println!(
            "  {variant:<40} missed {:>7.1} (clock on time {:>6.1})  p50 {:>6.1} us  p99 {:>7.1} us  p99.9 {:>7.1} us  (missed per run: {:?}, clock on time: {:?})",
            median(runs.iter().map(|r| r.missed as f64).collect()),
            median(runs.iter().map(|r| r.missed_clock_on_time as f64).collect()),
            median(runs.iter().map(|r| r.p50).collect()),
            median(runs.iter().map(|r| r.p99).collect()),
            median(runs.iter().map(|r| r.p999).collect()),
            runs.iter().map(|r| r.missed).collect::<Vec<_>>(),
            runs.iter().map(|r| r.missed_clock_on_time).collect::<Vec<_>>()
        );
    }
    Ok(())
}
