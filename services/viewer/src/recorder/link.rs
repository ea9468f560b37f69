//! Opening a recorder's destination and keeping a viewer's gRPC connection: spawn with its
//! file fallback, connect, and reconnect after the viewer went away.

use std::fmt;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rerun::external::re_uri::{ProxyUri, RedapUri};
use rerun::log::{ChunkBatcherConfig, LogMsg};
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use rerun::{RecordingStream, RecordingStreamBuilder, SpawnError, SpawnOptions};

use super::{unused_path, Destination, Recorder, RecorderOptions, APPLICATION_ID, INSTALL_HINT};
use crate::blueprint::send_default_blueprint;
use crate::mode::{ModeError, ViewerMode};
use crate::series::SERIES_COUNT;
use crate::ViewerError;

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

pub(super) struct GrpcLink {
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
    pub(super) fn viewer_ready(&mut self) -> Result<bool, ViewerError> {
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
}
