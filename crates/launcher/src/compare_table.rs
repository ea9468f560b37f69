//! `log compare`'s output: a text table with one column per run (and per segment of a run that
//! changed its trajectory), and the same figures as one JSON object.

use pneuservo_core::simulation::metrics::Metrics;
use serde_json::{json, Map, Value};

use crate::compare::{controller_name, Compared};

/// One column of the table: its cells in the order of [`ROWS`].
struct Column(Vec<String>);

const ROWS: [&str; 13] = [
    "run",
    "controller",
    "trajectory",
    "time [s]",
    "rise time [s]",
    "ss peak error [mm]",
    "ss RMS error [mm]",
    "mean |du| [V]",
    "saturated [%]",
    "steady-state window [s]",
    "cycles",
    "missed cycles",
    "lost samples",
];

fn metric_cells(m: &Metrics) -> [String; 7] {
    [
        m.rise_time_s.map_or("-".to_string(), |r| format!("{r:.3}")),
        format!("{:.3}", m.ss_peak_error_m * 1e3),
        format!("{:.3}", m.ss_rms_error_m * 1e3),
        format!("{:.4}", m.mean_abs_du_v),
        format!("{:.1}", m.saturated_fraction * 100.0),
        format!("{:.3}", m.window_s),
        m.cycles.to_string(),
    ]
}

fn columns(runs: &[Compared]) -> Vec<Column> {
    let mut out = Vec::new();
    for c in runs {
        let r = &c.report;
        let mut cells = vec![c.name.clone(), controller_name(c.controller).to_string(), c.trajectory.clone(), format!("{:.3}-{:.3}", 0.0, c.duration_s)];
        let mut m = metric_cells(&r.metrics);
        // The clock master's cycles, as `up` counts them.
        m[6] = r.cycles.to_string();
        cells.extend(m);
        cells.extend([r.missed_cycles.to_string(), r.log.lost.to_string()]);
        out.push(Column(cells));
        for s in &c.segments {
            let mut cells = vec![format!("{} #{}", c.name, s.generation), controller_name(c.controller).to_string(), s.spec.clone(), format!("{:.3}-{:.3}", s.from_s, s.to_s)];
            cells.extend(metric_cells(&s.metrics));
            cells.extend(["-".to_string(), "-".to_string()]);
            out.push(Column(cells));
        }
    }
    out
}

/// The table: a row per figure, a column per run and per segment.
pub fn to_text(runs: &[Compared]) -> String {
    let cols = columns(runs);
    let label_w = ROWS.iter().map(|r| r.len()).max().unwrap_or(0);
    let widths: Vec<usize> = cols.iter().map(|c| c.0.iter().map(|s| s.chars().count()).max().unwrap_or(0)).collect();
    let mut out = String::new();
    for (i, label) in ROWS.iter().enumerate() {
        let mut line = format!("{label:<label_w$}");
        for (c, w) in cols.iter().zip(&widths) {
            line.push_str(&format!("  {:>w$}", c.0[i], w = *w));
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    if runs.iter().any(|c| !c.segments.is_empty()) {
        out.push_str("A run's own column is measured against its first trajectory, as `up` reported it; NAME #G is the cycles of its trajectory generation G alone.\n");
    }
    for c in runs.iter().filter(|c| !c.report.log.clean) {
        out.push_str(&format!("{}: the log does not end cleanly; its readable part is measured\n", c.path.display()));
    }
    out
}

/// The metrics as `--json` prints them (docs/design.md §7), without `wall_s`, which a log does not keep.
fn metrics_json(m: &Metrics, cycles: u64) -> Map<String, Value> {
    let mut o = match serde_json::to_value(m.summary(cycles, 0.0)) {
        Ok(Value::Object(o)) => o,
        _ => Map::new(),
    };
    o.remove("wall_s");
    o.insert("window_s".into(), m.window_s.into());
    o
}

/// `{"runs": [...]}`: per run the metrics `up --json` reports (less `wall_s`), `missed_cycles`,
/// `lost`, and its `segments` (the same metrics per trajectory; empty when it had one).
pub fn to_json(runs: &[Compared]) -> Value {
    let runs: Vec<Value> = runs
        .iter()
        .map(|c| {
            let mut o = metrics_json(&c.report.metrics, c.report.cycles);
            o.insert("run".into(), c.path.display().to_string().into());
            o.insert("name".into(), c.name.clone().into());
            o.insert("controller".into(), controller_name(c.controller).into());
            o.insert("trajectory".into(), c.trajectory.clone().into());
            o.insert("missed_cycles".into(), c.report.missed_cycles.into());
            o.insert("lost".into(), c.report.log.lost.into());
            o.insert("log_clean".into(), c.report.log.clean.into());
            let segments: Vec<Value> = c
                .segments
                .iter()
                .map(|s| {
                    let mut so = metrics_json(&s.metrics, s.metrics.cycles as u64);
                    so.insert("generation".into(), s.generation.into());
                    so.insert("trajectory".into(), s.spec.clone().into());
                    so.insert("start_seq".into(), s.start_seq.into());
                    so.insert("from_s".into(), s.from_s.into());
                    so.insert("to_s".into(), s.to_s.into());
                    Value::Object(so)
                })
                .collect();
            o.insert("segments".into(), segments.into());
            Value::Object(o)
        })
        .collect();
    json!({ "runs": runs })
}
