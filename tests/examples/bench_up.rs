//! Runs the process set through the launcher and prints the report (the figures of issue 3).
//!
//! cargo build --release --workspace --bins --examples
//! target/release/examples/bench_up lockstep sine:0.15,0.1,0.5 60
//! target/release/examples/bench_up realtime sine:0.15,0.1,0.5 60 1000
//!
//! target/release/examples/bench_up realtime sine:0.15,0.1,0.5 20 1160 lugre normal
//!
//! Arguments: lockstep|realtime, trajectory, duration s, [period µs], [controller mss|lugre],
//! [scheduling auto|fifo|normal: `[realtime] scheduling`, default auto].

use pneuservo_core::config::Config;
use pneuservo_core::trajectory::Trajectory;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("lockstep", String::as_str);
    let spec = args.get(2).map_or("sine:0.15,0.1,0.5", String::as_str);
    let duration: f64 = args.get(3).map_or(Ok(10.0), |s| s.parse())?;
    let period_us: u32 = args.get(4).map_or(Ok(1160), |s| s.parse())?;
    let kind = args.get(5).map_or("lugre", String::as_str);
    let scheduling = args.get(6).map_or("auto", String::as_str);
    let toml = format!("[timing]\nperiod_us = {period_us}\n[controller]\nkind = \"{kind}\"\n[realtime]\nscheduling = \"{scheduling}\"\n");
    let config = Config::from_toml_str(&toml)?;
    let mut opts = pneuservo_launcher::UpOptions::new(config, toml, Trajectory::parse(spec)?);
    opts.duration_s = Some(duration);
    opts.lockstep = mode == "lockstep";
    opts.log_dir = std::env::temp_dir().join("pneuservo-bench");
    opts.domain = format!("bench{}", std::process::id());
    opts.bin_dir = Some(pneuservo_process_tests::profile_dir());
    let report = pneuservo_launcher::up(&opts)?;
    print!("{}", report.to_text());
    println!("{}", report.to_json());
    let _ = std::fs::remove_file(&report.log_path);
    Ok(())
}
