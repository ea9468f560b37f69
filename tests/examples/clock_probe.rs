//! How late this machine wakes a process that sleeps to absolute 1 kHz deadlines, with nothing
//! else of pneuservo running: the floor under the clock master's missed cycles.
//! `clock_probe [SECONDS] [PERIOD_US]`
use pneuservo_runtime::signals::{monotonic_ns, sleep_until_ns, tighten_timer_slack};

fn main() {
    let mut args = std::env::args().skip(1);
    let seconds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(60);
    let period_ns: u64 = args.next().and_then(|s| s.parse::<u64>().ok()).unwrap_or(1000) * 1000;
    tighten_timer_slack();
    let cycles = seconds * 1_000_000_000 / period_ns;
    let t0 = monotonic_ns() + period_ns;
    let mut late: Vec<u64> = Vec::with_capacity(cycles as usize);
    // No handler is installed: nothing stops the sleeps but their deadlines.
    let never = pneuservo_runtime::stop::Stop::new();
    for k in 0..cycles {
        let deadline = t0 + k * period_ns;
        sleep_until_ns(deadline, &never);
        late.push(monotonic_ns().saturating_sub(deadline));
    }
    late.sort_unstable();
    let q = |p: f64| late[((late.len() - 1) as f64 * p) as usize] as f64 / 1e3;
    let over = |ns: u64| late.iter().filter(|&&l| l > ns).count();
    println!(
        "{cycles} wake-ups at {} µs: late p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; > 200 µs: {}, > 500 µs: {}, > half a period: {}, > period: {}",
        period_ns / 1000,
        q(0.5),
        q(0.99),
        q(0.999),
        q(1.0),
        over(200_000),
        over(500_000),
        over(period_ns / 2),
        over(period_ns)
    );
}
