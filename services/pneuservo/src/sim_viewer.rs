//! `pneuservo sim --viewer ...`: the simulated run into a Rerun viewer or an .rrd file, through
//! the viewer bridge's recorder, so it has the entities, styling and blueprint of a live run.

use std::time::Duration;

use anyhow::{Context, Result};
use pneuservo_core::simulation::closed_loop::Run;
use pneuservo_viewer::{new_recording_id, record_run, Destination, Recorder, RecorderOptions, RecorderStats, ViewerMode};

use crate::model::Model;

/// Where `sim` shows its run: `--viewer` and `--viewer-window`.
#[derive(Debug, Clone, Copy)]
pub struct SimViewer<'a> {
    pub mode: &'a ViewerMode,
    /// Seconds of the run the views show; `None`: the config's window live, the whole run in a file.
    pub window_s: Option<f64>,
}

/// Records every cycle of `run` to `viewer` and finishes the recording (the viewer has it all,
/// or the file is complete); `None` for `off`.
pub fn show(run: &Run, model: &Model, viewer: SimViewer<'_>) -> Result<Option<(Destination, RecorderStats)>> {
    if *viewer.mode == ViewerMode::Off {
        return Ok(None);
    }
    let mut options = RecorderOptions::new(new_recording_id());
    options.recording_name = Some(format!("sim {}", model.trajectory));
    options.set_window(viewer.window_s, model.params.viewer_window_s);
    let context = || format!("--viewer {}", viewer.mode);
    let mut recorder = Recorder::open(viewer.mode, &options).with_context(context)?;
    let destination = recorder.destination().clone();
    record_run(&mut recorder, run, &model.trajectory, model.params.period.ns).with_context(context)?;
    let stats = recorder.finish(Duration::from_secs(10)).with_context(context)?;
    Ok(Some((destination, stats)))
}

/// `--viewer-window SECONDS`: finite and ≥ 0.
pub fn parse_window(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(w) if w.is_finite() && w >= 0.0 => Ok(w),
        _ => Err(format!("{text:?} is not a window: expected seconds ≥ 0 (0: the whole run)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_is_finite_and_not_negative() {
        assert_eq!(parse_window("4"), Ok(4.0));
        assert_eq!(parse_window("0"), Ok(0.0));
        for bad in ["-1", "inf", "NaN", "x", ""] {
            let message = parse_window(bad).err().unwrap_or_default();
            assert!(message.contains("seconds ≥ 0"), "{bad}: {message}");
        }
    }
}
