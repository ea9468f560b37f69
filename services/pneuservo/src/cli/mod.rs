//! The command line of `pneuservo` (docs/design.md §7): the commands here, their flags in one file per
//! group of commands.

mod files;
mod identification;
mod model_flags;
mod offline;
mod process_set;
mod rig;

use clap::{Parser, Subcommand};

pub use self::files::{CompareArgs, ConfigCommand, LogCommand};
pub use self::identification::{ExperimentCommand, ExperimentFrictionArgs, IdentifyCommand, IdentifyFrictionArgs};
pub use self::model_flags::{ControllerArg, EstimatorArg, ModelArgs, ProfileArg, SensorsArg, SetupArgs};
pub use self::offline::{DesignArgs, ReproduceArgs, SimArgs, TuneArgs};
pub use self::process_set::{LiveSetArgs, PlantArg, SetArgs, TrajectoryArgs, UpArgs};
pub use self::rig::{RigCheckArgs, RigCommand};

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
    /// Start the process set (plant simulator or DAQ bridge, estimator, observer, controller,
    /// logger) over iceoryx2, run it, and print the metrics, loop latency and log counts.
    Up(UpArgs),
    /// Change the reference of a running set (`pneuservo up` in the same domain).
    Trajectory(TrajectoryArgs),
    /// Change parameters of a running set live (controller, observer, safety keys), validated
    /// like the config file and in force in every process at one announced cycle.
    Set(LiveSetArgs),
    /// Print the designed gains, the worst per-sample loop gain and the stability of the
    /// linearised sampled loop over the stroke: whether a design will limit-cycle, before a run.
    Design(DesignArgs),
    /// Search the auto design's shape (rate ratios, observer integral ratio, gain margin) on the
    /// simulator over a scenario set and a family of plants around the model; write the best as
    /// a TOML fragment for `--config`.
    Tune(TuneArgs),
    /// Run every scenario of the paper for both controllers and write DIR/report.md with PNG figures.
    Reproduce(ReproduceArgs),
    /// Rig bring-up.
    #[command(subcommand)]
    Rig(RigCommand),
    /// Identification experiments through the process set.
    #[command(subcommand)]
    Experiment(ExperimentCommand),
    /// Fit model parameters to logged experiment runs.
    #[command(subcommand)]
    Identify(IdentifyCommand),
    /// Logged runs.
    #[command(subcommand)]
    Log(LogCommand),
    /// Configuration helpers.
    #[command(subcommand)]
    Config(ConfigCommand),
}

