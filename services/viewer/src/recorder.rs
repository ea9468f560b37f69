//! The batching sink: buffers [`ViewerCycle`]s and sends them column-wise (`send_columns`), one
//! chunk per series per flush, on two timelines: cycle time ([`TIMELINE_TIME`], a duration from
//! the `t_ns` header) and the cycle index ([`TIMELINE_SEQ`], from `seq`).

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rerun::blueprint::BlueprintActivation;
use rerun::components::AggregationPolicy;
use rerun::log::TimeColumn;
use rerun::external::re_uri::{ProxyUri, RedapUri};
use rerun::log::{ChunkBatcherConfig, LogMsg};
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use rerun::{RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, SpawnError, SpawnOptions, TextLog};

use crate::batch::{Batch, BatchQueue};
use crate::blueprint::send_default_blueprint;
use crate::cycle::ViewerCycle;
use crate::mode::{ModeError, ViewerMode};
use crate::series::{Aggregation, Series, SERIES, SERIES_COUNT};
use crate::ViewerError;

/// Rerun application id of every pneuservo recording (blueprints are per application).
pub const APPLICATION_ID: &str = "pneuservo";
/// Duration timeline: cycle time `t_ns` from run start.
pub const TIMELINE_TIME: &str = "cycle_time";
/// Sequence timeline: cycle index `seq`.
pub const TIMELINE_SEQ: &str = "seq";
/// Entity of the run's text events ([`Recorder::event`]: a new reference, ...).
pub const EVENTS_PATH: &str = "events";

/// The event text of a reference that starts (live, from a log and offline alike).
pub fn reference_event(spec: &str, start_seq: u64, generation: u64) -> String {
    format!("reference {spec} from cycle {start_seq} (generation {generation})")
}

/// Install hint printed when no viewer is found.
pub const INSTALL_HINT: &str = "install the viewer with `pip install rerun-sdk==0.36.3` (it provides the `rerun` binary)";

/// What to do with the default blueprint when the recorder opens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlueprintPolicy {
    /// Send it and make it the active layout (a fresh run).
    Activate,
    /// Send it as the application's default only: a viewer that already shows a pneuservo layout
    /// keeps it (a restarted bridge should not reset what the engineer arranged).
    DefaultOnly,
    /// Send none (the viewer's heuristics lay the entities out).
    None,
}

/// How a [`Recorder`] is set up.
#[derive(Debug, Clone)]
pub struct RecorderOptions {
    /// One id per run: a restarted bridge passes the same id and continues the same recording.
    pub recording_id: String,
    /// Shown in the viewer's recording list.
    pub recording_name: Option<String>,
    /// Keep every Nth cycle (`seq % decimation == 0`); 1 keeps all. 0 is treated as 1.
    pub decimation: u32,
    /// Send a batch once this many kept cycles are buffered …
    pub batch_cycles: usize,
    /// … or once the oldest buffered cycle has waited this long (checked on every
    /// [`Recorder::push`] and [`Recorder::tick`]): how far the viewer may lag behind the loop.
    /// Every batch costs one chunk per series (~50 µs of CPU each, whatever its length), so
    /// batches of tens of milliseconds, not single cycles, keep 1 kHz cheap.
    pub max_delay: Duration,
    /// Live bridge: a full batch is only sealed by [`Recorder::push`] / [`Recorder::tick`] and
    /// goes out through [`Recorder::send_sealed`], a series at a time in the time the caller
    /// gives it (the loop's idle part of a period). `false` (the default): sent at once.
    pub paced: bool,
    /// Paced: at most this many sealed batches wait; beyond, the oldest is dropped and counted
    /// ([`RecorderStats::behind`]).
    pub max_sealed_batches: usize,
    pub blueprint: BlueprintPolicy,
    /// `spawn`/`connect`: how long [`Recorder::open`] waits for the viewer's connection (it
    /// returns as soon as it is connected). Cycles pushed while not connected are dropped.
    pub connect_wait: Duration,
    /// `spawn`: the viewer's gRPC port (a viewer already listening there is reused).
    pub spawn_port: u16,
    /// `spawn` without a `rerun` binary saves here instead.
    pub spawn_fallback: PathBuf,
    /// Live views (spawn, connect) show this trailing window of cycle time, scrolling with the
    /// newest data; `None`: the whole run.
    pub live_window: Option<Duration>,
    /// Files: `None` (the default) shows the whole run; `Some(w)` opens on the last `w` of the
    /// recording (the time cursor at its end), e.g. the steady state of a run.
    pub file_window: Option<Duration>,
    /// `save=FILE` over an existing file: overwrite it (true) or write `FILE-1.rrd`, `FILE-2.rrd`, …
    /// (false, the default: a restarted bridge must not destroy the first part of its run; open
    /// the files together, `rerun run.rrd run-1.rrd`, they are one recording).
    pub overwrite: bool,
}

impl RecorderOptions {
    /// Defaults: every cycle, a batch every 1000 kept cycles or 100 ms, activate the blueprint,
    /// a 5 s window in live views (`viewer.window_s`), fall back to `pneuservo-<recording_id>.rrd`, never overwrite.
    pub fn new(recording_id: impl Into<String>) -> RecorderOptions {
        let recording_id = recording_id.into();
        RecorderOptions {
            spawn_fallback: PathBuf::from(format!("pneuservo-{}.rrd", sanitize(&recording_id))),
            recording_id,
            recording_name: None,
            spawn_port: rerun::DEFAULT_SERVER_PORT,
            connect_wait: Duration::from_secs(5),
            decimation: 1,
            batch_cycles: 1000,
            max_delay: Duration::from_millis(100),
            paced: false,
            max_sealed_batches: 20,
            blueprint: BlueprintPolicy::Activate,
            live_window: Some(Duration::from_secs(5)),
            file_window: None,
            overwrite: false,
        }
    }
}

fn sanitize(id: &str) -> String {
    id.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

/// Where a [`Recorder`] actually sends its data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// A viewer over gRPC; `spawned`: this process started it.
    Viewer { url: String, spawned: bool },
    /// An .rrd file.
    File(PathBuf),
    /// `spawn` found no viewer and saves here instead.
    FallbackFile { path: PathBuf, reason: String },
    /// Nothing (mode `off`).
    Off,
}

impl Destination {
    /// The .rrd file written, if any.
    pub fn file(&self) -> Option<&Path> {
        match self {
            Destination::File(path) | Destination::FallbackFile { path, .. } => Some(path),
            Destination::Viewer { .. } | Destination::Off => None,
        }
    }
}

impl fmt::Display for Destination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Destination::Viewer { url, spawned: true } => write!(f, "streaming to a Rerun viewer started at {url}"),
            Destination::Viewer { url, spawned: false } => write!(f, "streaming to the Rerun viewer at {url}"),
            Destination::File(path) => write!(f, "saving the recording to {} (open it with `rerun {}`)", path.display(), path.display()),
            Destination::FallbackFile { path, reason } => write!(
                f,
                "cannot start a Rerun viewer ({reason}); saving the recording to {} instead (open it later with `rerun {}`)",
                path.display(),
                path.display()
            ),
            Destination::Off => f.write_str("viewer off"),
        }
    }
}

/// Counters of a [`Recorder`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecorderStats {
    /// Cycles handed to [`Recorder::push`].
    pub pushed: u64,
    /// Cycles kept after decimation.
    pub kept: u64,
    /// Cycles ignored because their `seq` was not newer than the last one.
    pub stale: u64,
    /// Flushes that sent data.
    pub flushes: u64,
    /// Samples sent, over all series (NaN values are not sent).
    pub samples: u64,
    /// Kept cycles not sent because the viewer was not connected.
    pub dropped: u64,
    /// New connection attempts after the viewer went away.
    pub reconnects: u64,
    /// Text events logged ([`Recorder::event`]).
    pub events: u64,
    /// Paced: kept cycles dropped because more than [`RecorderOptions::max_sealed_batches`]
    /// waited to be sent.
    pub behind: u64,
}

/// The batching logger. Feed it one [`ViewerCycle`] per `seq` ([`Recorder::push`]); it sends a
/// batch every [`RecorderOptions::batch_cycles`] kept cycles and whenever [`Recorder::flush`] is
/// called, or, [`RecorderOptions::paced`], seals it for [`Recorder::send_sealed`].
/// [`Recorder::finish`] (or drop) sends the rest.
#[derive(Debug)]
pub struct Recorder {
    stream: RecordingStream,
    destination: Destination,
    decimation: u64,
    batch_cycles: usize,
    max_delay: Duration,
    paced: bool,
    /// When the oldest buffered cycle was buffered.
    oldest: Option<Instant>,
    last_seq: Option<u64>,
    /// The batch being filled.
    open: Batch,
    sealed: BatchQueue,
    peaks: [f64; SERIES_COUNT],
    styled: [bool; SERIES_COUNT],
    stats: RecorderStats,
    /// The blueprint to send (files: at open; viewers: on every new connection).
    blueprint: Option<BlueprintActivation>,
    live_window: Option<Duration>,
    link: Option<GrpcLink>,
}

/// A [`GrpcSink`] the [`Recorder`] can ask for its connection state.
///
/// Why: the SDK's gRPC client queues at most 100 messages while it is not connected and then
/// blocks the stream's forwarding thread (and, once the batcher's channel is full, the caller);
/// dropping such a stream joins that thread and never returns. So the recorder sends nothing
/// while its viewer is not connected (the batches are dropped and counted), and reconnects a
/// new sink after a disconnect.
struct SharedGrpcSink(Arc<GrpcSink>);

impl LogSink for SharedGrpcSink {
    fn send(&self, msg: LogMsg) {
        self.0.send(msg);
    }

    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        self.0.flush_blocking(timeout)
    }

    fn default_batcher_config(&self) -> ChunkBatcherConfig {
        self.0.default_batcher_config()
    }
}

struct GrpcLink {
    uri: ProxyUri,
    sink: Arc<GrpcSink>,
    /// Connected at the last check (the blueprint and the styling went out on this connection).
    connected: bool,
}

impl fmt::Debug for GrpcLink {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GrpcLink").field("uri", &self.uri.to_string()).field("connected", &self.connected).finish_non_exhaustive()
    }
}

fn grpc_stream(builder: RecordingStreamBuilder, url: &str) -> Result<(RecordingStream, GrpcLink), ViewerError> {
    let uri = match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => uri,
        Ok(_) => return Err(ModeError::BadUrl { url: url.to_owned(), reason: "not a viewer proxy endpoint".to_owned() }.into()),
        Err(err) => return Err(ModeError::BadUrl { url: url.to_owned(), reason: err.to_string() }.into()),
    };
    let sink = Arc::new(GrpcSink::new(uri.clone()));
    let sinks: Vec<Box<dyn LogSink>> = vec![Box::new(SharedGrpcSink(sink.clone()))];
    let stream = builder.set_sinks(sinks)?;
    Ok((stream, GrpcLink { uri, sink, connected: false }))
}

impl Recorder {
    /// Opens the destination of `mode`, sends the default blueprint (per `options.blueprint`;
    /// to a viewer once it is connected). `spawn`/`connect` wait up to `options.connect_wait`
    /// for the connection. `spawn` without a `rerun` binary, or whose viewer accepts no
    /// connection, falls back to saving to `options.spawn_fallback` ([`Destination::FallbackFile`]
    /// says why; print [`Recorder::destination`]).
    pub fn open(mode: &ViewerMode, options: &RecorderOptions) -> Result<Recorder, ViewerError> {
        let builder = || {
            let b = RecordingStreamBuilder::new(APPLICATION_ID).recording_id(options.recording_id.clone());
            match &options.recording_name {
                Some(name) => b.recording_name(name.clone()),
                None => b,
            }
        };
        let (stream, destination, link) = match mode {
            ViewerMode::Off => (RecordingStream::disabled(), Destination::Off, None),
            ViewerMode::Save(path) => {
                let path = if options.overwrite { path.clone() } else { unused_path(path) };
                (builder().save(&path)?, Destination::File(path), None)
            }
            ViewerMode::Connect(url) => {
                let (stream, link) = grpc_stream(builder(), url)?;
                (stream, Destination::Viewer { url: url.clone(), spawned: false }, Some(link))
            }
            ViewerMode::Spawn => match rerun::spawn(&SpawnOptions { port: options.spawn_port, ..SpawnOptions::default() }) {
                Ok(info) => {
                    let url = format!("rerun+http://127.0.0.1:{}/proxy", info.port);
                    let (stream, link) = grpc_stream(builder(), &url)?;
                    (stream, Destination::Viewer { url, spawned: info.child_pid.is_some() }, Some(link))
                }
                Err(err) => {
                    let reason = match &err {
                        SpawnError::ExecutableNotFoundInPath { .. } | SpawnError::ExecutableNotFound { .. } => {
                            format!("no `rerun` binary on PATH; {INSTALL_HINT}")
                        }
                        SpawnError::Io(io) => format!("starting `rerun` failed: {io}"),
                    };
                    let path = if options.overwrite { options.spawn_fallback.clone() } else { unused_path(&options.spawn_fallback) };
                    (builder().save(&path)?, Destination::FallbackFile { path, reason }, None)
                }
            },
        };
        let spawned_url = match (mode, &destination) {
            (ViewerMode::Spawn, Destination::Viewer { url, .. }) => Some(url.clone()),
            _ => None,
        };
        let mut recorder = Recorder::assemble(stream, destination, link, options)?;
        if recorder.wait_connected(options.connect_wait)? {
            return Ok(recorder);
        }
        let Some(url) = spawned_url else { return Ok(recorder) };
        // `rerun` started but accepts no connection (e.g. a native viewer without a display):
        // fall back to the file as if there were none. Dropping the unconnected stream waits for
        // the SDK's connect timeout (5 s from its start).
        drop(recorder);
        let reason = format!(
            "the viewer started for {url} accepted no connection within {:.1} s (a native viewer needs a display, DISPLAY or WAYLAND_DISPLAY; see its output above)",
            options.connect_wait.as_secs_f64()
        );
        let path = if options.overwrite { options.spawn_fallback.clone() } else { unused_path(&options.spawn_fallback) };
        let stream = builder().save(&path)?;
        Recorder::assemble(stream, Destination::FallbackFile { path, reason }, None, options)
    }

    fn assemble(
        stream: RecordingStream,
        destination: Destination,
        link: Option<GrpcLink>,
        options: &RecorderOptions,
    ) -> Result<Recorder, ViewerError> {
        let blueprint = match options.blueprint {
            BlueprintPolicy::Activate => Some(BlueprintActivation { make_active: true, make_default: true }),
            BlueprintPolicy::DefaultOnly => Some(BlueprintActivation { make_active: false, make_default: true }),
            BlueprintPolicy::None => None,
        };
        // A file gets its blueprint now; a viewer once it is connected (see `viewer_ready`).
        if let (Some(activation), Some(_)) = (blueprint, destination.file()) {
            send_default_blueprint(&stream, options.file_window.is_some(), options.file_window, activation)?;
        }
        let batch_cycles = options.batch_cycles.max(1);
        Ok(Recorder {
            stream,
            destination,
            decimation: u64::from(options.decimation.max(1)),
            batch_cycles,
            max_delay: options.max_delay,
            paced: options.paced,
            oldest: None,
            last_seq: None,
            open: Batch::with_capacity(batch_cycles),
            sealed: BatchQueue::new(batch_cycles, options.max_sealed_batches),
            peaks: [f64::NAN; SERIES_COUNT],
            styled: [false; SERIES_COUNT],
            stats: RecorderStats::default(),
            blueprint,
            live_window: options.live_window,
            link,
        })
    }

    /// Waits up to `timeout` for the viewer's connection (then sends the layout); true when
    /// connected. Files and `off`: true at once.
    pub fn wait_connected(&mut self, timeout: Duration) -> Result<bool, ViewerError> {
        let deadline = Instant::now() + timeout;
        loop {
            let ready = self.viewer_ready()?;
            if ready || Instant::now() >= deadline {
                return Ok(ready);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Streaming to a viewer: whether it is connected (and the layout and styling went out on
    /// this connection). Files and `off`: always true.
    pub fn viewer_connected(&self) -> bool {
        self.link.as_ref().is_none_or(|link| link.connected)
    }

    /// Whether a batch can go out now. For a viewer: on a new connection sends the blueprint and
    /// re-sends the styling; while connecting, says no; after a disconnect, starts connecting
    /// again with a new sink (a restarted viewer gets the rest of the run).
    fn viewer_ready(&mut self) -> Result<bool, ViewerError> {
        let Some(link) = &mut self.link else { return Ok(true) };
        match link.sink.status() {
            GrpcSinkConnectionState::Connected => {
                if !link.connected {
                    link.connected = true;
                    self.styled = [false; SERIES_COUNT];
                    if let Some(activation) = self.blueprint {
                        send_default_blueprint(&self.stream, true, self.live_window, activation)?;
                    }
                }
                Ok(true)
            }
            GrpcSinkConnectionState::Connecting { .. } => Ok(false),
            GrpcSinkConnectionState::Disconnected(_) => {
                let sink = Arc::new(GrpcSink::new(link.uri.clone()));
                self.stream.set_sink(Box::new(SharedGrpcSink(sink.clone())));
                link.sink = sink;
                link.connected = false;
                self.stats.reconnects += 1;
                Ok(false)
            }
        }
    }

    /// Where the data goes.
    pub fn destination(&self) -> &Destination {
        &self.destination
    }

    /// The underlying stream (e.g. to log text events next to the traces).
    pub fn stream(&self) -> &RecordingStream {
        &self.stream
    }

    pub fn stats(&self) -> RecorderStats {
        self.stats
    }

    /// Logs a text event at cycle `seq` (cycle time `t_ns`) on [`EVENTS_PATH`], e.g. the start of
    /// a new reference. Nothing while streaming to a viewer that is not connected.
    pub fn event(&mut self, seq: u64, t_ns: u64, text: &str) -> Result<(), ViewerError> {
        if matches!(self.destination, Destination::Off) || !self.viewer_ready()? {
            return Ok(());
        }
        self.stream.set_time_sequence(TIMELINE_SEQ, i64::try_from(seq).unwrap_or(i64::MAX));
        self.stream.set_time(TIMELINE_TIME, Duration::from_nanos(t_ns));
        let logged = self.stream.log(EVENTS_PATH, &TextLog::new(text));
        self.stream.reset_time();
        logged?;
        self.stats.events += 1;
        Ok(())
    }

    /// Cycles buffered or sealed, not yet (completely) sent.
    pub fn pending(&self) -> usize {
        self.open.len() + self.sealed.cycles()
    }

    /// Paced: sealed batches wait for [`Recorder::send_sealed`].
    pub fn has_sealed(&self) -> bool {
        !self.sealed.is_empty()
    }

    /// Buffers one cycle (if decimation keeps it); sends a batch when the buffer is full.
    /// Cycles must come in increasing `seq`; an older or repeated `seq` is counted as stale and
    /// ignored.
    pub fn push(&mut self, cycle: &ViewerCycle) -> Result<(), ViewerError> {
        if matches!(self.destination, Destination::Off) {
            return Ok(());
        }
        self.stats.pushed += 1;
        if self.last_seq.is_some_and(|last| cycle.seq <= last) {
            self.stats.stale += 1;
            return Ok(());
        }
        self.last_seq = Some(cycle.seq);
        for (peak, series) in self.peaks.iter_mut().zip(SERIES) {
            if series.peak_over_decimation {
                *peak = peak.max((series.value)(cycle));
            }
        }
        if cycle.seq % self.decimation != 0 {
            return Ok(());
        }
        self.stats.kept += 1;
        if self.open.is_empty() {
            self.oldest = Some(Instant::now());
        }
        self.open.times.push(i64::try_from(cycle.t_ns).unwrap_or(i64::MAX));
        self.open.seqs.push(i64::try_from(cycle.seq).unwrap_or(i64::MAX));
        for ((column, peak), series) in self.open.values.iter_mut().zip(self.peaks.iter_mut()).zip(SERIES) {
            let value = if series.peak_over_decimation { std::mem::replace(peak, f64::NAN) } else { (series.value)(cycle) };
            column.push(value);
        }
        if self.open.len() >= self.batch_cycles {
            self.batch_due()
        } else {
            self.tick()
        }
    }

    /// Sends the buffered cycles if the oldest has waited [`RecorderOptions::max_delay`]. Call it
    /// from the bridge's drain loop, so that the last cycles show even when no new ones come.
    pub fn tick(&mut self) -> Result<(), ViewerError> {
        match self.oldest {
            Some(oldest) if oldest.elapsed() >= self.max_delay => self.batch_due(),
            _ => Ok(()),
        }
    }

    /// The open batch is full or old enough: seal it, and unless paced, send it.
    fn batch_due(&mut self) -> Result<(), ViewerError> {
        self.seal()?;
        if self.paced {
            Ok(())
        } else {
            self.send_sealed(None)
        }
    }

    /// Sends everything buffered now: one `send_columns` per series that has finite values.
    /// Streaming to a viewer that is not connected (yet, or any more), the batch is dropped and
    /// counted ([`RecorderStats::dropped`]).
    pub fn flush(&mut self) -> Result<(), ViewerError> {
        self.seal()?;
        self.send_sealed(None)
    }

    /// Moves the open batch to the queue of batches to send.
    fn seal(&mut self) -> Result<(), ViewerError> {
        self.oldest = None;
        if self.open.is_empty() {
            return Ok(());
        }
        let fresh = self.sealed.fresh();
        let batch = std::mem::replace(&mut self.open, fresh);
        if !self.viewer_ready()? {
            self.stats.dropped += batch.len() as u64;
            self.sealed.discard(batch);
            return Ok(());
        }
        self.stats.behind += self.sealed.seal(batch);
        Ok(())
    }

    /// Sends the sealed batches, a series (one chunk, ~0.1 ms of CPU) after the other, oldest
    /// first, until `until` has passed (at least one series per call) or, with `None`, all of
    /// them. The first error is returned after the rest of the call's series went out.
    pub fn send_sealed(&mut self, until: Option<Instant>) -> Result<(), ViewerError> {
        let mut result = Ok(());
        while let Some(batch) = self.sealed.front() {
            let index = batch.next_series;
            batch.next_series += 1;
            let finished = batch.done();
            let sent = match (SERIES.get(index), self.styled.get_mut(index)) {
                (Some(series), Some(styled)) => send_column(&self.stream, series, styled, batch, index),
                _ => Ok(0),
            };
            if finished {
                self.sealed.pop_sent();
                self.stats.flushes += 1;
            }
            let worked = match sent {
                Ok(samples) => {
                    self.stats.samples += samples;
                    samples > 0
                }
                Err(err) => {
                    if result.is_ok() {
                        result = Err(err);
                    }
                    true
                }
            };
            if worked && until.is_some_and(|t| Instant::now() >= t) {
                break;
            }
        }
        result
    }

    /// Sends the rest and waits (at most `timeout`) until the sink has it: written to the file,
    /// or handed to the viewer.
    ///
    /// A viewer that never connected: returns at once (nothing is pending); dropping the stream
    /// then waits for the SDK's connect timeout (5 s from the start) before it gives up.
    pub fn finish(mut self, timeout: Duration) -> Result<RecorderStats, ViewerError> {
        self.flush()?;
        if !matches!(self.destination, Destination::Off) && self.viewer_connected() {
            self.stream.flush_with_timeout(timeout)?;
        }
        Ok(self.stats)
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // Best effort; `finish` reports errors. The stream flushes its sink when dropped.
        let _ = self.flush();
    }
}

/// Sends column `index` of `batch` (its finite values) as `series`; returns the samples sent.
fn send_column(stream: &RecordingStream, series: &Series, styled: &mut bool, batch: &mut Batch, index: usize) -> Result<u64, ViewerError> {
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

/// `path` if it does not exist yet, else `stem-1.ext`, `stem-2.ext`, …
pub fn unused_path(path: &Path) -> PathBuf {
    if !path.exists() {
        return path.to_path_buf();
    }
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
    (1u32..)
        .map(|n| {
            let name = match &ext {
                Some(ext) => format!("{stem}-{n}.{ext}"),
                None => format!("{stem}-{n}"),
            };
            path.with_file_name(name)
        })
        .find(|candidate| !candidate.exists())
        .unwrap_or_else(|| path.to_path_buf())
}
