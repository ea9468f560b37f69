use clap::Parser;
use pneuservo_runtime::cli::{service_main, CommonArgs};

/// pneuservo friction observer: estimator/state + reference -> observer/friction.
#[derive(Debug, Parser)]
#[command(name = "pneuservo-observer", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    service_main("observer", |stop| {
        let loaded = args.common.load()?;
        pneuservo_observer::run(&loaded.params, &loaded.config, &args.common.domain, args.common.iceoryx2_config.as_deref(), &stop).map(|_| ())
    })
}
