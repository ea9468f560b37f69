//! `pneuservo up` and `pneuservo trajectory`: the process set, through `pneuservo-launcher`.

use std::io::Write;
use std::time::Duration;

use anyhow::{Context, Result};
use pneuservo_core::trajectory::Trajectory;
use pneuservo_launcher::{PlantKind, UpOptions};

use crate::cli::{LiveSetArgs, PlantArg, SetArgs, TrajectoryArgs, UpArgs};
use crate::design::{unstable_design, Verdict};
use crate::model;

pub fn run(args: &UpArgs, out: &mut dyn Write) -> Result<()> {
    let model = model::resolve(&args.model)?;
    model::warn_implausible(&model.config);
    check_design(&model, &args.process)?;
    // Checked before anything starts: a bad path would end the run with an empty log.
    if let pneuservo_viewer::ViewerMode::Save(file) = &args.viewer {
        check_writable(file).with_context(|| format!("--viewer save={}: cannot write the recording there", file.display()))?;
    }
    note_new_log_dir(&args.process.log);
    if let Some(note) = crate::design::warning(&model.params) {
        eprintln!("pneuservo up: {note}");
    }
    // The services read the resolved config (file plus flags), so they run what was asked for.
    let config_toml = model.config.to_toml_string();
    let mut opts = UpOptions::new(model.config.clone(), config_toml, model.trajectory.clone());
    opts.duration_s = Some(model.duration_s);
    set_options(&args.process, &mut opts);
    opts.viewer = args.viewer.to_string();
    opts.json = args.json;
    opts.stop = pneuservo_runtime::signals::stop_on_signals().context("cannot install the Ctrl-C handler")?;
    let report = pneuservo_launcher::up(&opts)?;
    if args.json {
        let mut object = report.to_json();
        // The gains the controller designed for the trajectory in force at the end (docs/design.md §7).
        let law = pneuservo_core::control::controller_for(&model.params, &report.trajectory.trajectory);
        object["gains"] = serde_json::to_value(crate::design::GainsJson::new(&model.params, law.gains()))?;
        writeln!(out, "{object}")?;
    } else {
        write!(out, "{}", report.to_text())?;
    }
    Ok(())
}

/// On the rig an unstable design is refused unless `--allow-unstable`; on the simulator, and
/// when allowed, it is a warning on stderr.
pub fn check_design(model: &model::Model, set: &SetArgs) -> Result<()> {
    let verdict = Verdict::of_model(model);
    if !verdict.is_unstable() {
        return Ok(());
    }
    if set.plant == PlantArg::Daq && !set.allow_unstable {
        return Err(unstable_design(verdict).context("refusing to run it on the rig (--plant daq); --allow-unstable runs it anyway"));
    }
    let why = if set.allow_unstable { " (--allow-unstable)" } else { "" };
    tracing::warn!("running a design that is {verdict}{why}");
    eprintln!("pneuservo: warning: running a design that is {verdict}{why}");
    Ok(())
}

/// Says on stderr that `--log DIR` does not exist and will be created (a typo would otherwise go
/// unnoticed until the log is looked for).
pub fn note_new_log_dir(dir: &std::path::Path) {
    if !dir.exists() {
        eprintln!("pneuservo: note: the log directory {} does not exist: creating it", dir.display());
    }
}

/// Whether `file` can be written: an existing file is opened for writing (not truncated), a new
/// one created and removed again.
pub fn check_writable(file: &std::path::Path) -> std::io::Result<()> {
    if file.is_dir() {
        return Err(std::io::Error::new(std::io::ErrorKind::IsADirectory, "it is a directory"));
    }
    if file.exists() {
        return std::fs::OpenOptions::new().write(true).open(file).map(drop);
    }
    std::fs::OpenOptions::new().write(true).create_new(true).open(file)?;
    std::fs::remove_file(file)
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
    let taken_by: Vec<&str> = r.taken_by.iter().map(|role| role.name()).collect();
    writeln!(
        out,
        "trajectory {trajectory} (generation {}) starts at cycle {} (the set was at cycle {}); taken by {}",
        r.generation,
        r.start_seq,
        r.current_seq,
        taken_by.join(", ")
    )?;
    Ok(())
}

/// `pneuservo set`: the change in force at one cycle in every process, or the refusals (an error:
/// the command exits non-zero and the set is not touched).
pub fn set_live(args: &LiveSetArgs, out: &mut dyn Write) -> Result<()> {
    let r = pneuservo_launcher::set_live(
        &args.domain,
        args.iceoryx2_config.as_deref(),
        args.config.as_deref(),
        &args.sets,
        Duration::from_millis(args.lead_ms),
        Duration::from_secs(1),
    )
    .with_context(|| format!("cannot change {} in domain `{}`", args.sets.join(" "), args.domain))?;
    let taken_by: Vec<&str> = r.taken_by.iter().map(|role| role.name()).collect();
    writeln!(
        out,
        "set {} (change {}): in force from cycle {} (the set was at cycle {}); taken by {}; answered in {} ms, in force after {} ms",
        r.summary,
        r.generation,
        r.start_seq,
        r.current_seq,
        taken_by.join(", "),
        r.answered_after.as_millis(),
        r.in_force_after.as_millis()
    )?;
    Ok(())
}