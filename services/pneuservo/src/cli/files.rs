//! The commands on files: `log export`, `log compare`, `log to-rrd`, `config default`, `config check`.

use std::path::PathBuf;

use clap::{ArgGroup, Args, Subcommand};

#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Write a logged run as the CSV of `pneuservo sim --csv`, as Parquet, or both.
    #[command(group(ArgGroup::new("output").required(true).multiple(true).args(["csv", "parquet"])))]
    Export {
        /// The run's log file (`runs/*.pnlog`).
        run: PathBuf,
        /// The CSV file to write.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// The Parquet file to write: a `seq` column and the CSV's columns, typed (UInt64,
        /// Float64), zstd-compressed; the run's resolved config and its events (trajectory
        /// changes) as file metadata (`pneuservo.config`, `pneuservo.events`, `pneuservo.run`).
        #[arg(long)]
        parquet: Option<PathBuf>,
    },
    /// Print the metrics of several logged runs side by side (and of the segments between the
    /// trajectory changes of a run), and plot their position errors and valve commands.
    Compare(CompareArgs),
    /// Turn a logged run into a Rerun recording (.rrd) with the live viewer's entities and layout.
    ToRrd {
        /// The run's log file (`runs/*.pnlog`).
        run: PathBuf,
        /// The .rrd file to write (open it with `rerun FILE`).
        file: PathBuf,
        /// Keep every Nth cycle.
        #[arg(long, default_value_t = 1)]
        decimate: u32,
    },
}

#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print the complete default configuration as TOML, every key with its unit.
    Default,
    /// Check a configuration file and print it resolved (every key).
    Check {
        /// The TOML file to check.
        file: PathBuf,
        /// Set any config key on top of the file, KEY=VALUE (repeatable), checked like the file.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Call a file valid although its design is unstable (`pneuservo design` says why).
        #[arg(long)]
        allow_unstable: bool,
    },
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The runs' log files (`runs/*.pnlog`), each once.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Write an overlay plot (PNG): position error and valve command against time, one colour per run.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}
