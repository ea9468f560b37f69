//! `pneuservo`: the user's front door. The binary's `main.rs` only parses and dispatches here.

pub mod cli;
pub mod design;
pub mod experiment;
pub mod identify;
pub mod log_compare;
pub mod model;
pub mod rig;
pub mod seeds;
pub mod sim;
pub mod sim_viewer;
pub mod tune_cmd;
pub mod up;

use std::io::Write;

use anyhow::{Context, Result};
use cli::{Cli, Command, ConfigCommand, LogCommand, ExperimentCommand, IdentifyCommand, RigCommand};
use pneuservo_core::config::default_config_toml;
use pneuservo_runtime::same_file::refuse_output_over_input;

/// `tracing` to stderr, filtered by `RUST_LOG`; coloured only on a terminal.
pub fn init_tracing() {
    use std::io::IsTerminal;
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .init();
}

/// The exit code of a command, its error printed once to stderr. Output cut off by its reader
/// (`pneuservo ... | head`: EPIPE) ends the command quietly.
pub fn exit_code(result: Result<()>) -> std::process::ExitCode {
    let Err(e) = result else { return std::process::ExitCode::SUCCESS };
    let broken_pipe = e.chain().any(|c| c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe));
    if broken_pipe {
        return std::process::ExitCode::SUCCESS;
    }
    eprintln!("pneuservo: error: {}", error_text(&e));
    std::process::ExitCode::FAILURE
}

/// The error and its causes, each said once: a context that already quotes its cause (a
/// message built with `{e}`) does not repeat it.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let cause = cause.to_string();
        if text.contains(&cause) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&cause);
    }
    text
}

/// Runs one parsed command line, writing its normal output to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    match cli.command {
        Command::Sim(args) => {
            let model = model::resolve(&args.model)?;
            let verdict = design::Verdict::of_model(&model);
            if verdict.is_unstable() {
                eprintln!("pneuservo: warning: simulating a design that is {verdict}");
            }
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
        Command::Set(args) => up::set_live(&args, out),
        Command::Reproduce(args) => {
            let base = pneuservo_runtime::config_file::load_layers(&args.config, |_| {}, &args.set)?.config;
            pneuservo_study::reproduce::run(&args.out, &base)
        }
        Command::Rig(RigCommand::Check(args)) => rig::check(&args, out),
        Command::Experiment(ExperimentCommand::Friction(args)) => experiment::run(&args, out),
        Command::Identify(IdentifyCommand::Friction(args)) => identify::run(&args, out),
        Command::Log(LogCommand::Export { run, csv, parquet }) => {
            if csv.is_some() && csv == parquet {
                anyhow::bail!("--csv and --parquet name the same file: give two files");
            }
            if let Some(csv) = csv {
                let report = pneuservo_launcher::log_export(&run, &csv)?;
                writeln!(out, "{}: {report}; wrote {}", run.display(), csv.display())?;
            }
            if let Some(parquet) = parquet {
                let report = pneuservo_launcher::log_export_parquet(&run, &parquet)?;
                writeln!(out, "{}: {report}; wrote {}", run.display(), parquet.display())?;
            }
            Ok(())
        }
        Command::Log(LogCommand::Compare(args)) => log_compare::run(&args, out),
        Command::Log(LogCommand::ToRrd { run, file, decimate }) => {
            refuse_output_over_input(&file, &[&run], ".rrd file")?;
            let stats = pneuservo_viewer::log_to_rrd(&run, &file, decimate).with_context(|| format!("cannot turn {} into a recording", run.display()))?;
            writeln!(out, "{}: {} cycles into {}", run.display(), stats.kept, file.display())?;
            Ok(())
        }
        Command::Config(ConfigCommand::Default) => {
            out.write_all(default_config_toml().as_bytes()).context("cannot write to stdout")
        }
        Command::Config(ConfigCommand::Check { file, set, allow_unstable }) => {
            let loaded = model::load(Some(&file), &set)?;
            model::warn_implausible(&loaded.config);
            let verdict = design::Verdict::of_model(&model::Model::of_config(loaded.config.clone(), loaded.params)?);
            if verdict.is_unstable() && !allow_unstable {
                return Err(design::unstable_design(verdict).context(format!("{}: not valid for a rig (--allow-unstable accepts it)", file.display())));
            }
            writeln!(out, "{}: valid; design {verdict}\n\n{}", file.display(), loaded.config.to_toml_string())?;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::error_text;

    #[test]
    fn a_cause_the_context_already_quotes_is_said_once() {
        let cause = std::io::Error::other("timing.period_us = 0: must be within [100, 100000]");
        let e = anyhow::Error::new(std::io::Error::other(cause.to_string())).context(format!("invalid config: {cause}"));
        assert_eq!(format!("{e:#}").matches("timing.period_us").count(), 2, "anyhow's own chain repeats it");
        assert_eq!(error_text(&e), "invalid config: timing.period_us = 0: must be within [100, 100000]");
        let e = anyhow::anyhow!("no such file").context("cannot read a.toml");
        assert_eq!(error_text(&e), "cannot read a.toml: no such file");
    }
}
