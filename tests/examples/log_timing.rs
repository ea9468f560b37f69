//! Where a real-time run lost its cycles: the clock master's wake-up lateness and the command
//! latency of the missed cycles, from a run's log. `log_timing RUN.pnlog`
use pneuservo_logger::{Log, Record};

fn main() -> anyhow::Result<()> {
    let path = std::env::args().nth(1).ok_or_else(|| anyhow::anyhow!("usage: log_timing RUN.pnlog"))?;
    let log = Log::read(std::path::Path::new(&path))?;
    let statuses: Vec<_> = log.records.iter().filter_map(|r| if let Record::Status(s) = r { Some(*s) } else { None }).collect();
    let mut late: Vec<u64> = statuses.iter().map(|s| s.wake_late_ns).collect();
    late.sort_unstable();
    let q = |v: &[u64], p: f64| v[((v.len() - 1) as f64 * p) as usize] as f64 / 1e3;
    println!("cycles {}; clock wake-up lateness µs: p50 {:.1} p99 {:.1} p99.9 {:.1} max {:.1}", late.len(), q(&late, 0.5), q(&late, 0.99), q(&late, 0.999), q(&late, 1.0));
    let over = |t: u64| late.iter().filter(|&&l| l > t).count();
    println!("cycles whose clock woke > 200 µs late: {}, > 500 µs: {}, > 1 ms: {}", over(200_000), over(500_000), over(1_000_000));
    let missed: Vec<_> = statuses.iter().filter(|s| s.command_latency_ns == u64::MAX).collect();
    let missed_after_late_wake = missed.iter().filter(|s| s.wake_late_ns > 300_000).count();
    println!("missed cycles {}: {} of them after a clock wake-up > 300 µs late", missed.len(), missed_after_late_wake);
    Ok(())
}
