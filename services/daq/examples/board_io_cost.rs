//! Per-cycle cost of the DAQ bridge's board I/O (read position, p1, p2; write both valves):
//! what the clock master spends on the board each cycle, here against a simulated board, paced
//! at the loop period as in a run.
//! For a comedi board it measures both ways of reading: three `comedi_data_read` and one
//! `comedi_do_insnlist` (`daq.comedi_insnlist`).
//! `cargo run --release -p pneuservo-daq --example board_io_cost -- [CONFIG] [SECONDS]`
//! (from the repository root; default deploy/examples/sim-comedi.toml, 10 s).
use pneuservo_core::config::daq::{DaqBackend, DaqSetup};
use pneuservo_core::model::gas::VALVE_NEUTRAL_V;
use pneuservo_runtime::signals::{monotonic_ns, sleep_until_ns, tighten_timer_slack};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let config = args.next().unwrap_or_else(|| "deploy/examples/sim-comedi.toml".into());
    let seconds: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let loaded = pneuservo_runtime::cli::load_config(Some(std::path::Path::new(&config)))?;
    let params = loaded.params;
    tighten_timer_slack();
    let mut setups = vec![params.daq.clone()];
    if params.daq.backend == DaqBackend::Comedi {
        setups.push(DaqSetup { comedi_insnlist: !params.daq.comedi_insnlist, ..params.daq.clone() });
    }
    for setup in &setups {
        measure(setup, params.period.ns, seconds)?;
    }
    Ok(())
}

fn measure(setup: &DaqSetup, period_ns: u64, seconds: f64) -> anyhow::Result<()> {
    let mut board = pneuservo_daq::open_board(setup)?;
    let cycles = (seconds * 1e9) as u64 / period_ns;
    let (mut read_ns, mut write_ns, mut total_ns) = (Vec::new(), Vec::new(), Vec::new());
    let t0 = monotonic_ns() + period_ns;
    // No handler is installed: nothing stops the sleeps but their deadlines.
    let never = pneuservo_runtime::stop::Stop::new();
    for k in 0..cycles {
        sleep_until_ns(t0 + k * period_ns, &never);
        let a = monotonic_ns();
        let r = board.read()?;
        let b = monotonic_ns();
        // A gentle command around neutral, as a settled loop sends.
        let u = 0.2 * (k as f64 * 0.01).sin() + if r.sensors.position_m < 0.15 { 0.05 } else { -0.05 };
        board.write(VALVE_NEUTRAL_V + u, VALVE_NEUTRAL_V - u)?;
        let c = monotonic_ns();
        read_ns.push(b - a);
        write_ns.push(c - b);
        total_ns.push(c - a);
    }
    board.write(2.5, 2.5)?;
    let q = |v: &mut Vec<u64>, p: f64| {
        v.sort_unstable();
        v[((v.len() - 1) as f64 * p) as usize] as f64 / 1e3
    };
    let reads = if setup.backend == DaqBackend::Comedi && setup.comedi_insnlist { ", inputs by one comedi_do_insnlist" } else { "" };
    println!("{}{reads}: {cycles} cycles at {} µs", board.describe(), period_ns / 1000);
    for (name, v) in [("read 3 inputs", &mut read_ns), ("write 2 outputs", &mut write_ns), ("per cycle", &mut total_ns)] {
        println!("  {name:<16} p50 {:>7.2} µs  p99 {:>7.2} µs  max {:>8.2} µs", q(v, 0.5), q(v, 0.99), q(v, 1.0));
    }
    Ok(())
}
