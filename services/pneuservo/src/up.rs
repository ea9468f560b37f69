//! `pneuservo up` and `pneuservo trajectory`: the process set, through `pneuservo-launcher`.

use std::io::Write;
use std::time::Duration;

use anyhow::{Context, Result};
use pneuservo_core::trajectory::Trajectory;
use pneuservo_launcher::{PlantKind, UpOptions};

use crate::cli::{PlantArg, SetArgs, TrajectoryArgs, UpArgs};
use crate::model;

pub fn run(args: &UpArgs, out: &mut dyn Write) -> Result<()> {
    let model = model::resolve(&args.model)?;
    if let Some(w) = crate::design::warning(&model.params) {
        let unstable = model.params.controller.auto.is_some_and(|a| !a.stable);
        if unstable && args.process.plant == PlantArg::Daq && !args.allow_unstable_design {
            anyhow::bail!("{w}; refusing to run it on the rig (--plant daq) without --allow-unstable-design");
        }
        eprintln!("pneuservo up: {w}");
    }
    // The services read the resolved config (file plus flags), so they run what was asked for.
    let config_toml = model.config.to_toml_string();
    let mut opts = UpOptions::new(model.config.clone(), config_toml, model.trajectory.clone());
    opts.duration_s = Some(model.duration_s);
    set_options(&args.process, &mut opts);
    opts.viewer = args.viewer.to_string();
    opts.json = args.json;
    let report = pneuservo_launcher::up(&opts)?;
    if args.json {
        writeln!(out, "{}", report.to_json())?;
    } else {
        write!(out, "{}", report.to_text())?;
    }
    Ok(())
}

/// The process-set flags into the launcher's options.
pub fn set_options(set: &SetArgs, opts: &mut UpOptions) {
    opts.lockstep = set.lockstep;
    opts.plant = match set.plant {
        PlantArg::Sim => PlantKind::Sim,
        PlantArg::Daq => PlantKind::Daq,
    };
    opts.log_dir = set.log.clone();
    opts.domain = set.domain.clone();
    opts.iceoryx2_config = set.iceoryx2_config.clone();
    opts.restart = set.restart;
}

pub fn set_trajectory(args: &TrajectoryArgs, out: &mut dyn Write) -> Result<()> {
    let flags = |config: &mut pneuservo_core::config::Config| {
        if let Some(us) = args.period_us {
            config.timing.period_us = us;
        }
    };
    let params = pneuservo_runtime::config_file::load_with(args.config.as_deref(), flags, &args.set)?.params;
    let trajectory = Trajectory::parse(&args.spec)?;
    trajectory.check_stroke(params.rig.stroke_m)?;
    let r = pneuservo_launcher::set_trajectory(
        &args.domain,
        args.iceoryx2_config.as_deref(),
        &trajectory,
        params.period,
        Duration::from_millis(args.lead_ms),
        Duration::from_secs(2),
    )
    .with_context(|| format!("cannot change the trajectory in domain `{}`", args.domain))?;
    writeln!(out, "trajectory {trajectory} (generation {}) starts at cycle {} (the set was at cycle {})", r.generation, r.start_seq, r.current_seq)?;
    Ok(())
}
