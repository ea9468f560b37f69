//! CPU cost of the viewer bridge's Rerun side: process CPU time (all threads, the SDK's included)
//! per 1000 cycles logged to an .rrd (optionally to a running viewer), unpaced and paced at 1 kHz.
//!
//! `pneuservo-viewer-bench [--cycles N] [--paced-seconds S] [--connect URL]`

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Parser;
use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_viewer::cpu::process_cpu_time;
use pneuservo_viewer::{Recorder, RecorderOptions, ViewerCycle, ViewerMode};

#[derive(Debug, Parser)]
struct Args {
    /// Cycles per unpaced measurement.
    #[arg(long, default_value_t = 60_000)]
    cycles: usize,
    /// Length of the paced measurement (1 kHz, drained every 5 ms as the bridge does), s; 0 skips it.
    #[arg(long, default_value_t = 10.0)]
    paced_seconds: f64,
    /// Also measure streaming to a running viewer at this URL.
    #[arg(long)]
    connect: Option<String>,
    /// Keep every Nth cycle.
    #[arg(long, default_value_t = 1)]
    decimate: u32,
    /// Directory for the .rrd files.
    #[arg(long, default_value = "/tmp")]
    out: PathBuf,
}

/// Cycles of a real offline run, repeated (with increasing seq/t) up to `n`.
fn cycles(n: usize) -> anyhow::Result<Vec<ViewerCycle>> {
    let params = Params::designed(&Config::default())?;
    let run = pneuservo_core::simulation::closed_loop::simulate(&params, &Trajectory::parse("sine:0.15,0.1,0.5")?, None)?;
    let period = params.period.ns;
    let base: Vec<ViewerCycle> = run.records.iter().map(|r| ViewerCycle::from_record(r, period)).collect();
    anyhow::ensure!(!base.is_empty(), "empty run");
    Ok((0..n)
        .map(|k| {
            let mut c = base[k % base.len()];
            c.seq = k as u64;
            c.t_ns = k as u64 * period;
            c.latency_us = 20.0 + (k % 17) as f64; // a latency series as the live bridge has it
            c.missed_cycles = (k / 10_000) as u64;
            c
        })
        .collect())
}

fn options(id: &str, decimate: u32) -> RecorderOptions {
    let mut o = RecorderOptions::new(id);
    o.decimation = decimate;
    o.overwrite = true;
    o
}

fn unpaced(label: &str, mode: &ViewerMode, data: &[ViewerCycle], decimate: u32) -> anyhow::Result<()> {
    let cpu0 = process_cpu_time();
    let wall0 = Instant::now();
    let mut rec = Recorder::open(mode, &options(&format!("bench-{label}"), decimate))?;
    for c in data {
        rec.push(c)?;
    }
    let stats = rec.finish(Duration::from_secs(30))?;
    let cpu = process_cpu_time() - cpu0;
    let wall = wall0.elapsed();
    if stats.dropped > 0 {
        println!("{label:<14} {} cycles dropped (viewer not connected)", stats.dropped);
    }
    let per_1000 = cpu.as_secs_f64() * 1e3 * 1000.0 / data.len() as f64;
    println!(
        "{label:<14} unpaced: {} cycles, {} samples, CPU {:.3} s, wall {:.3} s -> CPU per 1000 cycles {:.2} ms = {:.2} % of a core at 1 kHz",
        data.len(),
        stats.samples,
        cpu.as_secs_f64(),
        wall.as_secs_f64(),
        per_1000,
        per_1000 / 10.0
    );
    Ok(())
}

fn paced(label: &str, mode: &ViewerMode, data: &[ViewerCycle], seconds: f64, decimate: u32) -> anyhow::Result<()> {
    let n = ((seconds * 1000.0) as usize).min(data.len());
    let mut rec = Recorder::open(mode, &options(&format!("bench-paced-{label}"), decimate))?;
    let cpu0 = process_cpu_time();
    let start = Instant::now();
    let mut next = 0usize;
    let mut max_lag = Duration::ZERO;
    while next < n {
        // The bridge drains its buffers every 5 ms: everything due by now, then one flush.
        std::thread::sleep(Duration::from_millis(5));
        let due = ((start.elapsed().as_secs_f64() * 1000.0) as usize).min(n);
        let t0 = Instant::now();
        for c in data.get(next..due).unwrap_or_default() {
            rec.push(c)?;
        }
        next = due.max(next);
        rec.tick()?;
        max_lag = max_lag.max(t0.elapsed());
    }
    let stats = rec.finish(Duration::from_secs(30))?;
    let cpu = process_cpu_time() - cpu0;
    let wall = start.elapsed();
    if stats.dropped > 0 {
        println!("{label:<14} {} cycles dropped (viewer not connected)", stats.dropped);
    }
    println!(
        "{label:<14} paced 1 kHz: {n} cycles in {:.2} s, {} samples, CPU {:.3} s = {:.2} % of a core (CPU per 1000 cycles {:.2} ms), longest drain (push+tick) {:.2} ms",
        wall.as_secs_f64(),
        stats.samples,
        cpu.as_secs_f64(),
        100.0 * cpu.as_secs_f64() / wall.as_secs_f64(),
        cpu.as_secs_f64() * 1e3 * 1000.0 / n as f64,
        max_lag.as_secs_f64() * 1e3
    );
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let data = cycles(args.cycles.max((args.paced_seconds * 1000.0) as usize)).context("building the cycles")?;
    let unpaced_data = data.get(..args.cycles).unwrap_or(&data);
    let file = args.out.join("pneuservo-viewer-bench.rrd");
    let save = ViewerMode::Save(file.clone());
    unpaced("save", &save, unpaced_data, args.decimate)?;
    let size = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
    println!("               .rrd of {} cycles: {:.2} MB ({:.1} bytes per cycle)", unpaced_data.len(), size as f64 / 1e6, size as f64 / unpaced_data.len() as f64);
    if let Some(url) = &args.connect {
        unpaced("connect", &ViewerMode::Connect(url.clone()), unpaced_data, args.decimate)?;
    }
    if args.paced_seconds > 0.0 {
        paced("off (baseline)", &ViewerMode::Off, &data, args.paced_seconds, args.decimate)?;
        let file = args.out.join("pneuservo-viewer-bench-paced.rrd");
        paced("save", &ViewerMode::Save(file), &data, args.paced_seconds, args.decimate)?;
        if let Some(url) = &args.connect {
            paced("connect", &ViewerMode::Connect(url.clone()), &data, args.paced_seconds, args.decimate)?;
        }
    }
    Ok(())
}
