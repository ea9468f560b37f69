//! `pneuservo log to-rrd`: a logged run as a recording with the same entities and blueprint as
//! the live bridge makes: the log's joined cycles ([`Log::cycles`]) through the same projection.

use std::path::Path;

use pneuservo_runlog::{Log, Record};

use crate::{Recorder, RecorderOptions, RecorderStats, ViewerCycle, ViewerError, ViewerMode};

/// Writes the run logged at `run` to the recording `rrd`; the recording id is the log's name.
pub fn log_to_rrd(run: &Path, rrd: &Path, decimation: u32) -> Result<RecorderStats, ViewerError> {
    let log = Log::read(run).map_err(|e| ViewerError::Ipc(format!("{e:#}")))?;
    let params = log.header.params().map_err(|e| ViewerError::Config { path: run.to_path_buf(), message: e.to_string() })?;
    let references = log.records.iter().filter_map(|r| if let Record::Trajectory(t) = r { Some(t) } else { None });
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
    for c in log.records.iter().filter_map(|r| if let Record::Change(c) = r { Some(c) } else { None }) {
        let t_ns = c.start_seq.saturating_mul(params.period.ns);
        recorder.event(c.start_seq, t_ns, &crate::recorder::change_event(&c.text, c.start_seq, c.generation))?;
    }
    for cycle in log.cycles() {
        recorder.push(&ViewerCycle::from_joined(&cycle, params.period.ns))?;
    }
    recorder.finish(std::time::Duration::from_secs(30))
}
