//! `pneuservo-viewer inspect FILE`: what an .rrd holds, read back by [`crate::rrd::read_rrd`].

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::rrd::RrdContents;
use crate::ViewerError;

/// Prints what [`crate::rrd::read_rrd`] finds in `file`; with `dump` (`SERIES[:FROM[:TO]]`) also
/// the samples of that series with seq in FROM..TO. A closed stdout (`| head`) ends the listing
/// quietly.
pub fn inspect(file: &Path, dump: Option<&str>) -> Result<(), ViewerError> {
    let contents = crate::rrd::read_rrd(file)?;
    match write_inspection(&mut std::io::stdout().lock(), &contents, dump) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(ViewerError::Io { path: PathBuf::from("<stdout>"), source: e }),
        _ => Ok(()),
    }
}

fn write_inspection(out: &mut impl Write, contents: &RrdContents, dump: Option<&str>) -> std::io::Result<()> {
    if let Some(why) = &contents.unfinished {
        writeln!(out, "unfinished recording: {why}")?;
    }
    writeln!(out, "recordings: {:?}, applications: {:?}", contents.recording_ids, contents.application_ids)?;
    writeln!(out, "blueprint stores: {}, activations (active, default): {:?}", contents.blueprint_stores.len(), contents.blueprint_activations)?;
    for (class, views) in &contents.views {
        writeln!(out, "{class} views: {}", views.join(" | "))?;
    }
    writeln!(out, "containers: {}", contents.containers.join(" | "))?;
    for (seq, text) in &contents.events {
        writeln!(out, "event at seq {seq}: {text}")?;
    }
    writeln!(out, "{:<22} {:>8} {:>10} {:>10} {:>12} {:>12}  name", "series", "samples", "first seq", "last seq", "min", "max")?;
    for (path, data) in &contents.series {
        let min = data.values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = data.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        writeln!(
            out,
            "{path:<22} {:>8} {:>10} {:>10} {min:>12.4} {max:>12.4}  {}",
            data.len(),
            data.seq.first().copied().unwrap_or(-1),
            data.seq.last().copied().unwrap_or(-1),
            contents.series_names.get(path).map(String::as_str).unwrap_or("-")
        )?;
    }
    if let Some(spec) = dump {
        let mut parts = spec.split(':');
        let path = parts.next().unwrap_or_default();
        let from: i64 = parts.next().and_then(|v| v.parse().ok()).unwrap_or(0);
        let to: i64 = parts.next().and_then(|v| v.parse().ok()).unwrap_or(i64::MAX);
        if let Some(data) = contents.series.get(path) {
            for ((seq, t), v) in data.seq.iter().zip(&data.t_ns).zip(&data.values) {
                if (from..to).contains(seq) {
                    writeln!(out, "{path} seq {seq} t {:.6} s: {v}", *t as f64 * 1e-9)?;
                }
            }
        }
    }
    Ok(())
}
