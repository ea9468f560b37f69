//! The commands that start or steer the process set: `up`, `trajectory`, and the flags of how
//! and where the set runs.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use pneuservo_viewer::ViewerMode;

use super::ModelArgs;

#[derive(Debug, Args)]
pub struct UpArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub process: SetArgs,
    /// Print one JSON object when the run ends.
    #[arg(long)]
    pub json: bool,
    /// Live viewer: spawn | connect[=URL] | save=FILE | off (the viewer bridge's own parser).
    #[arg(long, default_value = "off")]
    pub viewer: ViewerMode,
}

/// How and where the process set runs (`up`, `experiment`).
#[derive(Debug, Clone, Args)]
pub struct SetArgs {
    /// Clock master.
    #[arg(long, value_enum, default_value = "sim")]
    pub plant: PlantArg,
    /// Run as fast as the processes allow: the plant waits for each command (simulator only).
    #[arg(long)]
    pub lockstep: bool,
    /// Directory of the run's log file.
    #[arg(long, default_value = "runs")]
    pub log: PathBuf,
    /// iceoryx2 domain (prefix) of the set: runs in different domains never see each other.
    #[arg(long, default_value = "pneuservo")]
    pub domain: String,
    /// iceoryx2 config file passed to every service (e.g. deploy/iceoryx2.toml).
    #[arg(long)]
    pub iceoryx2_config: Option<PathBuf>,
    /// never | on-failure: start a stage (estimator, observer, controller, viewer bridge) that
    /// dies again, up to 3 times; the watchdog holds the valves safe meanwhile.
    #[arg(long, default_value = "never", value_parser = |s: &str| s.parse::<pneuservo_launcher::RestartPolicy>())]
    pub restart: pneuservo_launcher::RestartPolicy,
    /// Run a design that `pneuservo design` calls unstable on the rig (`--plant daq` refuses one
    /// otherwise); the run's stderr says so.
    #[arg(long)]
    pub allow_unstable: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantArg {
    /// The plant simulator (the default when no rig is attached).
    Sim,
    /// The DAQ bridge on the rig.
    Daq,
}

#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    /// The new reference: step:X[,RAMP_S[,FROM]] | steps:X1,X2,...[@DWELL_S] | sine:X0,A,F | trapezoid:X0,X1,V[,DWELL_S].
    pub spec: String,
    /// iceoryx2 domain of the running set.
    #[arg(long, default_value = "pneuservo")]
    pub domain: String,
    /// Configuration file of the running set (for its period and stroke).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Control period of the running set, µs [config: timing.period_us].
    #[arg(long)]
    pub period_us: Option<u32>,
    /// Set any config key of the running set, KEY=VALUE (repeatable); applied last.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Start this long after the cycle the set last reported, ms.
    #[arg(long, default_value = "50")]
    pub lead_ms: u64,
    /// iceoryx2 config file.
    #[arg(long)]
    pub iceoryx2_config: Option<PathBuf>,
}

/// `pneuservo set`: a live parameter change of a running set.
#[derive(Debug, Clone, Args)]
pub struct LiveSetArgs {
    /// The keys to change, KEY=VALUE (live: controller.*, e.g. kind, profile, u_limit_v and the
    /// gain shape; observer.*, e.g. tau_z_per_s; safety.*).
    #[arg(required = true, value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// iceoryx2 domain of the running set.
    #[arg(long, default_value = "pneuservo")]
    pub domain: String,
    /// The running set's config file, for a set not started by `pneuservo up` (default: the
    /// config its launcher runs, with the changes made so far).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// In force this long after the cycle the set last reported, ms.
    #[arg(long, default_value = "50")]
    pub lead_ms: u64,
    /// iceoryx2 config file.
    #[arg(long)]
    pub iceoryx2_config: Option<PathBuf>,
}
