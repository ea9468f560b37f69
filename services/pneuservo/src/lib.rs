//! `pneuservo`: the user's front door. The binary's `main.rs` only parses and dispatches here.

pub mod cli;
pub mod design;
pub mod experiment;
pub mod figures;
pub mod friction_section;
pub mod identify;
pub mod identify_plot;
pub mod model;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod rig;
pub mod rig_study;
pub mod robustness;
pub mod seeds;
pub mod sim;
pub mod sim_viewer;
pub mod tune;
pub mod tune_cmd;
pub mod up;

use std::io::Write;

use anyhow::{Context, Result};
use cli::{Cli, Command, ConfigCommand, LogCommand, ExperimentCommand, IdentifyCommand, RigCommand};
use pneuservo_core::config::DEFAULT_CONFIG_TOML;

/// Runs one parsed command line, writing its normal output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    match cli.command {
        Command::Sim(args) => {
            let model = model::resolve(&args.model)?;
            if let Some(n) = args.seeds {
                return seeds::run(&model, n, args.json, out);
            }
            let viewer = args.viewer.as_ref().map(|mode| sim_viewer::SimViewer { mode, window_s: args.viewer_window });
            sim::run(&model, args.csv.as_deref(), args.json, viewer, out)
        }
        Command::Design(args) => {
            let model = model::resolve(&args.model)?;
            design::run(&model, args.json, out)
        }
        Command::Up(args) => up::run(&args, out),
        Command::Tune(args) => tune_cmd::run(&args, out),
        Command::Trajectory(args) => up::set_trajectory(&args, out),
        Command::Reproduce(args) => {
            let base = model::load(args.config.as_deref(), &args.set)?.config;
            reproduce::run(&args.out, &base)
        }
        Command::Rig(RigCommand::Check(args)) => rig::check(&args, out),
        Command::Experiment(ExperimentCommand::Friction(args)) => experiment::run(&args, out),
        Command::Identify(IdentifyCommand::Friction(args)) => identify::run(&args, out),
        Command::Log(LogCommand::Export { run, csv }) => {
            let report = pneuservo_launcher::log_export(&run, &csv)?;
            writeln!(out, "{}: {report}; wrote {}", run.display(), csv.display())?;
            Ok(())
        }
        Command::Log(LogCommand::ToRrd { run, file, decimate }) => {
            let stats = pneuservo_viewer::log_to_rrd(&run, &file, decimate).with_context(|| format!("cannot turn {} into a recording", run.display()))?;
            writeln!(out, "{}: {} cycles into {}", run.display(), stats.kept, file.display())?;
            Ok(())
        }
        Command::Config(ConfigCommand::Default) => {
            out.write_all(DEFAULT_CONFIG_TOML.as_bytes()).context("cannot write to stdout")
        }
        Command::Config(ConfigCommand::Check { file, set }) => {
            let config = model::load(Some(&file), &set)?.config;
            writeln!(out, "{}: valid\n\n{}", file.display(), config.to_toml_string())?;
            Ok(())
        }
    }
}
