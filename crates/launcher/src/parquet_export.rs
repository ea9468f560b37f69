//! `pneuservo log export --parquet`: a logged run → an Arrow/Parquet file. The columns are the
//! CSV's (`core::trace::COLUMNS`, Float64, the same bits as the CSV's text) after a `seq` column
//! (UInt64, the cycle); the run's resolved config, the log's events and the run's facts are file
//! key-value metadata. zstd-compressed, in row groups of [`BATCH_ROWS`] rows.

use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use arrow_array::{ArrayRef, Float64Array, RecordBatch, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use pneuservo_core::simulation::trace::COLUMNS;
use pneuservo_runlog::Log;

use crate::events::events;
use crate::export::{run_rows, ExportReport, RunRows};
use pneuservo_runtime::same_file::refuse_output_over_input;

/// The integer column before the CSV's: the cycle index of the row.
pub const SEQ_COLUMN: &str = "seq";
/// The run's config resolved: every key, as the services ran with it (TOML).
pub const META_CONFIG: &str = "pneuservo.config";
/// The config text as the log header holds it (what the user gave; empty: the defaults).
pub const META_CONFIG_LOGGED: &str = "pneuservo.config_logged";
/// The log's events, a JSON array (`{"kind": "trajectory", "generation", "start_seq", "start_s", "spec"}`).
pub const META_EVENTS: &str = "pneuservo.events";
/// The run: domain, writer, start time, period, rows, left-out cycles, lost samples, how the log ends (JSON).
pub const META_RUN: &str = "pneuservo.run";
/// Rows per record batch and row group.
pub const BATCH_ROWS: usize = 65_536;

/// Reads the log `run` and writes it to `parquet`. A truncated last record is tolerated and
/// reported, as by the CSV export; `parquet` may not be the log itself.
pub fn log_export_parquet(run: &Path, parquet: &Path) -> anyhow::Result<ExportReport> {
    refuse_output_over_input(parquet, &[run], "Parquet file")?;
    let log = Log::read(run)?;
    let rr = run_rows(&log)?;
    write_parquet(&log, &rr, parquet)?;
    Ok(ExportReport::of(&log, &rr))
}

/// The Arrow schema of the export: `seq`, then the CSV's columns.
pub fn schema() -> Schema {
    let mut fields = vec![Field::new(SEQ_COLUMN, DataType::UInt64, false)];
    fields.extend(COLUMNS.iter().map(|name| Field::new(*name, DataType::Float64, false)));
    Schema::new(fields)
}

/// The file metadata of the export of `log` (rows `rr`).
pub fn metadata(log: &Log, rr: &RunRows) -> anyhow::Result<Vec<KeyValue>> {
    let resolved = log.header.resolved()?;
    let events = serde_json::to_string(&events(log, &rr.params.period)).context("cannot write the events as JSON")?;
    let run = serde_json::json!({
        "domain": log.header.domain,
        "writer": log.header.writer,
        "created_unix_ms": log.header.created_unix_ms,
        "format_version": log.header.format_version,
        "period_s": rr.params.period.s,
        "rows": rr.rows.len(),
        "incomplete_cycles": rr.incomplete_cycles,
        "lost": log.lost(),
        "end": log.end.to_string(),
        "exported_by": concat!("pneuservo ", env!("CARGO_PKG_VERSION")),
    });
    Ok(vec![
        KeyValue::new(META_CONFIG.to_string(), resolved.config.to_toml_string()),
        KeyValue::new(META_CONFIG_LOGGED.to_string(), log.header.config_toml.clone()),
        KeyValue::new(META_EVENTS.to_string(), events),
        KeyValue::new(META_RUN.to_string(), run.to_string()),
    ])
}

/// Writes the rows `rr` of `log` to `path` (created or replaced).
pub fn write_parquet(log: &Log, rr: &RunRows, path: &Path) -> anyhow::Result<()> {
    let cannot = || format!("cannot write {}", path.display());
    let schema = Arc::new(schema());
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::default()))
        .set_max_row_group_row_count(Some(BATCH_ROWS))
        .set_key_value_metadata(Some(metadata(log, rr)?))
        .build();
    let file = std::fs::File::create(path).with_context(cannot)?;
    let mut writer = ArrowWriter::try_new(file, schema.clone(), Some(props)).with_context(cannot)?;
    for (rows, seqs) in rr.rows.chunks(BATCH_ROWS).zip(rr.seqs.chunks(BATCH_ROWS)) {
        let mut columns: Vec<ArrayRef> = vec![Arc::new(UInt64Array::from(seqs.to_vec()))];
        let values: Vec<[f64; COLUMNS.len()]> = rows.iter().map(|r| r.values()).collect();
        columns.extend((0..COLUMNS.len()).map(|i| Arc::new(Float64Array::from_iter_values(values.iter().map(|v| v[i]))) as ArrayRef));
        let batch = RecordBatch::try_new(schema.clone(), columns).with_context(cannot)?;
        writer.write(&batch).with_context(cannot)?;
    }
    writer.close().with_context(cannot)?;
    Ok(())
}
