//! `pneuservo log compare`: the metrics of logged runs side by side, and of the segments between
//! the trajectory changes of each, through the same join, metrics projection and report as `up`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use pneuservo_core::config::ControllerKind;
use pneuservo_core::simulation::metrics::{self, MetricSample, Metrics};
use pneuservo_core::trajectory::Trajectory;
use pneuservo_runlog::{Log, TrajectoryRecord};

use crate::events::trajectories;
use crate::export::{run_rows, RunRows};
use crate::report::{report_of, UpReport};
use pneuservo_runtime::same_file::same_file;

/// One run, measured.
#[derive(Debug, Clone)]
pub struct Compared {
    pub path: PathBuf,
    /// The file's stem: how the table and the plot name the run.
    pub name: String,
    /// The controller kind of the run's config.
    pub controller: ControllerKind,
    /// The run's first trajectory, against which the whole run is measured (as `up` reported it).
    pub trajectory: String,
    /// The report `up` gave for this run (its `wall_s` is 0: a log does not keep it).
    pub report: UpReport,
    /// One per trajectory when the run changed its trajectory; empty when it kept its first.
    pub segments: Vec<Segment>,
    /// Every cycle as the metrics see it (the plot's traces), times from the run's start.
    pub samples: Vec<MetricSample>,
    /// Run time after its last measured cycle, s.
    pub duration_s: f64,
}

/// The cycles of one trajectory of a run, from the cycle it starts at to the next one's start.
#[derive(Debug, Clone)]
pub struct Segment {
    pub generation: u64,
    pub spec: String,
    pub start_seq: u64,
    /// Run time of its first cycle, and of the next trajectory's first (or after the run's last), s.
    pub from_s: f64,
    pub to_s: f64,
    /// Measured against its own trajectory, times from its start (a step from the position at
    /// its start).
    pub metrics: Metrics,
}

/// `lugre` or `mss`, as the config spells it.
pub fn controller_name(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Mss => "mss",
        ControllerKind::Lugre => "lugre",
    }
}

/// Reads and measures each run; a file given twice is refused.
pub fn compare_runs(paths: &[PathBuf]) -> anyhow::Result<Vec<Compared>> {
    for (i, b) in paths.iter().enumerate() {
        if let Some(a) = paths[..i].iter().find(|a| same_file(a, b)) {
            bail!("{} is given twice (the same file as {}): give each run once", b.display(), a.display());
        }
    }
    paths.iter().map(|p| compare_one(p)).collect()
}

fn compare_one(path: &Path) -> anyhow::Result<Compared> {
    let log = Log::read(path)?;
    let rr = run_rows(&log)?;
    let trajectories = trajectories(&log);
    let first = trajectories
        .first()
        .with_context(|| format!("{}: the log holds no trajectory, so the metrics have no reference shape", path.display()))?;
    let trajectory = parse(path, first)?;
    let report = report_of(&log, &rr, path, &trajectory, 0.0, false, false)?;
    let segments = if trajectories.len() > 1 { segments(path, &trajectories, &rr)? } else { Vec::new() };
    let name = path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned());
    Ok(Compared {
        path: path.to_path_buf(),
        name,
        controller: rr.params.controller.kind,
        trajectory: first.spec.clone(),
        report,
        segments,
        duration_s: rr.metric_samples.last().map_or(0.0, |s| s.t_s + rr.params.period.s),
        samples: rr.metric_samples,
    })
}

fn parse(path: &Path, t: &TrajectoryRecord) -> anyhow::Result<Trajectory> {
    Trajectory::parse(&t.spec).with_context(|| format!("{}: its trajectory {} (generation {})", path.display(), t.spec, t.generation))
}

/// Each trajectory over its own cycles (one that was replaced before it started has none and is
/// left out).
fn segments(path: &Path, trajectories: &[TrajectoryRecord], rr: &RunRows) -> anyhow::Result<Vec<Segment>> {
    let period = &rr.params.period;
    let mut out = Vec::new();
    for (i, t) in trajectories.iter().enumerate() {
        let end_seq = trajectories.get(i + 1).map_or(u64::MAX, |next| next.start_seq);
        let from_s = period.cycle_time_s(t.start_seq);
        let samples: Vec<MetricSample> = rr
            .metric_samples
            .iter()
            .zip(&rr.seqs)
            .filter(|(_, seq)| (t.start_seq..end_seq).contains(*seq))
            .map(|(s, _)| MetricSample { t_s: s.t_s - from_s, ..*s })
            .collect();
        let (Some(first), Some(last)) = (samples.first(), samples.last()) else { continue };
        let shape = parse(path, t)?.metric_shape(first.x_m);
        out.push(Segment {
            generation: t.generation,
            spec: t.spec.clone(),
            start_seq: t.start_seq,
            from_s,
            to_s: trajectories.get(i + 1).map_or(from_s + last.t_s + period.s, |next| period.cycle_time_s(next.start_seq)),
            metrics: metrics::compute(&samples, &shape, period.s),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_core::config::Config;
    use pneuservo_core::config::params::Params;
    use pneuservo_runlog::Topics;

    /// 4 s at 1 ms: step:0.1 until cycle 1000, then step:0.2; the position follows each step at
    /// once but is 1 mm off from 1.5 s to 3 s of run time.
    fn rows() -> RunRows {
        let mut config = Config::default();
        config.timing.period_us = 1000;
        let params = Params::designed(&config).expect("params");
        let seqs: Vec<u64> = (0..4000).collect();
        let metric_samples = seqs
            .iter()
            .map(|&k| {
                let t_s = params.period.cycle_time_s(k);
                let x_ref_m = if k < 1000 { 0.1 } else { 0.2 };
                let off = if (1500..3000).contains(&k) { 0.001 } else { 0.0 };
                MetricSample { t_s, x_ref_m, x_m: x_ref_m + off, u_v: 0.0, saturated: false }
            })
            .collect();
        RunRows { rows: Vec::new(), seqs, metric_samples, incomplete_cycles: 0, incomplete_lacked: Topics::NONE, statuses: Vec::new(), params }
    }

    #[test]
    fn each_segment_is_measured_over_its_own_last_second() {
        let t = |generation, start_seq, spec: &str| TrajectoryRecord { generation, start_seq, spec: spec.into() };
        let segs = segments(Path::new("run.pnlog"), &[t(1, 0, "step:0.1"), t(2, 1000, "step:0.2")], &rows()).expect("segments");
        assert_eq!(segs.len(), 2);
        assert_eq!((segs[0].from_s, segs[0].to_s, segs[1].from_s), (0.0, 1.0, 1.0));
        assert_eq!((segs[0].metrics.cycles, segs[1].metrics.cycles), (1000, 3000));
        // The second's steady state is its last second (3-4 s of run time), after the offset.
        assert_eq!(segs[1].metrics.ss_peak_error_m, 0.0);
        assert_eq!(segs[1].spec, "step:0.2");
        // A trajectory replaced before its start has no cycles and no column.
        let segs = segments(Path::new("run.pnlog"), &[t(1, 0, "step:0.1"), t(3, 2000, "step:0.2")], &rows()).expect("segments");
        assert_eq!(segs.iter().map(|s| s.generation).collect::<Vec<_>>(), vec![1, 3]);
        let segs = segments(Path::new("run.pnlog"), &[t(1, 0, "step:0.1"), t(2, 2000, "step:0.3"), t(3, 2000, "step:0.2")], &rows()).expect("segments");
        assert_eq!(segs.iter().map(|s| s.generation).collect::<Vec<_>>(), vec![1, 3]);
    }
}
