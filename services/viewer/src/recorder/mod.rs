//! The batching sink: buffers [`ViewerCycle`]s and sends them column-wise (`send_columns`), one
//! chunk per series per flush, on two timelines: cycle time ([`TIMELINE_TIME`], a duration from
//! the `t_ns` header) and the cycle index ([`TIMELINE_SEQ`], from `seq`).
//!
//! Split so that each part can be read alone: what a recorder is set up with (`options`),
//! where its data goes (`destination`), keeping a viewer connected (`link`), and how one
//! batch column becomes a chunk (`columns`); this file holds the batching itself.

mod columns;
mod destination;
mod link;
mod options;

use std::time::{Duration, Instant};

use rerun::blueprint::BlueprintActivation;
use rerun::{RecordingStream, TextLog};

use crate::batch::{Batch, BatchQueue};
use crate::blueprint::send_default_blueprint;
use crate::cycle::ViewerCycle;
use crate::series::{SERIES, SERIES_COUNT};
use crate::ViewerError;

use self::columns::send_column;
use self::link::GrpcLink;

pub use self::destination::{unused_path, Destination};
pub use self::options::{new_recording_id, BlueprintPolicy, RecorderOptions};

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

/// The event text of a live parameter change (`pneuservo set`) in force from `start_seq`.
pub fn change_event(text: &str, start_seq: u64, generation: u64) -> String {
    let keys = pneuservo_core::config::live::ChangeDocument::from_toml_str(text).map_or_else(|e| e.to_string(), |doc| doc.summary());
    format!("set {keys} from cycle {start_seq} (change {generation})")
}

/// Install hint printed when no viewer is found.
pub const INSTALL_HINT: &str = "install the viewer with `pip install rerun-sdk==0.36.3` (it provides the `rerun` binary)";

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

impl Recorder {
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
