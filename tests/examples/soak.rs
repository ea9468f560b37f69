//! Soak: the process set left running in real time for a long while (default 60 min) at the
//! default period on the 0.1 Hz sine, with a timer probe in the same minutes: lost samples,
//! missed cycles against the probe's late wake-ups (more than half a period, the clock master's
//! own rule for a late wake-up), the RSS of every process after the warm-up and at the end, and
//! the log's size against what its first minute predicts.
//!
//!   cargo build --release --workspace --examples
//!   target/release/examples/soak [MINUTES] [--json]
//!
//! The probe runs with the clock master's scheduling (`[realtime]`: SCHED_FIFO at
//! `clock_priority` where allowed), so both are compared on the same terms.

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::Role;
use pneuservo_launcher::{Progress, UpOptions};
use pneuservo_process_tests::{pid_of, profile_dir};
use pneuservo_runtime::signals::{monotonic_ns, sleep_until_ns, tighten_timer_slack};
use pneuservo_runtime::stop::Stop;
use serde::Serialize;

const TRAJECTORY: &str = "sine:0.15,0.1,0.1";
/// Allocations while the set comes up are not growth: the first RSS is taken this long in.
const WARM_UP: Duration = Duration::from_secs(60);
/// The last RSS is taken this long before the end (the set still running).
const BEFORE_END: Duration = Duration::from_secs(15);

#[derive(Debug, Serialize)]
struct ProcessMemory {
    service: &'static str,
    rss_start_kib: u64,
    rss_end_kib: u64,
    growth_kib: i64,
}

#[derive(Debug, Serialize)]
struct Probe {
    wakeups: u64,
    /// Woke more than half a period after its deadline.
    late: u64,
    p99_us: f64,
    max_us: f64,
}

#[derive(Debug, Serialize)]
struct Soak {
    minutes: f64,
    period_us: f64,
    cycles: u64,
    lost_samples: u64,
    missed_cycles: u64,
    missed_after_late_wakeup: u64,
    missed_with_clock_on_time: u64,
    probe: Probe,
    /// missed cycles / the probe's late wake-ups (the goal: at most 1.5).
    missed_over_probe_late: f64,
    command_latency_p99_us: f64,
    processes: Vec<ProcessMemory>,
    log_records: u64,
    log_bytes: u64,
    /// The first minute's bytes per cycle times the cycles.
    log_expected_bytes: u64,
    restarts: usize,
}

fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status.lines().find_map(|l| l.strip_prefix("VmRSS:")).and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

fn file_len(dir: &Path) -> Option<u64> {
    std::fs::read_dir(dir).ok()?.flatten().filter(|e| e.path().extension().is_some_and(|x| x == "pnlog")).filter_map(|e| e.metadata().ok()).map(|m| m.len()).max()
}

/// Sleeps to absolute deadlines of `period_ns` until `stop`, as the clock master does.
fn probe(period_ns: u64, stop: Stop) -> Probe {
    tighten_timer_slack();
    let mut late_ns: Vec<u64> = Vec::new();
    let t0 = monotonic_ns() + period_ns;
    let mut k = 0u64;
    while !stop.requested() {
        let deadline = t0 + k * period_ns;
        sleep_until_ns(deadline, &stop);
        late_ns.push(monotonic_ns().saturating_sub(deadline));
        k += 1;
    }
    late_ns.sort_unstable();
    let q = |p: f64| late_ns.get(((late_ns.len().max(1) - 1) as f64 * p) as usize).copied().unwrap_or(0) as f64 / 1e3;
    Probe { wakeups: late_ns.len() as u64, late: late_ns.iter().filter(|&&l| l > period_ns / 2).count() as u64, p99_us: q(0.99), max_us: q(1.0) }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    let minutes: f64 = args.iter().find(|a| !a.starts_with("--")).map_or(Ok(60.0), |m| m.parse())?;
    anyhow::ensure!(minutes * 60.0 > (WARM_UP + BEFORE_END).as_secs_f64() + 10.0, "MINUTES = {minutes}: at least 1.5 (the warm-up is {} s)", WARM_UP.as_secs());
    let toml = String::new();
    let config = Config::from_toml_str(&toml)?;
    let params = Params::designed(&config)?;
    let period_ns = params.period.ns;
    let log_dir = std::env::temp_dir().join(format!("pneuservo-soak-{}", std::process::id()));
    let domain = format!("soak{}", std::process::id());
    let mut opts = UpOptions::new(config, toml, Trajectory::parse(TRAJECTORY)?);
    opts.duration_s = Some(minutes * 60.0);
    opts.log_dir = log_dir.clone();
    opts.domain = domain.clone();
    opts.bin_dir = Some(profile_dir());
    let last_cycle = Arc::new(AtomicU64::new(0));
    let seen = last_cycle.clone();
    opts.progress = Some(Progress(Arc::new(move |seq| seen.store(seq, Ordering::Relaxed))));
    let probe_stop = Stop::new();
    let probe_thread = {
        let stop = probe_stop.clone();
        let realtime = params.realtime.clone();
        std::thread::spawn(move || {
            if let Err(e) = pneuservo_runtime::realtime::apply(&realtime, pneuservo_core::config::realtime::ChainStage::Clock) {
                eprintln!("soak: the probe runs without the clock master's scheduling: {e:#}");
            }
            probe(period_ns, stop)
        })
    };
    let started = Instant::now();
    let set = std::thread::spawn(move || pneuservo_launcher::up(&opts));
    let end = started + Duration::from_secs_f64(minutes * 60.0);

    std::thread::sleep(WARM_UP);
    let pids: Vec<(Role, u32)> = Role::ALL.iter().filter_map(|&r| pid_of(r.binary(), &domain).map(|p| (r, p))).collect();
    anyhow::ensure!(!pids.is_empty(), "no service of the set found in domain {domain} after {} s", WARM_UP.as_secs());
    let rss_start: Vec<Option<u64>> = pids.iter().map(|(_, p)| rss_kib(*p)).collect();
    let (first_cycles, first_bytes) = (last_cycle.load(Ordering::Relaxed), file_len(&log_dir).unwrap_or(0));
    while Instant::now() + BEFORE_END < end {
        std::thread::sleep(Duration::from_secs(60).min(end.saturating_duration_since(Instant::now() + BEFORE_END)));
        let rss: u64 = pids.iter().filter_map(|(_, p)| rss_kib(*p)).sum();
        eprintln!(
            "soak: {:.1} of {minutes} min, cycle {}, RSS of the set {rss} KiB, log {:.1} MB",
            started.elapsed().as_secs_f64() / 60.0,
            last_cycle.load(Ordering::Relaxed),
            file_len(&log_dir).unwrap_or(0) as f64 / 1e6
        );
    }
    let rss_end: Vec<Option<u64>> = pids.iter().map(|(_, p)| rss_kib(*p)).collect();
    let report = set.join().map_err(|_| anyhow::anyhow!("the launcher thread panicked"))??;
    probe_stop.request();
    let probe = probe_thread.join().map_err(|_| anyhow::anyhow!("the probe thread panicked"))?;
    let log_bytes = std::fs::metadata(&report.log_path)?.len();
    let bytes_per_cycle = first_bytes as f64 / first_cycles.max(1) as f64;
    let processes = pids
        .iter()
        .zip(rss_start.iter().zip(&rss_end))
        .map(|((role, _), (a, b))| {
            let (a, b) = (a.unwrap_or(0), b.unwrap_or(0));
            ProcessMemory { service: role.name(), rss_start_kib: a, rss_end_kib: b, growth_kib: b as i64 - a as i64 }
        })
        .collect();
    let soak = Soak {
        minutes,
        period_us: period_ns as f64 / 1e3,
        cycles: report.cycles,
        lost_samples: report.log.lost,
        missed_cycles: report.missed_cycles,
        missed_after_late_wakeup: report.missed_from.late_wakeup,
        missed_with_clock_on_time: report.missed_from.late_stage,
        missed_over_probe_late: report.missed_cycles as f64 / probe.late.max(1) as f64,
        probe,
        command_latency_p99_us: report.latency_us.p99,
        processes,
        log_records: report.log.records,
        log_bytes,
        log_expected_bytes: (bytes_per_cycle * report.cycles as f64) as u64,
        restarts: report.restarts.len(),
    };
    if json {
        println!("{}", serde_json::to_string(&soak)?);
    } else {
        println!("{soak:#?}");
    }
    let _ = std::fs::remove_dir_all(&log_dir);
    Ok(())
}
