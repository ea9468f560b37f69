//! The command line of `pneuservo` (DESIGN §7).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Debug, Parser)]
#[command(name = "pneuservo", version, about = "Position control of a pneumatic cylinder: MSS with a LuGre friction compensator")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the whole loop in one process (offline simulation) and print its metrics.
    Sim(SimArgs),
    /// Run every scenario of the paper for both controllers and write DIR/report.md with PNG figures.
    Reproduce(ReproduceArgs),
    /// Configuration helpers.
    #[command(subcommand)]
    Config(ConfigCommand),
}

#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print the complete default configuration as TOML, every key with its unit.
    Default,
    /// Check a configuration file and print it resolved (every key).
    Check {
        /// The TOML file to check.
        file: PathBuf,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    Mss,
    Lugre,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProfileArg {
    Tuned,
    Paper,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SensorsArg {
    Paper,
    Rig,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorArg {
    Measured,
    Differentiator,
    /// Kalman filter on [x, v, d] driven by the measured force (ours).
    Kalman,
}

/// The model flags shared by `sim` and `up`; each overrides the config file.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Controller: plain MSS or MSS with the LuGre friction compensator [config: controller.kind, default lugre].
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Reference: step:X[,RAMP_S[,FROM]] | steps:X1,X2,...[@DWELL_S] | sine:X0,A,F (metres, seconds, hertz).
    #[arg(long, default_value = "step:0.25")]
    pub trajectory: String,
    /// Gain profile [config: controller.profile, default tuned].
    #[arg(long, value_enum)]
    pub profile: Option<ProfileArg>,
    /// Sensor realism [config: sensors.profile, default paper].
    #[arg(long, value_enum)]
    pub sensors: Option<SensorsArg>,
    /// State estimator [default: measured where a velocity is measured, else differentiator].
    #[arg(long, value_enum)]
    pub estimator: Option<EstimatorArg>,
    /// Run length, s [default: steps 3 s, sines three periods and at least 6 s].
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Control period, µs [config: timing.period_us, default 1160].
    #[arg(long)]
    pub period_us: Option<u32>,
    /// Configuration file (TOML); see `pneuservo config default`.
    #[arg(long)]
    pub config: Option<PathBuf>,
}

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
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory for report.md and the figures.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
}
