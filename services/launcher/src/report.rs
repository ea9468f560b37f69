//! The report of a run, from its log: the metrics of DESIGN §5, the command latency, where the
//! missed cycles came from, the logger's counts and the restarts.

use std::path::{Path, PathBuf};

use pneuservo_core::metrics::{self, Metrics};
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::samples::NO_LATENCY;
use pneuservo_interfaces::topics::{IO_STATUS, MEASUREMENT};
use pneuservo_log::{Log, LogEnd};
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
        let mut before = 0;
        for s in statuses {
            if s.missed_cycles > before {
                if s.wake_late_ns > period_ns / 2 {
                    m.late_wakeup += s.missed_cycles - before;
                } else {
                    m.late_stage += s.missed_cycles - before;
                }
            }
            before = s.missed_cycles;
        }
        m
    }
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
}

impl UpReport {
    /// The one object of DESIGN §7.
    pub fn to_json(&self) -> serde_json::Value {
        let mut object = serde_json::to_value(self.metrics.summary(self.cycles, self.wall_s)).unwrap_or_default();
        if let Some(map) = object.as_object_mut() {
            map.insert("missed_cycles".into(), self.missed_cycles.into());
            map.insert("missed_cycles_from".into(), serde_json::to_value(self.missed_from).unwrap_or_default());
            map.insert("latency_us".into(), serde_json::to_value(self.latency_us).unwrap_or_default());
            map.insert("log".into(), serde_json::to_value(&self.log).unwrap_or_default());
            map.insert("restarts".into(), serde_json::to_value(&self.restarts).unwrap_or_default());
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
             rise time {rise}, steady-state peak error {:.3} mm, RMS {:.3} mm, mean |du| {:.4} V, saturated {:.1} %\n\
             missed cycles {} ({} after a late wake-up of the clock master: the machine's timer; {} with the clock on time: a late stage), latency measurement -> command: p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us\n\
             log {}: {} records, {} lost{}\n{}",
            self.cycles,
            self.wall_s,
            self.cycles as f64 / self.wall_s.max(1e-9),
            if self.lockstep { ", lockstep" } else { ", real time" },
            if self.interrupted { ", interrupted" } else { "" },
            m.ss_peak_error_m * 1e3,
            m.ss_rms_error_m * 1e3,
            m.mean_abs_du_v,
            m.saturated_fraction * 100.0,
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
        )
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
    Ok(report_of(&log, &rr, log_path, trajectory, wall_s, interrupted, lockstep))
}

/// The report of the run in `log` (read from `log_path`, its rows `rr`), measured against `trajectory`.
pub(crate) fn report_of(log: &Log, rr: &RunRows, log_path: &Path, trajectory: &Trajectory, wall_s: f64, interrupted: bool, lockstep: bool) -> UpReport {
    let shape = trajectory.metric_shape(rr.params.plant.initial.x_m);
    let metrics = metrics::compute(&rr.metric_samples, &shape, rr.params.period.s);
    let mut latencies: Vec<u64> = rr.statuses.iter().map(|s| s.command_latency_ns).filter(|l| *l != NO_LATENCY).collect();
    latencies.sort_unstable();
    let us = |ns: u64| ns as f64 / 1e3;
    let latency_us = LatencyUs {
        p50: us(percentile(&latencies, 0.5)),
        p99: us(percentile(&latencies, 0.99)),
        p999: us(percentile(&latencies, 0.999)),
        max: us(latencies.last().copied().unwrap_or(0)),
    };
    let missed_cycles = rr.statuses.last().map_or(0, |s| s.missed_cycles);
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
    UpReport {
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
    }
}

#[cfg(test)]
mod tests {
    use super::MissedFrom;
    use pneuservo_interfaces::IoStatus;

    #[test]
    fn missed_cycles_are_put_down_to_the_timer_or_a_stage() {
        let status = |missed_cycles, wake_late_ns| IoStatus { missed_cycles, wake_late_ns, ..IoStatus::default() };
        let statuses = [status(0, 5_000), status(1, 900_000), status(1, 3_000), status(3, 10_000), status(3, 0)];
        assert_eq!(MissedFrom::of(&statuses, 1_000_000), MissedFrom { late_wakeup: 1, late_stage: 2 });
    }
}
