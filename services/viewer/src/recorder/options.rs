//! How a [`Recorder`](super::Recorder) is set up.

use std::path::PathBuf;
use std::time::Duration;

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

/// How a [`Recorder`](super::Recorder) is set up.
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
    /// [`Recorder::push`](super::Recorder::push) and [`Recorder::tick`](super::Recorder::tick)): how far the viewer may lag behind the loop.
    /// Every batch costs one chunk per series (~50 µs of CPU each, whatever its length), so
    /// batches of tens of milliseconds, not single cycles, keep 1 kHz cheap.
    pub max_delay: Duration,
    /// Live bridge: a full batch is only sealed by [`Recorder::push`](super::Recorder::push) / [`Recorder::tick`](super::Recorder::tick) and
    /// goes out through [`Recorder::send_sealed`](super::Recorder::send_sealed), a series at a time in the time the caller
    /// gives it (the loop's idle part of a period). `false` (the default): sent at once.
    pub paced: bool,
    /// Paced: at most this many sealed batches wait; beyond, the oldest is dropped and counted
    /// ([`RecorderStats::behind`](super::RecorderStats::behind)).
    pub max_sealed_batches: usize,
    pub blueprint: BlueprintPolicy,
    /// `spawn`/`connect`: how long [`Recorder::open`](super::Recorder::open) waits for the viewer's connection (it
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

impl RecorderOptions {
    /// The views' time window: `explicit` (`--window`, s; 0 the whole run) for live views and
    /// files alike; without it, the config's `viewer.window_s` live and the whole run in a file.
    pub fn set_window(&mut self, explicit: Option<f64>, config_window_s: f64) {
        // Negative, NaN or beyond Duration's range: the whole run (callers refuse those first).
        let seconds = |w: f64| Duration::try_from_secs_f64(w).ok().filter(|d| !d.is_zero());
        match explicit {
            Some(window) => {
                self.live_window = seconds(window);
                self.file_window = seconds(window);
            }
            None => self.live_window = seconds(config_window_s),
        }
    }
}

/// A recording id unique to this start: `pneuservo-<unix ms>-<pid>`.
pub fn new_recording_id() -> String {
    let ms = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_millis()).unwrap_or(0);
    format!("pneuservo-{ms}-{}", std::process::id())
}

fn sanitize(id: &str) -> String {
    id.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}
