//! `experiment friction` (through the process set) and `identify friction` (fit to its logs).

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::{SetArgs, SetupArgs};

#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The friction identification cycle, two runs of the process set: stage 1 (fast passes
    /// under plain MSS, force-controlled break-away ramps), a first fit, stage 2 (compensated
    /// passes under MSS + LuGre with that friction); one run log each (then run
    /// `pneuservo identify friction LOG1 LOG2`).
    Friction(ExperimentFrictionArgs),
}

#[derive(Debug, Args)]
pub struct ExperimentFrictionArgs {
    /// Speeds of stage 1's passes (plain MSS), m/s, comma-separated [default: 5 log-spaced from 0.1 to 0.4].
    #[arg(long, value_delimiter = ',')]
    pub velocities: Option<Vec<f64>>,
    /// Speeds of stage 2's passes (MSS + LuGre), m/s [default: 8 log-spaced from 0.018 to 0.3].
    #[arg(long, value_delimiter = ',')]
    pub compensated_velocities: Option<Vec<f64>>,
    /// Rates of the break-away ramps, N/s [default: 2,4,8,16,32,32,16,8,4].
    #[arg(long, value_delimiter = ',')]
    pub rates: Option<Vec<f64>>,
    /// Back-and-forth cycles per speed (each one pass per direction).
    #[arg(long, default_value_t = 2)]
    pub passes: u32,
    /// Start and far end of the passes, m.
    #[arg(long, default_value_t = 0.05)]
    pub from: f64,
    #[arg(long, default_value_t = 0.25)]
    pub to: f64,
    /// The model flags of `up` (the controller is plain MSS).
    #[command(flatten)]
    pub setup: SetupArgs,
    #[command(flatten)]
    pub process: SetArgs,
    /// No progress bar (e.g. in scripts and tests).
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Subcommand)]
pub enum IdentifyCommand {
    /// Fit the LuGre friction to experiment runs and write a `[friction]` section `--config` accepts.
    Friction(IdentifyFrictionArgs),
}

#[derive(Debug, Args)]
pub struct IdentifyFrictionArgs {
    /// Run logs of `pneuservo experiment friction` (`runs/*.pnlog`).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Write the `[friction]` section (TOML) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the static map with error bars and the fitted curves (PNG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}
