use clap::Parser;
use pneuservo_runtime::cli::{service_main, CommonArgs};

/// pneuservo plant simulator: the clock master in place of the DAQ bridge.
#[derive(Debug, Parser)]
#[command(name = "pneuservo-plant", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Wait for each cycle's command instead of pacing at Ts (deterministic, as fast as possible).
    #[arg(long)]
    lockstep: bool,
    /// Run this many cycles, then stop the loop and idle until SIGTERM (default: run forever).
    #[arg(long, value_name = "N")]
    cycles: Option<u64>,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    service_main("plant", |stop| {
        let loaded = args.common.load()?;
        let opts = pneuservo_plant::ClockOptions { lockstep: args.lockstep, cycles: args.cycles, config: Some(loaded.config.clone()) };
        pneuservo_plant::run(&loaded.params, &opts, &args.common.domain, args.common.iceoryx2_config.as_deref(), &stop).map(|_| ())
    })
}
