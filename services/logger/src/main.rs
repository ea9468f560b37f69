use std::path::PathBuf;

use clap::Parser;
use pneuservo_runtime::cli::{service_main, CommonArgs};

/// pneuservo logger: every sample of every topic into one log file per run.
#[derive(Debug, Parser)]
#[command(name = "pneuservo-logger", version)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// The log file to create (it must not exist).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    service_main("logger", || {
        let loaded = args.common.load()?;
        let opts = pneuservo_logger::LoggerOptions {
            flush_interval: std::time::Duration::from_millis(u64::from(loaded.params.flush_interval_ms)),
            config_toml: loaded.toml.clone(),
        };
        pneuservo_logger::run(&opts, &args.out, &args.common.domain, args.common.iceoryx2_config.as_deref()).map(|_| ())
    })
}
