//! What `pneuservo up` is asked to do, and where it finds its config and the service binaries.

use std::path::{Path, PathBuf};
use std::time::Duration;

use pneuservo_core::config::Config;
use pneuservo_core::trajectory::Trajectory;

use pneuservo_runtime::stop::Stop;

use crate::supervisor::RestartPolicy;

/// Which clock master runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantKind {
    /// The plant simulator.
    Sim,
    /// The DAQ bridge on the rig.
    Daq,
}

/// Everything `pneuservo up` needs; the config is already parsed and validated.
#[derive(Debug, Clone)]
pub struct UpOptions {
    pub config: Config,
    /// The config text as the user wrote it (stored in the log; the services read it).
    pub config_toml: String,
    pub trajectory: Trajectory,
    /// Run length, s (None: the trajectory's default).
    pub duration_s: Option<f64>,
    pub lockstep: bool,
    pub plant: PlantKind,
    /// Where the run's log file goes (created if missing).
    pub log_dir: PathBuf,
    pub domain: String,
    /// `spawn`, `connect[=URL]`, `save=FILE` or `off`: anything but `off` starts `pneuservo-viewer --mode MODE`.
    pub viewer: String,
    /// Print the report as one JSON object (else as text).
    pub json: bool,
    /// Where the service binaries are (None: beside the current executable).
    pub bin_dir: Option<PathBuf>,
    /// deploy/iceoryx2.toml, passed to every service.
    pub iceoryx2_config: Option<PathBuf>,
    /// How long the services get to come up.
    pub startup_timeout: Duration,
    /// Called every few milliseconds while the set runs with the last cycle the clock master reported.
    pub progress: Option<Progress>,
    /// What to do when a stage dies mid-run.
    pub restart: RestartPolicy,
    /// Set it to stop the run early (it still reports); nobody sets a fresh token.
    pub stop: Stop,
}

/// A progress callback (the cycle the clock master last reported).
#[derive(Clone)]
pub struct Progress(pub std::sync::Arc<dyn Fn(u64) + Send + Sync>);

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress(..)")
    }
}

impl UpOptions {
    /// Options with the defaults of docs/design.md §7 (`--log` defaults to `./runs`).
    pub fn new(config: Config, config_toml: String, trajectory: Trajectory) -> UpOptions {
        UpOptions {
            config,
            config_toml,
            trajectory,
            duration_s: None,
            lockstep: false,
            plant: PlantKind::Sim,
            log_dir: PathBuf::from("runs"),
            domain: pneuservo_interfaces::domain::DEFAULT_DOMAIN.to_string(),
            viewer: "off".to_string(),
            json: false,
            bin_dir: None,
            iceoryx2_config: None,
            startup_timeout: Duration::from_secs(20),
            progress: None,
            restart: RestartPolicy::Never,
            stop: Stop::new(),
        }
    }
}

/// Reads, parses and validates a config file (for callers that have a path, and for tests):
/// errors name the offending key.
pub fn load_config_file(path: &Path) -> anyhow::Result<(Config, String)> {
    let loaded = pneuservo_runtime::cli::load_config(Some(path))?;
    Ok((loaded.config, loaded.toml))
}

