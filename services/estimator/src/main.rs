use clap::Parser;
use pneuservo_runtime::cli::{service_main, CommonArgs};

/// pneuservo state estimator: io/measurement -> estimator/state.
#[derive(Debug, Parser)]
#[command(name = "pneuservo-estimator", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    service_main("estimator", |stop| {
        let loaded = args.common.load()?;
        pneuservo_estimator::run(&loaded.params, &args.common.domain, args.common.iceoryx2_config.as_deref(), &stop).map(|_| ())
    })
}
