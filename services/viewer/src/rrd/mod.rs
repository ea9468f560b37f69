//! Reads an .rrd back (`pneuservo-viewer inspect`, tests, `log to-rrd` checks): the series per
//! entity on both timelines, their static styling, and what blueprint the file carries. A file
//! that is damaged or not an .rrd at all is an [`RrdError`] naming the file, the byte where
//! reading stopped and why. A recording whose writer was stopped before it finished (a killed
//! bridge: no end-of-stream marker, or a last message cut short) is read up to its last whole
//! message and says so in [`RrdContents::unfinished`], as a log is read up to its last whole
//! record. The SDK's decoder itself stops quietly at a partial message or at trailing bytes, so
//! those are checked here.

mod chunk;
mod error;
mod framing;

use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufReader, Read as _};
use std::path::Path;

use re_log_encoding::rrd::DecoderApp;
use rerun::blueprint::components::ViewClass;
use rerun::components::Name;
use rerun::log::{Chunk, LogMsg};
use rerun::{Component as _, Scalars, SeriesLines, TextLog, TimelineName};

use crate::recorder::{EVENTS_PATH, TIMELINE_SEQ, TIMELINE_TIME};

pub use self::error::RrdError;

/// One series as stored: rows sorted by `seq`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SeriesData {
    /// Cycle time per row, ns.
    pub t_ns: Vec<i64>,
    /// Cycle index per row.
    pub seq: Vec<i64>,
    /// The scalar per row.
    pub values: Vec<f64>,
}

impl SeriesData {
    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

/// What an .rrd holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RrdContents {
    /// `None` for a whole recording; else why it ends early (its writer was stopped before it
    /// finished), and what was read is everything before.
    pub unfinished: Option<String>,
    /// Recording ids of the data stores.
    pub recording_ids: BTreeSet<String>,
    /// Application ids of all stores.
    pub application_ids: BTreeSet<String>,
    /// Temporal scalar series by entity path (without the leading `/`).
    pub series: BTreeMap<String, SeriesData>,
    /// Static `SeriesLines` names by entity path.
    pub series_names: BTreeMap<String, String>,
    /// Blueprint stores announced (`SetStoreInfo` of kind blueprint), by id.
    pub blueprint_stores: BTreeSet<String>,
    /// Blueprint activation commands: (make_active, make_default).
    pub blueprint_activations: Vec<(bool, bool)>,
    /// Display names of the blueprint's views, by view class (e.g. `TimeSeries`).
    pub views: BTreeMap<String, Vec<String>>,
    /// View properties (`view/<id>/<Archetype>`) by archetype: how many views have one.
    pub view_properties: BTreeMap<String, usize>,
    /// Display names of the blueprint's containers.
    pub containers: Vec<String>,
    /// Rows whose chunk had no `cycle_time` or `seq` timeline (should be none).
    pub rows_without_timelines: usize,
    /// Text events on [`EVENTS_PATH`]: (seq, text), sorted by seq.
    pub events: Vec<(i64, String)>,
}

fn component_names<'a>(chunk: &'a Chunk, component: rerun::ComponentIdentifier) -> impl Iterator<Item = String> + 'a {
    chunk.iter_slices::<String>(component).flatten().map(|s| s.to_string())
}

/// Decodes `path` completely; anything but a whole, undamaged recording is an [`RrdError`].
pub fn read_rrd(path: &Path) -> Result<RrdContents, RrdError> {
    let io = |source| RrdError::Io { path: path.to_path_buf(), source };
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    if len == 0 {
        return Err(RrdError::Empty { path: path.to_path_buf() });
    }
    let cut = framing::check(path, len)?;
    // The decoder (arrow's IPC reader under it) panics on some damaged chunks, e.g. a buffer
    // offset past its body: that is a damaged file too, reported at the message it was reading.
    let offset = std::cell::Cell::new(0u64);
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| decode(path, file, len, cut, &offset))) {
        Ok(result) => result,
        Err(payload) => {
            let message = payload.downcast_ref::<String>().cloned().or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()));
            Err(RrdError::DecoderPanic { path: path.to_path_buf(), offset: offset.get(), message: message.unwrap_or_default() })
        }
    }
}

/// Decodes the messages of `file` (`len` bytes; up to the `cut` if there is one), keeping
/// `offset` at the message being read.
fn decode(path: &Path, file: std::fs::File, len: u64, cut: Option<framing::Cut>, offset: &std::cell::Cell<u64>) -> Result<RrdContents, RrdError> {
    let io = |source| RrdError::Io { path: path.to_path_buf(), source };
    let mut contents = RrdContents::default();
    let time_name = TimelineName::from(TIMELINE_TIME);
    let seq_name = TimelineName::from(TIMELINE_SEQ);
    let scalars = Scalars::descriptor_scalars().component;
    let line_names = SeriesLines::descriptor_names().component;
    let event_text = TextLog::descriptor_text().component;
    let mut rows: BTreeMap<String, Vec<(i64, i64, f64)>> = BTreeMap::new();

    let readable = cut.map_or(len, |c| c.offset);
    let mut messages = DecoderApp::decode_lazy(BufReader::new(file.take(readable)));
    loop {
        offset.set(messages.num_bytes_processed());
        let offset = offset.get();
        let Some(msg) = messages.next() else { break };
        let msg = msg.map_err(|source| RrdError::Decode { path: path.to_path_buf(), offset, source })?;
        match msg {
            LogMsg::SetStoreInfo(info) => {
                let id = &info.info.store_id;
                contents.application_ids.insert(id.application_id().to_string());
                if id.is_blueprint() {
                    contents.blueprint_stores.insert(id.recording_id().to_string());
                } else {
                    contents.recording_ids.insert(id.recording_id().to_string());
                }
            }
            LogMsg::BlueprintActivationCommand(cmd) => contents.blueprint_activations.push((cmd.make_active, cmd.make_default)),
            LogMsg::ArrowMsg(store_id, msg) => {
                let chunk = Chunk::from_arrow_msg(&msg).map_err(|source| RrdError::Chunk { path: path.to_path_buf(), offset, source })?;
                let entity = chunk.entity_path().to_string().trim_start_matches('/').to_owned();
                if store_id.is_blueprint() {
                    read_blueprint_chunk(&chunk, &entity, &mut contents);
                    continue;
                }
                if chunk.is_static() {
                    if let Some(name) = component_names(&chunk, line_names).next() {
                        contents.series_names.insert(entity, name);
                    }
                    continue;
                }
                if entity == EVENTS_PATH {
                    let texts = component_names(&chunk, event_text);
                    match chunk.timelines().get(&seq_name) {
                        Some(s) => contents.events.extend(s.times_raw().iter().copied().zip(texts)),
                        None => contents.rows_without_timelines += texts.count(),
                    }
                    continue;
                }
                let values: Vec<f64> = chunk.iter_slices::<f64>(scalars).flat_map(|s| s.first().copied()).collect();
                if values.is_empty() {
                    continue;
                }
                match (chunk.timelines().get(&time_name), chunk.timelines().get(&seq_name)) {
                    (Some(t), Some(s)) => {
                        let entry = rows.entry(entity).or_default();
                        entry.extend(t.times_raw().iter().zip(s.times_raw()).zip(values).map(|((t, s), v)| (*t, *s, v)));
                    }
                    _ => contents.rows_without_timelines += values.len(),
                }
            }
        }
    }
    let offset = messages.num_bytes_processed();
    if offset < readable {
        return Err(RrdError::Incomplete { path: path.to_path_buf(), offset, len });
    }
    contents.unfinished = match cut {
        Some(c) => Some(format!(
            "cut short at byte {}: the message there claims {} bytes, {} follow; read up to it",
            c.offset, c.claimed, c.remaining
        )),
        None if !framing::ends_with_end_of_stream(path, len).map_err(io)? => {
            Some(format!("no end-of-stream marker after {len} bytes (its writer was stopped before it finished)"))
        }
        None => None,
    };
    contents.events.sort();
    for (entity, mut r) in rows {
        r.sort_by_key(|(_, seq, _)| *seq);
        contents.series.insert(
            entity,
            SeriesData {
                t_ns: r.iter().map(|(t, _, _)| *t).collect(),
                seq: r.iter().map(|(_, s, _)| *s).collect(),
                values: r.iter().map(|(_, _, v)| *v).collect(),
            },
        );
    }
    Ok(contents)
}

fn read_blueprint_chunk(chunk: &Chunk, entity: &str, contents: &mut RrdContents) {
    let name_of = |archetype: &str| {
        chunk
            .component_descriptors()
            .find(|d| d.component_type == Some(Name::name()) && d.archetype.is_some_and(|a| a.as_str().ends_with(archetype)))
            .map(|d| d.component)
    };
    let parts: Vec<&str> = entity.split('/').collect();
    if let ["view", _, property] = parts.as_slice() {
        if *property != "ViewContents" {
            *contents.view_properties.entry((*property).to_owned()).or_default() += 1;
        }
        return;
    }
    if entity.starts_with("view/") && !entity.contains("/ViewContents") {
        let class = chunk
            .component_descriptors()
            .find(|d| d.component_type == Some(ViewClass::name()))
            .and_then(|d| component_names(chunk, d.component).next());
        let name = name_of("ViewBlueprint").and_then(|c| component_names(chunk, c).next());
        if let (Some(class), Some(name)) = (class, name) {
            contents.views.entry(class).or_default().push(name);
        }
    } else if entity.starts_with("container/") {
        if let Some(name) = name_of("ContainerBlueprint").and_then(|c| component_names(chunk, c).next()) {
            contents.containers.push(name);
        }
    }
}
