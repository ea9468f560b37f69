//! `pneuservo rig check`: the DAQ bridge's board, opened from `[daq]`, checked with the valves safe.

use std::io::Write;

use anyhow::{bail, Context, Result};

use crate::cli::RigCheckArgs;
use crate::model;

pub fn check(args: &RigCheckArgs, out: &mut dyn Write) -> Result<()> {
    let params = model::load(args.config.as_deref(), &args.set)?.params;
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        bail!("invalid --seconds {}: must be > 0", args.seconds);
    }
    // Ctrl-C during a pulse stops it with the valves safe instead of leaving them at the pulse.
    let stop = pneuservo_runtime::signals::stop_on_signals()?;
    let mut board = pneuservo_daq::open_board(&params.daq)?;
    let report = pneuservo_daq::rig_check::rig_check(&mut board, &params, args.seconds, args.move_valves, &stop).context("rig check")?;
    if args.json {
        writeln!(out, "{}", serde_json::to_string(&report)?)?;
    } else {
        write!(out, "{}", report.to_text())?;
    }
    for w in &report.warnings {
        tracing::warn!("{w}");
    }
    if !report.wiring_ok {
        bail!("rig check: the wiring is flagged (see above)");
    }
    Ok(())
}
