//! The commands on files: `log export`, `log to-rrd`, `config default`, `config check`.

use std::path::PathBuf;

use clap::Subcommand;

#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Write a logged run as the CSV of `pneuservo sim --csv`.
    Export {
        /// The run's log file (`runs/*.pnlog`).
        run: PathBuf,
        /// The CSV file to write.
        #[arg(long)]
        csv: PathBuf,
    },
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
