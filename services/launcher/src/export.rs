//! `pneuservo log export`: a logged run → the CSV of `pneuservo sim --csv` (core::trace).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use pneuservo_core::metrics::MetricSample;
use pneuservo_core::params::Params;
use pneuservo_core::trace::TraceRow;
use pneuservo_interfaces::{ControllerTrace, EstimatorState, IoStatus, PlantTruth, ValveCommand};
use pneuservo_logger::{Log, LogEnd, Record};

/// The rows of a run, one per cycle that has a state estimate, a command and a controller trace.
#[derive(Debug, Clone)]
pub struct RunRows {
    pub rows: Vec<TraceRow>,
    pub metric_samples: Vec<MetricSample>,
    /// Cycles seen on some topic but left out because a chain sample was missing.
    pub incomplete_cycles: u64,
    pub statuses: Vec<IoStatus>,
    pub params: Params,
}

#[derive(Default)]
struct Cycle {
    state: Option<EstimatorState>,
    command: Option<ValveCommand>,
    trace: Option<ControllerTrace>,
    truth: Option<PlantTruth>,
}

/// The validated parameters stored in a log's header.
pub fn params_of(log: &Log) -> anyhow::Result<Params> {
    Ok(log.header.params()?)
}

/// Joins the samples of each cycle by seq.
pub fn run_rows(log: &Log) -> anyhow::Result<RunRows> {
    let params = params_of(log)?;
    let mut cycles: BTreeMap<u64, Cycle> = BTreeMap::new();
    let mut statuses = Vec::new();
    for r in &log.records {
        match r {
            Record::State(s) => cycles.entry(s.header.seq).or_default().state = Some(*s),
            Record::Command(c) => cycles.entry(c.header.seq).or_default().command = Some(*c),
            Record::Trace(t) => cycles.entry(t.header.seq).or_default().trace = Some(*t),
            Record::Truth(t) => cycles.entry(t.header.seq).or_default().truth = Some(*t),
            Record::Status(s) => statuses.push(*s),
            _ => {}
        }
    }
    let mut rows = Vec::with_capacity(cycles.len());
    let mut metric_samples = Vec::with_capacity(cycles.len());
    let mut incomplete_cycles = 0;
    for (seq, c) in &cycles {
        let (Some(s), Some(cmd), Some(tr)) = (c.state, c.command, c.trace) else {
            incomplete_cycles += 1;
            continue;
        };
        let t_s = params.period.cycle_time_s(*seq);
        let (x_true, v_true, f_true) = c.truth.map_or((f64::NAN, f64::NAN, f64::NAN), |t| (t.x_m, t.v_m_s, t.friction_n));
        rows.push(TraceRow {
            t_s,
            x_ref_m: tr.x1d_m,
            x_m: s.x1_m,
            v_m_s: s.x2_m_s,
            p1_pa: s.p1_pa,
            p2_pa: s.p2_pa,
            u_v: cmd.u_v,
            u1_v: cmd.u1_v,
            u2_v: cmd.u2_v,
            u_unsat_v: tr.u_unsat_v,
            friction_hat_n: tr.friction_hat_n,
            s1_m: tr.s1_m,
            s2_m_s: tr.s2_m_s,
            s3_n: tr.s3_n,
            x_true_m: x_true,
            v_true_m_s: v_true,
            friction_true_n: f_true,
        });
        metric_samples.push(MetricSample {
            t_s,
            x_ref_m: tr.x1d_m,
            // As the offline simulation: the true position where a simulator ran.
            x_m: c.truth.map_or(s.x1_m, |t| t.x_m),
            u_v: cmd.u_v,
            saturated: cmd.saturated(),
        });
    }
    statuses.sort_by_key(|s| s.header.seq);
    Ok(RunRows { rows, metric_samples, incomplete_cycles, statuses, params })
}

/// The CSV text of rows, exactly as `pneuservo sim --csv` writes it (DESIGN §6 byte-identity).
pub fn trace_csv(rows: &[TraceRow]) -> String {
    pneuservo_core::trace::to_csv(rows)
}

/// What `log export` did.
#[derive(Debug, Clone)]
pub struct ExportReport {
    pub rows: usize,
    pub incomplete_cycles: u64,
    pub lost: u64,
    pub end: LogEnd,
}

impl std::fmt::Display for ExportReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} rows", self.rows)?;
        if self.incomplete_cycles > 0 {
            write!(f, ", {} incomplete cycles left out", self.incomplete_cycles)?;
        }
        if self.lost > 0 {
            write!(f, ", {} samples lost while logging", self.lost)?;
        }
        match &self.end {
            LogEnd::Clean => Ok(()),
            LogEnd::Truncated { offset, bytes } => write!(f, "; the log ends in a truncated record ({bytes} bytes at offset {offset} ignored)"),
            LogEnd::Corrupt { offset, why } => write!(f, "; the log is damaged at offset {offset} ({why}): the rest was ignored"),
        }
    }
}

/// Reads the log `run` and writes the CSV of DESIGN §7 to `csv`. A truncated last record is
/// tolerated and reported in the returned report.
pub fn log_export(run: &Path, csv: &Path) -> anyhow::Result<ExportReport> {
    let log = Log::read(run)?;
    let rr = run_rows(&log)?;
    std::fs::write(csv, trace_csv(&rr.rows)).with_context(|| format!("cannot write {}", csv.display()))?;
    Ok(ExportReport { rows: rr.rows.len(), incomplete_cycles: rr.incomplete_cycles, lost: log.lost(), end: log.end.clone() })
}
