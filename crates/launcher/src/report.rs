//! The report of a run, from its log: the metrics of docs/design.md §5, the command latency, where the
//! missed cycles came from, the logger's counts and the restarts.

use std::path::{Path, PathBuf};

use pneuservo_core::simulation::metrics::{self, Metrics};
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::samples::NO_LATENCY;
use pneuservo_interfaces::topics::{IO_STATUS, MEASUREMENT};
use pneuservo_runlog::{Log, LogEnd, Record, TrajectoryRecord};
use serde::Serialize;

use crate::export::{run_rows, RunRows};
use crate::supervisor::Restart;

#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct LatencyUs {
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

/// Missed cycles by cause.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct MissedFrom {
    /// The clock master woke more than half a period late: the machine's timer.
    pub late_wakeup: u64,
    /// The clock master woke on time and the command still came late: a stage.
    pub late_stage: u64,
}

impl MissedFrom {
    /// Attributes each missed cycle of `statuses` (cumulative `missed_cycles`) by its wake-up.
    pub fn of(statuses: &[pneuservo_interfaces::IoStatus], period_ns: u64) -> MissedFrom {
        let mut m = MissedFrom::default();
        for (s, missed) in newly_missed(statuses) {
            if s.wake_late_ns > period_ns / 2 {
                m.late_wakeup += missed;
            } else {
                m.late_stage += missed;
            }
        }
        m
    }
}

/// Each status with the cycles missed since the one before: the clock master's count is
/// cumulative, and starts from 0 again in a clock master started again mid-run (its first
/// cycle is flagged `RESUMED`; a count that drops says so too, should that status be lost).
fn newly_missed(statuses: &[pneuservo_interfaces::IoStatus]) -> impl Iterator<Item = (&pneuservo_interfaces::IoStatus, u64)> {
    let mut before = 0;
    statuses.iter().map(move |s| {
        if s.flags.contains(pneuservo_interfaces::samples::CycleFlags::RESUMED) || s.missed_cycles < before {
            before = 0;
        }
        let missed = s.missed_cycles - before;
        before = s.missed_cycles;
        (s, missed)
    })
}

/// The missed cycles of the run, summed over a clock master started again mid-run.
fn missed_over_restarts(statuses: &[pneuservo_interfaces::IoStatus]) -> u64 {
    newly_missed(statuses).map(|(_, missed)| missed).sum()
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LogCounts {
    pub records: u64,
    pub lost: u64,
    pub path: String,
    /// Whether the log ended cleanly.
    pub clean: bool,
}

/// What a run of the set did.
#[derive(Debug, Clone)]
pub struct UpReport {
    pub metrics: Metrics,
    pub cycles: u64,
    pub wall_s: f64,
    pub missed_cycles: u64,
    /// Where the missed cycles came from: after a late wake-up of the clock master (the OS
    /// timer: more than half a period late) or with the clock on time (a late stage).
    pub missed_from: MissedFrom,
    pub latency_us: LatencyUs,
    pub log: LogCounts,
    pub log_path: PathBuf,
    /// Stopped by Ctrl-C/SIGTERM before the duration was over.
    pub interrupted: bool,
    pub lockstep: bool,
    /// Stages started again after they died (`--restart on-failure`).
    pub restarts: Vec<Restart>,
    /// The trajectory the metrics are against: the one in force at the end of the run.
    pub trajectory: InForce,
    /// Services that did not stop cleanly without spoiling the run (a viewer bridge killed
    /// after its grace), with what happened.
    pub unclean: Vec<String>,
}

/// The trajectory in force at the end of a run, and from when.
#[derive(Debug, Clone, PartialEq)]
pub struct InForce {
    pub trajectory: Trajectory,
    pub generation: u64,
    pub start_seq: u64,
    pub start_s: f64,
}

impl InForce {
    /// Whether a trajectory change replaced the launch trajectory.
    pub fn changed(&self) -> bool {
        self.generation > 1 || self.start_seq > 0
    }
}

/// The trajectory in force at cycle `last_seq`, by the stages' rule (a newer generation replaces
/// what starts at or after its start), from the log's trajectory records; `launch` if there are
/// none.
pub fn in_force(records: &[TrajectoryRecord], last_seq: u64, launch: &Trajectory, period_s: f64) -> anyhow::Result<InForce> {
    let mut by_generation: Vec<&TrajectoryRecord> = records.iter().collect();
    by_generation.sort_by_key(|r| r.generation);
    let mut schedule: Vec<&TrajectoryRecord> = Vec::new();
    for r in by_generation {
        if schedule.iter().any(|a| a.generation >= r.generation) {
            continue;
        }
        schedule.retain(|a| a.start_seq < r.start_seq);
        schedule.push(r);
    }
    let Some(r) = schedule.iter().rev().find(|a| a.start_seq <= last_seq) else {
        return Ok(InForce { trajectory: launch.clone(), generation: 1, start_seq: 0, start_s: 0.0 });
    };
    let trajectory = Trajectory::parse(&r.spec).map_err(|e| anyhow::anyhow!("the log's trajectory of generation {} (`{}`): {e}", r.generation, r.spec))?;
    Ok(InForce { trajectory, generation: r.generation, start_seq: r.start_seq, start_s: r.start_seq as f64 * period_s })
}

impl UpReport {
    /// The one object of docs/design.md §7.
    pub fn to_json(&self) -> serde_json::Value {
        let mut object = serde_json::to_value(self.metrics.summary(self.cycles, self.wall_s)).unwrap_or_default();
        if let Some(map) = object.as_object_mut() {
            map.insert("missed_cycles".into(), self.missed_cycles.into());
            map.insert("missed_cycles_from".into(), serde_json::to_value(self.missed_from).unwrap_or_default());
            map.insert("latency_us".into(), serde_json::to_value(self.latency_us).unwrap_or_default());
            map.insert("log".into(), serde_json::to_value(&self.log).unwrap_or_default());
            map.insert("restarts".into(), serde_json::to_value(&self.restarts).unwrap_or_default());
            map.insert("unclean".into(), serde_json::to_value(&self.unclean).unwrap_or_default());
            let t = &self.trajectory;
            map.insert(
                "trajectory".into(),
                serde_json::json!({ "spec": t.trajectory.to_string(), "generation": t.generation, "start_seq": t.start_seq, "start_s": t.start_s }),
            );
        }
        object
    }

    /// The report as text for a terminal.
    pub fn to_text(&self) -> String {
        let m = &self.metrics;
        let rise = m.rise_time_s.map_or("-".to_string(), |r| format!("{r:.3} s"));
        let l = &self.latency_us;
        format!(
            "run: {} cycles in {:.3} s ({:.0} cycles/s){}{}\n\
             {}rise time {rise}, steady-state peak error {:.3} mm, RMS {:.3} mm, mean |du| {:.4} V, saturated {:.1} %\n{}\
             missed cycles {} ({} after a late wake-up of the clock master: the machine's timer; {} with the clock on time: a late stage), latency measurement -> command: p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us\n\
             log {}: {} records, {} lost{}\n{}",
            self.cycles,
            self.wall_s,
            self.cycles as f64 / self.wall_s.max(1e-9),
            if self.lockstep { ", lockstep" } else { ", real time" },
            if self.interrupted { ", interrupted" } else { "" },
            if self.trajectory.changed() {
                let t = &self.trajectory;
                format!("against the trajectory in force at the end: {} (generation {}, from cycle {}, t = {:.3} s)\n", t.trajectory, t.generation, t.start_seq, t.start_s)
            } else {
                String::new()
            },
            m.ss_peak_error_m * 1e3,
            m.ss_rms_error_m * 1e3,
            m.mean_abs_du_v,
            m.saturated_fraction * 100.0,
            m.short_run.map_or(String::new(), |short| format!("warning: not a steady state: {short}\n")),
            self.missed_cycles,
            self.missed_from.late_wakeup,
            self.missed_from.late_stage,
            l.p50,
            l.p99,
            l.p999,
            l.max,
            self.log.path,
            self.log.records,
            self.log.lost,
            if self.log.clean { "" } else { " (the log does not end cleanly)" },
            self.restarts.iter().map(|r| format!("restarted {} at {:.3} s: it {}\n", r.service, r.at_s, r.how)).collect::<String>(),
        ) + &self.unclean.iter().map(|u| format!("unclean stop: {u}\n")).collect::<String>()
    }
}

/// Nearest-rank percentile of sorted values.
fn percentile(sorted: &[u64], q: f64) -> u64 {
    if sorted.is_empty() {
        return 0;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

/// The report of a finished run, from its log.
pub fn report(log_path: &Path, trajectory: &Trajectory, wall_s: f64, interrupted: bool, lockstep: bool) -> anyhow::Result<UpReport> {
    let log = Log::read(log_path)?;
    let rr = run_rows(&log)?;
    report_of(&log, &rr, log_path, trajectory, wall_s, interrupted, lockstep)
}

/// The report of the run in `log` (read from `log_path`, its rows `rr`), measured against the
/// trajectory in force at its end (`trajectory` if no change replaced it).
pub(crate) fn report_of(log: &Log, rr: &RunRows, log_path: &Path, trajectory: &Trajectory, wall_s: f64, interrupted: bool, lockstep: bool) -> anyhow::Result<UpReport> {
    let ts = rr.params.period.s;
    let records: Vec<TrajectoryRecord> = log.records.iter().filter_map(|r| if let Record::Trajectory(t) = r { Some(t.clone()) } else { None }).collect();
    let last_seq = rr.metric_samples.last().map_or(0, |s| (s.t_s / ts).round() as u64);
    let force = in_force(&records, last_seq, trajectory, ts)?;
    // A trajectory that replaced another starts from where the piston was then.
    let from_m = match rr.metric_samples.iter().find(|s| s.t_s >= force.start_s - 0.5 * ts) {
        Some(s) if force.start_seq > 0 => s.x_m,
        _ => rr.params.plant.initial.x_m,
    };
    let shape = force.trajectory.metric_shape(from_m).starting_at(force.start_s);
    let metrics = metrics::compute(&rr.metric_samples, &shape, ts).require_length(force.start_s, force.trajectory.default_duration_s(), ts);
    let mut latencies: Vec<u64> = rr.statuses.iter().map(|s| s.command_latency_ns).filter(|l| *l != NO_LATENCY).collect();
    latencies.sort_unstable();
    let us = |ns: u64| ns as f64 / 1e3;
    let latency_us = LatencyUs {
        p50: us(percentile(&latencies, 0.5)),
        p99: us(percentile(&latencies, 0.99)),
        p999: us(percentile(&latencies, 0.999)),
        max: us(latencies.last().copied().unwrap_or(0)),
    };
    let missed_cycles = missed_over_restarts(&rr.statuses);
    // Lost: seq gaps on any topic, plus clock-master cycles whose status or measurement never
    // reached the log.
    let counts = log.topic_counts();
    let cycles = rr.statuses.len().max(rr.rows.len()) as u64;
    let mut lost = log.lost();
    for c in counts.iter().filter(|c| c.topic == MEASUREMENT.short_name() || c.topic == IO_STATUS.short_name()) {
        lost += c.first_seq + cycles.saturating_sub(c.last_seq + 1).min(cycles);
    }
    if let Some(stats) = log.logger_stats() {
        lost = lost.max(stats.topics.iter().map(|t| t.lost).sum());
    }
    Ok(UpReport {
        metrics,
        // The clock master's cycles (one io/status each); rows may be fewer in real time when
        // the controller skipped stale cycles.
        cycles: if rr.statuses.is_empty() { rr.rows.len() as u64 } else { rr.statuses.len() as u64 },
        wall_s,
        missed_cycles,
        missed_from: MissedFrom::of(&rr.statuses, rr.params.period.ns),
        latency_us,
        log: LogCounts { records: log.records.len() as u64, lost, path: log_path.display().to_string(), clean: log.end == LogEnd::Clean },
        log_path: log_path.to_path_buf(),
        interrupted,
        lockstep,
        restarts: Vec::new(),
        trajectory: force,
        unclean: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::{in_force, missed_over_restarts, MissedFrom};
    use pneuservo_core::trajectory::Trajectory;
    use pneuservo_interfaces::IoStatus;
    use pneuservo_runlog::TrajectoryRecord;

    #[test]
    fn the_trajectory_in_force_is_the_newest_generation_that_started() {
        let launch = Trajectory::parse("step:0.1").expect("spec");
        let r = |generation, start_seq, spec: &str| TrajectoryRecord { generation, start_seq, spec: spec.into() };
        let records = [r(1, 0, "step:0.1"), r(3, 9000, "step:0.3"), r(2, 5000, "step:0.2"), r(1, 0, "step:0.1")];
        let at = |seq| in_force(&records, seq, &launch, 0.001).expect("in force");
        assert_eq!((at(4999).generation, at(4999).trajectory.to_string()), (1, launch.to_string()));
        let second = at(8999);
        assert_eq!((second.generation, second.start_seq, second.trajectory.to_string()), (2, 5000, "step:0.2".to_string()));
        assert!((second.start_s - 5.0).abs() < 1e-12 && second.changed());
        assert_eq!(at(20_000).generation, 3);
        // A newer generation that starts earlier replaces the one that had not started.
        let replaced = [r(1, 0, "step:0.1"), r(2, 9000, "step:0.2"), r(3, 6000, "step:0.3")];
        assert_eq!(in_force(&replaced, 20_000, &launch, 0.001).expect("in force").generation, 3);
        assert!(!in_force(&[], 100, &launch, 0.001).expect("launch").changed());
    }

    #[test]
    fn the_missed_cycles_of_a_restarted_clock_master_add_to_those_before() {
        use pneuservo_interfaces::samples::CycleFlags;
        let status = |missed_cycles, flags| IoStatus { missed_cycles, flags, ..IoStatus::default() };
        let none = CycleFlags::empty();
        let statuses = [status(0, none), status(3, none), status(5, none), status(0, CycleFlags::RESUMED), status(2, none), status(2, none)];
        assert_eq!(missed_over_restarts(&statuses), 7);
        assert_eq!(missed_over_restarts(&statuses[..3]), 5);
    }

    #[test]
    fn missed_cycles_are_put_down_to_the_timer_or_a_stage() {
        let status = |missed_cycles, wake_late_ns| IoStatus { missed_cycles, wake_late_ns, ..IoStatus::default() };
        let statuses = [status(0, 5_000), status(1, 900_000), status(1, 3_000), status(3, 10_000), status(3, 0)];
        assert_eq!(MissedFrom::of(&statuses, 1_000_000), MissedFrom { late_wakeup: 1, late_stage: 2 });
    }
}
