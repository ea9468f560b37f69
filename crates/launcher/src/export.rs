//! `pneuservo log export`: a logged run → the CSV of `pneuservo sim --csv` (core::trace).

use std::path::Path;

use anyhow::Context;
use pneuservo_core::simulation::metrics::MetricSample;
use pneuservo_core::config::params::Params;
use pneuservo_core::simulation::trace::TraceRow;
use pneuservo_interfaces::IoStatus;
use pneuservo_runlog::{Log, LogEnd, Record, Topics};
use pneuservo_runtime::same_file::refuse_output_over_input;

/// The rows of a run, one per cycle that has a state estimate, a command and a controller trace.
#[derive(Debug, Clone)]
pub struct RunRows {
    pub rows: Vec<TraceRow>,
    /// The cycle (`seq`) of each row.
    pub seqs: Vec<u64>,
    pub metric_samples: Vec<MetricSample>,
    /// Cycles seen on some topic but left out because a chain sample was missing.
    pub incomplete_cycles: u64,
    /// The chain topics the incomplete cycles lacked.
    pub incomplete_lacked: Topics,
    /// The clock master's reports, in seq order.
    pub statuses: Vec<IoStatus>,
    pub params: Params,
}

/// The validated parameters stored in a log's header.
pub fn params_of(log: &Log) -> anyhow::Result<Params> {
    Ok(log.header.params()?)
}

/// The rows and metric samples of the log's joined cycles.
pub fn run_rows(log: &Log) -> anyhow::Result<RunRows> {
    let params = params_of(log)?;
    let cycles = log.cycles();
    let mut rows = Vec::with_capacity(cycles.len());
    let mut seqs = Vec::with_capacity(cycles.len());
    let mut metric_samples = Vec::with_capacity(cycles.len());
    let (mut incomplete_cycles, mut incomplete_lacked) = (0, Topics::NONE);
    for cycle in cycles {
        match (cycle.trace_row(&params.period), cycle.metric_sample(&params.period)) {
            (Ok(row), Ok(sample)) => {
                rows.push(row);
                seqs.push(cycle.seq);
                metric_samples.push(sample);
            }
            (Err(lacked), _) | (_, Err(lacked)) => {
                incomplete_cycles += 1;
                incomplete_lacked = incomplete_lacked | lacked;
            }
        }
    }
    let mut statuses: Vec<IoStatus> = log.records.iter().filter_map(|r| if let Record::Status(s) = r { Some(*s) } else { None }).collect();
    statuses.sort_by_key(|s| s.header.seq);
    Ok(RunRows { rows, seqs, metric_samples, incomplete_cycles, incomplete_lacked, statuses, params })
}

/// The CSV text of rows, exactly as `pneuservo sim --csv` writes it (docs/design.md §6 byte-identity).
pub fn trace_csv(rows: &[TraceRow]) -> String {
    pneuservo_core::simulation::trace::to_csv(rows)
}

/// What `log export` did.
#[derive(Debug, Clone)]
pub struct ExportReport {
    pub rows: usize,
    pub incomplete_cycles: u64,
    pub incomplete_lacked: Topics,
    pub lost: u64,
    pub end: LogEnd,
    /// The live parameter changes of the run (`pneuservo set`), one line each.
    pub changes: Vec<String>,
}

impl ExportReport {
    /// What exporting `rr`, the rows of `log`, reports.
    pub fn of(log: &Log, rr: &RunRows) -> ExportReport {
        let changes = crate::events::events(log, &rr.params.period)
            .into_iter()
            .filter_map(|e| match e {
                crate::events::Event::Change { generation, start_seq, start_s, set, .. } => Some(format!("change {generation} from cycle {start_seq} ({start_s:.3} s): {set}")),
                crate::events::Event::Trajectory { .. } => None,
            })
            .collect();
        ExportReport { rows: rr.rows.len(), incomplete_cycles: rr.incomplete_cycles, incomplete_lacked: rr.incomplete_lacked, lost: log.lost(), end: log.end.clone(), changes }
    }
}

impl std::fmt::Display for ExportReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} rows", self.rows)?;
        if self.incomplete_cycles > 0 {
            write!(f, ", {} incomplete cycles left out (lacking {})", self.incomplete_cycles, self.incomplete_lacked)?;
        }
        if self.lost > 0 {
            write!(f, ", {} samples lost while logging", self.lost)?;
        }
        for change in &self.changes {
            write!(f, "; {change}")?;
        }
        match &self.end {
            LogEnd::Clean => Ok(()),
            end => write!(f, "; {end}"),
        }
    }
}

/// Reads the log `run` and writes the CSV of docs/design.md §7 to `csv`. A truncated last record is
/// tolerated and reported in the returned report.
pub fn log_export(run: &Path, csv: &Path) -> anyhow::Result<ExportReport> {
    refuse_output_over_input(csv, &[run], "CSV file")?;
    let log = Log::read(run)?;
    let rr = run_rows(&log)?;
    std::fs::write(csv, trace_csv(&rr.rows)).with_context(|| format!("cannot write {}", csv.display()))?;
    Ok(ExportReport::of(&log, &rr))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_interfaces::{ControllerTrace, CycleHeader, EstimatorState, ValveCommand};
    use pneuservo_runlog::LogHeader;

    #[test]
    fn a_cycle_without_its_command_is_left_out_and_named() {
        let h = |seq| CycleHeader::new(seq, 1_160_000);
        let records = vec![
            Record::State(EstimatorState { header: h(0), ..Default::default() }),
            Record::Command(ValveCommand { header: h(0), ..Default::default() }),
            Record::Trace(ControllerTrace { header: h(0), ..Default::default() }),
            Record::State(EstimatorState { header: h(1), ..Default::default() }),
            Record::Trace(ControllerTrace { header: h(1), ..Default::default() }),
        ];
        let header = LogHeader { format_version: pneuservo_runlog::FORMAT_VERSION, created_unix_ms: 0, domain: "t".into(), config_toml: String::new(), writer: "t".into(), design: None };
        let rr = run_rows(&Log { header, records, end: LogEnd::Clean }).expect("rows");
        assert_eq!((rr.rows.len(), rr.incomplete_cycles), (1, 1));
        assert_eq!(rr.incomplete_lacked.to_string(), "controller/command");
    }
}
