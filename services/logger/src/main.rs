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
    /// The log file's mode, octal: the rig user writes, its group reads, others nothing.
    #[arg(long, value_name = "OCTAL", default_value = "640", value_parser = pneuservo_runtime::file_access::parse_mode)]
    log_mode: u32,
    /// The group that may read the log (default: the logger's own group); the logger's user must
    /// be a member.
    #[arg(long, value_name = "NAME")]
    log_group: Option<String>,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    service_main("logger", |stop| {
        let loaded = args.common.load()?;
        let opts = pneuservo_logger::LoggerOptions {
            flush_interval: std::time::Duration::from_millis(u64::from(loaded.params.flush_interval_ms)),
            config_toml: loaded.toml.clone(),
            design: loaded.params.design(),
            file_mode: args.log_mode,
            group: args.log_group.clone(),
        };
        pneuservo_logger::run(&opts, &args.out, &args.common.domain, args.common.iceoryx2_config.as_deref(), &stop).map(|_| ())
    })
}
