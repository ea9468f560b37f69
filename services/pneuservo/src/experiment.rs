//! `pneuservo experiment friction`: the identification cycle through the process set, two runs
//! of the set with a fit between them. Stage 1: fast constant-velocity passes under plain MSS,
//! then the force-controlled break-away ramps. Its fit puts a first friction into the model of
//! stage 2: constant-velocity passes from 18 to 300 mm/s under MSS + LuGre (the configured
//! design, delay margin kept), which slides steadily where plain MSS sticks and slips. One run
//! log per stage, a progress bar each; `identify friction` takes both logs. Ctrl-C stops the set
//! safely (the launcher's stop order, valves to their safe state) and keeps what was logged.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_core::identification::cycle::{stage1_config, stage2_config, CycleLayout};
use pneuservo_core::trajectory::Trajectory;
use pneuservo_launcher::{Progress, UpOptions};

use crate::cli::{ControllerArg, ExperimentFrictionArgs};
use crate::model;

fn positive(what: &str, values: &[f64]) -> Result<()> {
    if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        bail!("invalid {what}: {v}; every value must be > 0 (each is run in both directions)");
    }
    Ok(())
}

/// The cycle's layout from the flags.
pub fn layout(args: &ExperimentFrictionArgs) -> Result<CycleLayout> {
    let mut l = CycleLayout { from_m: args.from, to_m: args.to, passes: args.passes, ..CycleLayout::default() };
    if let Some(v) = &args.velocities {
        positive("--velocities", v)?;
        l.fast_speeds_m_s = v.clone();
    }
    if let Some(v) = &args.compensated_velocities {
        positive("--compensated-velocities", v)?;
        l.compensated_speeds_m_s = v.clone();
    }
    if let Some(r) = &args.rates {
        positive("--rates", r)?;
        l.rates_n_s = r.clone();
    }
    Ok(l)
}

struct StageRun {
    log: PathBuf,
    wall_s: f64,
    interrupted: bool,
}

fn run_stage(args: &ExperimentFrictionArgs, config: &Config, spec: &str, name: &str, out: &mut dyn Write) -> Result<StageRun> {
    let params = Params::designed(config).with_context(|| format!("{name}'s config"))?;
    let trajectory = Trajectory::parse(spec)?;
    trajectory.check_stroke(params.rig.stroke_m)?;
    let duration_s = trajectory.default_duration_s();
    let cycles = pneuservo_core::simulation::closed_loop::cycles_in(duration_s, params.period.s);
    let mut opts = UpOptions::new(config.clone(), config.to_toml_string(), trajectory);
    opts.duration_s = Some(duration_s);
    crate::up::set_options(&args.process, &mut opts);
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(cycles) };
    bar.set_style(
        ProgressStyle::with_template(&format!("{{spinner}} {name} [{{bar:40}}] {{percent:>3}}% {{msg}} (elapsed {{elapsed}}, eta {{eta}})"))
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
        "{name}: {} cycles ({duration_s:.0} s of experiment) in {wall_s:.1} s wall time{}{}",
        report.cycles,
        if report.interrupted { ", interrupted (Ctrl-C): the log holds what ran" } else { "" },
        if report.missed_cycles > 0 { format!(", {} missed cycles", report.missed_cycles) } else { String::new() },
    )?;
    writeln!(out, "log: {}", report.log_path.display())?;
    Ok(StageRun { log: report.log_path, wall_s, interrupted: report.interrupted })
}

pub fn run(args: &ExperimentFrictionArgs, out: &mut dyn Write) -> Result<()> {
    let layout = layout(args)?;
    let user = model::resolve_config(&args.setup, Some(ControllerArg::Mss))?.config;
    // After `--set`, as always: the experiment's own controller settings are not the user's.
    let c1 = stage1_config(&user);
    let spec1 = layout.stage1_spec(&Params::new(&c1)?);
    crate::up::note_new_log_dir(&args.process.log);
    writeln!(out, "friction experiment {}", if args.process.lockstep { "in lockstep" } else { "in real time" })?;
    let one = run_stage(args, &c1, &spec1, "stage 1 (fast passes, break-away ramps)", out)?;
    if one.interrupted {
        return Ok(());
    }
    let fit_started = Instant::now();
    let first = pneuservo_study::identification::identify_runs(std::slice::from_ref(&one.log)).context("the fit of stage 1, which stage 2's model needs")?;
    let fit_s = fit_started.elapsed().as_secs_f64();
    let c2 = stage2_config(&user, &first.identification);
    let two = run_stage(args, &c2, &layout.stage2_spec(), "stage 2 (compensated passes)", out)?;
    writeln!(out, "the whole cycle: {:.1} s wall time (stage 1 {:.1} s, its fit {fit_s:.1} s, stage 2 {:.1} s)", one.wall_s + fit_s + two.wall_s, one.wall_s, two.wall_s)?;
    writeln!(out, "next: pneuservo identify friction {} {} --out friction.toml --plot friction.png", one.log.display(), two.log.display())?;
    Ok(())
}
