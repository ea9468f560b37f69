//! An offline run of the loop (`pneuservo sim --viewer ...`) into a [`Recorder`]: the same
//! [`ViewerCycle`]s the live bridge assembles from the topics, here from core's cycle records.

use pneuservo_core::simulation::closed_loop::Run;
use pneuservo_core::trajectory::Trajectory;

use crate::cycle::ViewerCycle;
use crate::recorder::{reference_event, Recorder};
use crate::ViewerError;

/// Records the reference (as the run's one event) and every cycle of `run`; returns the number
/// of cycles pushed. The caller opens the recorder and finishes it.
pub fn record_run(recorder: &mut Recorder, run: &Run, trajectory: &Trajectory, period_ns: u64) -> Result<u64, ViewerError> {
    recorder.event(0, 0, &reference_event(&trajectory.to_string(), 0, 1))?;
    for record in &run.records {
        recorder.push(&ViewerCycle::from_record(record, period_ns))?;
    }
    Ok(run.records.len() as u64)
}
