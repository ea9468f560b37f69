//! The arguments every service binary takes, and loading its config (through
//! [`crate::config_file`], the one resolver).

use std::path::{Path, PathBuf};


use pneuservo_core::config::realtime::Scheduling;
use pneuservo_interfaces::domain::DEFAULT_DOMAIN;

#[derive(Debug, Clone, clap::Args)]
pub struct CommonArgs {
    /// The pneuservo TOML config (default: the built-in defaults).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The iceoryx2 domain (prefix) of the run; all processes of a run use the same.
    #[arg(long, value_name = "NAME", default_value = DEFAULT_DOMAIN)]
    pub domain: String,
    /// An iceoryx2 config file (deploy/iceoryx2.toml); the domain's prefix is applied on top.
    #[arg(long, value_name = "FILE")]
    pub iceoryx2_config: Option<PathBuf>,
    /// Overrides any config key, e.g. `--set rig.mass_kg=0.6` (repeatable, after the file).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The run's design as the launcher resolved it once (absent: resolved here, from the config).
    #[arg(long, value_name = "FILE")]
    pub resolved: Option<PathBuf>,
    /// Overrides `[realtime] scheduling` for this process: auto, fifo or normal (`pneuservo up
    /// --lockstep` runs its set on the normal scheduler: a lockstep run takes every core it gets).
    #[arg(long, value_name = "POLICY", value_parser = parse_scheduling)]
    pub scheduling: Option<Scheduling>,
}

fn parse_scheduling(s: &str) -> Result<Scheduling, String> {
    match s {
        "auto" => Ok(Scheduling::Auto),
        "fifo" => Ok(Scheduling::Fifo),
        "normal" => Ok(Scheduling::Normal),
        other => Err(format!("`{other}`: allowed are auto, fifo and normal")),
    }
}

pub use crate::config_file::LoadedConfig;

/// Reads, parses and validates a config file; errors name the file and the offending key.
pub fn load_config(path: Option<&Path>) -> anyhow::Result<LoadedConfig> {
    Ok(crate::config_file::load(path, &[])?)
}

impl CommonArgs {
    /// The config of `--config` with `--set` on top, validated, with the design of `--resolved`
    /// (or, without it, resolved here).
    pub fn load(&self) -> anyhow::Result<LoadedConfig> {
        use crate::config_file::DesignSource;
        let design = self.resolved.as_deref().map_or(DesignSource::Resolve, DesignSource::Pinned);
        let mut loaded = crate::config_file::load_designed(self.config.as_deref(), |_| {}, &self.set, design)?;
        if let Some(scheduling) = self.scheduling {
            loaded.params.realtime.scheduling = scheduling;
        }
        Ok(loaded)
    }
}

/// How long the viewer bridge, once stopped, waits for a slow viewer to take its last batches.
/// The launcher waits this long and a margin before it kills the bridge, so a live viewer that
/// lags (a web viewer rendering in software on the same PC) does not make the run end unclean.
pub const VIEWER_FINISH_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// `tracing` to stderr, filtered by `RUST_LOG` (default `info`); coloured only on a terminal.
pub fn init_tracing() {
    use std::io::IsTerminal;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .try_init();
}

/// The exit code of a service whose file could not grow: the disk is full (ENOSPC), the quota or
/// the file size limit (RLIMIT_FSIZE: EFBIG) is reached. The launcher names it (EX_IOERR).
pub const EXIT_NO_SPACE: u8 = 74;

/// Whether `e` or one of its causes is a write that found no space (see [`EXIT_NO_SPACE`]).
pub fn is_no_space(e: &anyhow::Error) -> bool {
    use std::io::ErrorKind;
    e.chain().filter_map(|c| c.downcast_ref::<std::io::Error>()).any(|io| {
        matches!(io.kind(), ErrorKind::StorageFull | ErrorKind::FileTooLarge | ErrorKind::QuotaExceeded)
    })
}

/// Runs a service's `main`: tracing, signal handlers, then `body` with the token SIGTERM/SIGINT
/// set, for it to pass to its loop; an error is printed to stderr with its causes and the process
/// exits with code 1 ([`EXIT_NO_SPACE`] for a full disk).
pub fn service_main(role: &str, body: impl FnOnce(crate::stop::Stop) -> anyhow::Result<()>) -> std::process::ExitCode {
    init_tracing();
    let stop = match crate::signals::stop_on_signals() {
        Ok(stop) => stop,
        Err(e) => {
            eprintln!("pneuservo-{role}: cannot install signal handlers: {e}");
            return std::process::ExitCode::from(1);
        }
    };
    crate::signals::tighten_timer_slack();
    crate::signals::fail_writes_past_the_file_size_limit();
    match body(stop) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pneuservo-{role}: error: {e:#}");
            std::process::ExitCode::from(if is_no_space(&e) { EXIT_NO_SPACE } else { 1 })
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Debug, Parser)]
    struct Service {
        #[command(flatten)]
        common: CommonArgs,
    }

    #[test]
    fn every_service_takes_set_after_its_config() {
        let args = Service::try_parse_from(["svc", "--set", "rig.mass_kg=0.6", "--set", "rig.mass_kg=0.7"]).expect("parses");
        let loaded = args.common.load().expect("valid");
        assert_eq!(loaded.params.rig.mass_kg, 0.7);
        let args = Service::try_parse_from(["svc", "--set", "rig.mass_kg=-1"]).expect("parses");
        let e = args.common.load().expect_err("negative").to_string();
        assert_eq!(e, "--set rig.mass_kg=-1: invalid config: rig.mass_kg = -1: must be > 0");
    }

    #[test]
    fn scheduling_overrides_the_config_for_this_process_only() {
        let args = Service::try_parse_from(["svc", "--scheduling", "normal"]).expect("parses");
        assert_eq!(args.common.load().expect("valid").params.realtime.scheduling, Scheduling::Normal);
        let default = Service::try_parse_from(["svc"]).expect("parses");
        assert_eq!(default.common.load().expect("valid").params.realtime.scheduling, Scheduling::Auto);
        let e = Service::try_parse_from(["svc", "--scheduling", "rt"]).expect_err("not a policy").to_string();
        assert!(e.contains("allowed are auto, fifo and normal"), "{e}");
    }
}

#[cfg(test)]
mod no_space_tests {
    use super::*;

    #[test]
    fn a_full_disk_or_file_size_limit_anywhere_in_the_chain_is_no_space() {
        let efbig = anyhow::Error::new(std::io::Error::from_raw_os_error(libc::EFBIG)).context("write log");
        let enospc = anyhow::Error::new(std::io::Error::from_raw_os_error(libc::ENOSPC));
        let denied = anyhow::Error::new(std::io::Error::from_raw_os_error(libc::EACCES));
        assert!(is_no_space(&efbig) && is_no_space(&enospc));
        assert!(!is_no_space(&denied) && !is_no_space(&anyhow::anyhow!("no io error")));
    }
}
