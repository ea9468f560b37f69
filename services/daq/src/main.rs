use clap::Parser;
use pneuservo_runtime::cli::{service_main, CommonArgs};

/// pneuservo DAQ bridge: the rig's clock master (io/measurement out, controller/command in).
#[derive(Debug, Parser)]
#[command(name = "pneuservo-daq", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Run this many cycles, then stop the loop and idle until SIGTERM (default: run forever).
    #[arg(long, value_name = "N")]
    cycles: Option<u64>,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    service_main("daq", |stop| {
        let loaded = args.common.load()?;
        let opts = pneuservo_runtime::clock::ClockOptions { lockstep: false, cycles: args.cycles, config: Some(loaded.config.clone()) };
        pneuservo_daq::run(&loaded.params, &opts, &args.common.domain, args.common.iceoryx2_config.as_deref(), &stop).map(|_| ())
    })
}
