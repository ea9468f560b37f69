//! `pneuservo log to-rrd`: a logged run as a recording with the same entities and blueprint as
//! the live bridge makes, from the same samples through the same [`CycleAssembler`].

use std::path::Path;

use pneuservo_logger::{Log, Record};

use crate::assemble::CycleAssembler;
use crate::{Recorder, RecorderOptions, RecorderStats, ViewerError, ViewerMode};

/// Writes the run logged at `run` to the recording `rrd`; the recording id is the log's name.
pub fn log_to_rrd(run: &Path, rrd: &Path, decimation: u32) -> Result<RecorderStats, ViewerError> {
    let log = Log::read(run).map_err(|e| ViewerError::Ipc(format!("{e:#}")))?;
    let params = log.header.params().map_err(|e| ViewerError::Config { path: run.to_path_buf(), message: e.to_string() })?;
    let mut assembler = CycleAssembler::new(params.period.ns);
    let mut references = Vec::new();
    for record in &log.records {
        match record {
            Record::Measurement(m) => assembler.measurement(m),
            Record::Truth(t) => assembler.truth(t),
            Record::Friction(f) => assembler.friction(f),
            Record::Command(c) => assembler.command(c),
            Record::Trace(t) => assembler.trace(t),
            Record::Status(s) => assembler.status(s),
            Record::State(s) => assembler.state(s),
            Record::Trajectory(t) => references.push(t),
            Record::Stats(_) => {}
        }
    }
    let id = run.file_stem().map_or_else(|| "pneuservo-log".to_string(), |s| s.to_string_lossy().into_owned());
    let mut options = RecorderOptions::new(id);
    options.recording_name = Some(format!("log {}", run.display()));
    options.decimation = decimation;
    options.overwrite = true;
    let mut recorder = Recorder::open(&ViewerMode::Save(rrd.to_path_buf()), &options)?;
    for t in references {
        let t_ns = t.start_seq.saturating_mul(params.period.ns);
        recorder.event(t.start_seq, t_ns, &crate::recorder::reference_event(&t.spec, t.start_seq, t.generation))?;
    }
    for cycle in assembler.drain_all() {
        recorder.push(&cycle)?;
    }
    recorder.finish(std::time::Duration::from_secs(30))
}
