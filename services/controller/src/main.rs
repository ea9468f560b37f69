use clap::Parser;
use pneuservo_runtime::cli::{service_main, CommonArgs};

/// pneuservo MSS controller: estimator/state + observer/friction -> controller/command.
#[derive(Debug, Parser)]
#[command(name = "pneuservo-controller", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Lockstep run: wait for the observer's estimate of every cycle while the observer runs.
    #[arg(long)]
    lockstep: bool,
    /// Real time: wait at most this long for the friction estimate of a cycle, µs (default Ts/2).
    #[arg(long, value_name = "US")]
    friction_wait_us: Option<u64>,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    service_main("controller", |stop| {
        let loaded = args.common.load()?;
        let mut opts = pneuservo_controller::ControllerOptions::new(&loaded.params, args.lockstep);
        if let Some(us) = args.friction_wait_us {
            opts.friction_wait = std::time::Duration::from_micros(us);
        }
        pneuservo_controller::run(&loaded.params, &loaded.config, &opts, &args.common.domain, args.common.iceoryx2_config.as_deref(), &stop).map(|_| ())
    })
}
