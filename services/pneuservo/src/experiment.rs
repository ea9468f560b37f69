//! `pneuservo experiment friction`: the identification experiment through the process set,
//! under plain MSS (the friction is measured, not compensated), one run log, a progress bar.
//! Ctrl-C stops the set safely (the launcher's stop order, valves to their safe state) and
//! keeps what was logged.

use std::io::Write;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use pneuservo_core::identification::friction_experiment::default_speeds_m_s;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_launcher::{Progress, UpOptions};

use crate::cli::{ControllerArg, ExperimentFrictionArgs};
use crate::model;

/// The experiment's trajectory spec.
pub fn spec(args: &ExperimentFrictionArgs) -> Result<String> {
    let speeds = args.velocities.clone().unwrap_or_else(default_speeds_m_s);
    if let Some(v) = speeds.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        bail!("invalid --velocities: {v} m/s; every speed must be > 0 (each is run in both directions)");
    }
    let list: Vec<String> = speeds.iter().map(|v| v.to_string()).collect();
    Ok(format!("friction:{},{},{}@{}", args.from, args.to, args.passes, list.join(",")))
}

pub fn run(args: &ExperimentFrictionArgs, out: &mut dyn Write) -> Result<()> {
    let mut config = model::resolve_config(&args.setup, Some(ControllerArg::Mss))?.config;
    // After `--set`, as always: the experiment's own controller settings are not the user's.
    pneuservo_core::identification::friction_experiment::experiment_controller(&mut config);
    let params = Params::designed(&config)?;
    let trajectory = Trajectory::parse(&spec(args)?)?;
    trajectory.check_stroke(params.rig.stroke_m)?;
    let duration_s = trajectory.default_duration_s();
    let cycles = pneuservo_core::simulation::closed_loop::cycles_in(duration_s, params.period.s);
    let mut opts = UpOptions::new(config.clone(), config.to_toml_string(), trajectory);
    opts.duration_s = Some(duration_s);
    crate::up::set_options(&args.process, &mut opts);
    crate::up::note_new_log_dir(&args.process.log);
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(cycles) };
    bar.set_style(
        ProgressStyle::with_template("{spinner} friction experiment [{bar:40}] {percent:>3}% {msg} (elapsed {elapsed}, eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let period_s = params.period.s;
    let for_bar = bar.clone();
    opts.progress = Some(Progress(Arc::new(move |seq| {
        for_bar.set_position(seq);
        for_bar.set_message(format!("t = {:.0} s", seq as f64 * period_s));
    })));
    let started = Instant::now();
    opts.stop = pneuservo_runtime::signals::stop_on_signals().map_err(|e| anyhow::anyhow!("cannot install the Ctrl-C handler: {e}"))?;
    let report = pneuservo_launcher::up(&opts);
    bar.finish_and_clear();
    let report = report?;
    let wall_s = started.elapsed().as_secs_f64();
    writeln!(
        out,
        "friction experiment {}: {} cycles ({:.0} s of experiment) in {wall_s:.1} s wall time{}{}",
        if args.process.lockstep { "in lockstep" } else { "in real time" },
        report.cycles,
        duration_s,
        if report.interrupted { ", interrupted (Ctrl-C): the log holds what ran" } else { "" },
        if report.missed_cycles > 0 { format!(", {} missed cycles", report.missed_cycles) } else { String::new() },
    )?;
    writeln!(out, "log: {}", report.log_path.display())?;
    writeln!(out, "next: pneuservo identify friction {} --out friction.toml --plot friction.png", report.log_path.display())?;
    Ok(())
}
