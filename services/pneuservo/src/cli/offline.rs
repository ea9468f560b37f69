//! The commands that run the loop on the simulator in this process: `sim`, `design`, `tune`,
//! `reproduce`.

use std::path::PathBuf;

use clap::Args;
use pneuservo_viewer::ViewerMode;

use super::{ControllerArg, ModelArgs, SensorsArg};

#[derive(Debug, Args)]
pub struct SimArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Write the trace, one row per cycle.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print one JSON object with the metrics instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also show the run in a Rerun viewer: spawn | connect[=URL] | save=FILE (as `up --viewer`;
    /// `off`, the default, shows none).
    #[arg(long)]
    pub viewer: Option<ViewerMode>,
    /// With `--viewer`: the views show the last SECONDS of the run (0: all of it) [default: the
    /// config's viewer.window_s in a viewer, the whole run in a file].
    #[arg(long, value_name = "SECONDS", requires = "viewer", allow_hyphen_values = true, value_parser = crate::sim_viewer::parse_window)]
    pub viewer_window: Option<f64>,
    /// Run N noise seeds (sensors.seed, +1, ...) in parallel and print the mean / min / max of
    /// every metric (`--json`: each key with `_mean`, `_min`, `_max`, plus `seeds`).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=10_000), conflicts_with_all = ["csv", "viewer"])]
    pub seeds: Option<u32>,
}

#[derive(Debug, Args)]
pub struct DesignArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object (gains, max_loop_gain, max_pole_radius, stable, ...).
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Controller to tune [config: controller.kind, default lugre].
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Sensor realism of the simulated plant [default: rig, the stand-in for a real rig].
    #[arg(long, value_enum, default_value = "rig")]
    pub sensors: SensorsArg,
    /// The model (TOML; repeatable, later files layered over earlier ones); the plants of the
    /// family are built around it.
    #[arg(long)]
    pub config: Vec<PathBuf>,
    /// Set any config key of the model, KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Scenarios, separated by `;`.
    #[arg(long, default_value = pneuservo_study::tune::DEFAULT_SCENARIOS)]
    pub scenarios: String,
    /// Candidate shapes evaluated, the default shape included (each runs every scenario on every plant).
    #[arg(long, default_value_t = 80)]
    pub evaluations: usize,
    /// Tune on the model only, without the family of plants around it.
    #[arg(long)]
    pub model_only: bool,
    /// Write the tuned shape as a TOML fragment that `--config` accepts.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object (default_worst_mm, tuned_worst_mm, both shapes, every cell).
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory for report.md and the figures.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Base configuration of every scenario (TOML); each scenario sets its own controller kind,
    /// gain profile, sensor profile and estimator on top. Repeatable, later files layered over
    /// earlier ones.
    #[arg(long)]
    pub config: Vec<PathBuf>,
    /// Set any config key of the base configuration, KEY=VALUE (repeatable), e.g.
    /// truth.rig.mass_kg=1.0; applied after --config, under each scenario's own settings.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}
