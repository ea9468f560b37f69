//! One batch column as one chunk (`send_columns`), styled on its first data.

use rerun::components::AggregationPolicy;
use rerun::log::TimeColumn;
use rerun::{RecordingStream, Scalars, SeriesLines};

use super::{TIMELINE_SEQ, TIMELINE_TIME};
use crate::batch::Batch;
use crate::series::{Aggregation, Series};
use crate::ViewerError;

/// Sends column `index` of `batch` (its finite values) as `series`; returns the samples sent.
pub(super) fn send_column(stream: &RecordingStream, series: &Series, styled: &mut bool, batch: &mut Batch, index: usize) -> Result<u64, ViewerError> {
    let Some(column) = batch.values.get(index) else { return Ok(0) };
    let finite = column.iter().filter(|v| v.is_finite()).count();
    if finite == 0 {
        return Ok(0);
    }
    if finite == column.len() {
        let (time, seq) = batch.full_timelines.get_or_insert_with(|| {
            (
                TimeColumn::new_duration_nanos(TIMELINE_TIME, batch.times.iter().copied()),
                TimeColumn::new_sequence(TIMELINE_SEQ, batch.seqs.iter().copied()),
            )
        });
        send_series(stream, series, styled, time.clone(), seq.clone(), column.iter().copied())?;
    } else {
        let keep = |i: &usize| column.get(*i).is_some_and(|v| v.is_finite());
        let time = TimeColumn::new_duration_nanos(TIMELINE_TIME, batch.times.iter().enumerate().filter(|(i, _)| keep(i)).map(|(_, t)| *t));
        let seq = TimeColumn::new_sequence(TIMELINE_SEQ, batch.seqs.iter().enumerate().filter(|(i, _)| keep(i)).map(|(_, s)| *s));
        send_series(stream, series, styled, time, seq, column.iter().copied().filter(|v| v.is_finite()))?;
    }
    Ok(finite as u64)
}

/// Styles the series on its first data (static `SeriesLines`), then sends its values as one chunk.
fn send_series(
    stream: &RecordingStream,
    series: &Series,
    styled: &mut bool,
    time: TimeColumn,
    seq: TimeColumn,
    values: impl IntoIterator<Item = f64>,
) -> Result<(), ViewerError> {
    if !*styled {
        let aggregation = match series.aggregation {
            Aggregation::Average => AggregationPolicy::Average,
            Aggregation::MinMax => AggregationPolicy::MinMax,
        };
        stream.log_static(
            series.path,
            &SeriesLines::new()
                .with_names([series.name])
                .with_colors([series.color])
                .with_widths([1.5])
                .with_aggregation_policy(aggregation),
        )?;
        *styled = true;
    }
    let columns = Scalars::new(values).columns_of_unit_batches()?;
    stream.send_columns(series.path, [time, seq], columns)?;
    Ok(())
}
