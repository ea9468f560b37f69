//! `rig check`: bring-up of a rig.

use std::path::PathBuf;

use clap::{Args, Subcommand};

#[derive(Debug, Subcommand)]
pub enum RigCommand {
    /// With the valves in the safe state: every input's mean, σ, min/max in units and counts with
    /// rail / range / constant flags, and the timer's lateness at the loop period; `--move` adds
    /// small, bounded valve pulses each way to check the polarity. Exits non-zero if the wiring is
    /// flagged (a channel, the polarity); a late timer is a warning.
    Check(RigCheckArgs),
}

#[derive(Debug, Args)]
pub struct RigCheckArgs {
    /// Configuration file (TOML) with the `[daq]` section of the rig.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Set any config key, KEY=VALUE (repeatable), checked like the file.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// How long to read the inputs, s.
    #[arg(long, default_value_t = 3.0)]
    pub seconds: f64,
    /// Add small valve pulses each way (ramped, stopped after a few mm, the valves safe and the
    /// piston still between them) and check that the position moves the expected way.
    #[arg(long = "move")]
    pub move_valves: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}
