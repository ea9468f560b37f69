//! The live bridge: every topic of the set, with the viewer's own buffers, into the recorder.
//!
//! The viewer never slows the loop. It subscribes with large buffers of its own (a slow viewer
//! overwrites its oldest samples, iceoryx2's safe overflow, and the gaps are counted; the logger,
//! not the viewer, is the record) and drains them every few milliseconds, which costs the loop
//! nothing measurable. Sending to Rerun is another matter: a batch is ~2 ms of CPU, and on a
//! 2-core machine any such burst, even at the lowest priority, delays the loop, because a stage
//! polling for its input yields its core to whatever else is runnable and gets it back only at
//! the next scheduler tick (measured: a 2 ms spin every 100 ms at SCHED_IDLE raised the loop's
//! p99 latency from 180 to 590 µs). So sealed batches go out a series at a time, each right
//! after the clock master rings `io/status` at the end of a cycle, within
//! [`WORK_SHARE`] of the period: the part of the period in which the loop is idle.

use std::time::{Duration, Instant};

use pneuservo_interfaces::ports::{Ports, Subscriber};
use pneuservo_interfaces::topics::{
    CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, IO_STATUS, LOGGER_BUFFER, MEASUREMENT, OBSERVER_FRICTION, OPERATOR_CHANGE, OPERATOR_TRAJECTORY,
    PLANT_TRUTH,
};
use pneuservo_interfaces::samples::CycleFlags;
use pneuservo_interfaces::{ports, Role, ZeroCopySend};
use pneuservo_runlog::CycleJoin;
use pneuservo_runtime::cli::{CommonArgs, LoadedConfig};
use pneuservo_runtime::stop::Stop;

use crate::recorder::{change_event, reference_event};
use crate::{Recorder, ViewerCycle, ViewerError};

/// How often the bridge drains its subscribers.
pub const DRAIN_INTERVAL: Duration = Duration::from_millis(5);
/// A cycle is shown once the clock master has reported this many newer cycles. A stage that
/// stalls longer (this VM stalls for tens of ms at times) delivers its samples of the cycle too
/// late for the viewer; they are counted as late, and the cycles after it were missed anyway.
/// 16 cycles add 16 ms to the ~100 ms the viewer lags behind the loop.
pub const STATUS_LAG: u64 = 16;
/// Share of the period the bridge sends to Rerun after each cycle (at least one series). The
/// stages start polling for their next input 250 µs before it is due, the clock master's
/// cycle takes 30-200 µs, and Rerun's own threads encode and write what was sent after it.
pub const WORK_SHARE: f64 = 0.1;

/// What the bridge saw.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LiveStats {
    /// Cycles handed to the recorder.
    pub cycles: u64,
    /// Measurements that the viewer's own buffer lost because it fell behind.
    pub behind_drops: u64,
    /// Samples that came after their cycle had been shown.
    pub late_samples: u64,
    /// Most cycles the bridge ever held that the viewer had not been sent yet (assembling plus
    /// batching): how far the viewer fell behind the loop, in cycles.
    pub max_backlog_cycles: u64,
}

fn ipc(e: impl std::fmt::Display) -> ViewerError {
    ViewerError::Ipc(e.to_string())
}

fn drain<T: std::fmt::Debug + Copy + ZeroCopySend + 'static>(sub: &Subscriber<T>, mut f: impl FnMut(&T)) -> Result<(), ViewerError> {
    while let Some(sample) = sub.receive().map_err(|e| ipc(format!("{e:?}")))? {
        f(sample.payload());
    }
    Ok(())
}

/// Puts this thread, and every thread it starts afterwards (Rerun's batcher, encoder and sink
/// threads), in SCHED_IDLE: it runs only on a core nothing else wants, and any loop stage that
/// wakes takes the core at once (a nice-19 thread may keep it for its whole slice). It catches up
/// within its 4096-sample buffers. Call it before opening the recorder. Falls back to nice 19.
pub fn lower_priority() {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: sched_setscheduler with pid 0 (the calling thread) and a valid sched_param;
    // lowering one's own policy needs no privilege.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) } == 0 {
        return;
    }
    let idle_error = std::io::Error::last_os_error();
    // SAFETY: setpriority with plain integers; on Linux PRIO_PROCESS with 0 is the calling thread.
    if unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, 19) } != 0 {
        eprintln!(
            "pneuservo-viewer: cannot lower the bridge's priority (SCHED_IDLE: {idle_error}; nice 19: {})",
            std::io::Error::last_os_error()
        );
    }
}

/// Runs until `stop` is set (by SIGTERM/SIGINT in the viewer), then hands out the cycles still open.
pub fn run_live(args: &CommonArgs, loaded: &LoadedConfig, recorder: &mut Recorder, stop: &Stop) -> Result<LiveStats, ViewerError> {
    let ports = Ports::new(&args.domain, Role::Viewer.name(), args.iceoryx2_config.as_deref()).map_err(ipc)?;
    let measurement = ports.subscriber(&MEASUREMENT, LOGGER_BUFFER).map_err(ipc)?;
    let truth = ports.subscriber(&PLANT_TRUTH, LOGGER_BUFFER).map_err(ipc)?;
    let state = ports.subscriber(&ESTIMATOR_STATE, LOGGER_BUFFER).map_err(ipc)?;
    let friction = ports.subscriber(&OBSERVER_FRICTION, LOGGER_BUFFER).map_err(ipc)?;
    let command = ports.subscriber(&CONTROLLER_COMMAND, LOGGER_BUFFER).map_err(ipc)?;
    let trace = ports.subscriber(&CONTROLLER_TRACE, LOGGER_BUFFER).map_err(ipc)?;
    let status = ports.subscriber(&IO_STATUS, LOGGER_BUFFER).map_err(ipc)?;
    let trajectory = ports.subscriber(&OPERATOR_TRAJECTORY, 16).map_err(ipc)?;
    let change = ports.subscriber(&OPERATOR_CHANGE, 16).map_err(ipc)?;
    let cycle_over = ports.wake_listener(&IO_STATUS).map_err(ipc)?;
    let lifecycle = ports.lifecycle_notifier().map_err(ipc)?;
    ports.announce_ready(&lifecycle, Role::Viewer);

    let period_ns = loaded.params.period.ns;
    let mut join = CycleJoin::new();
    let mut stats = LiveStats::default();
    let mut last_measurement: Option<u64> = None;
    let budget = Duration::from_nanos((loaded.params.period.ns as f64 * WORK_SHARE) as u64);
    let mut lockstep = false;
    let mut run_finished = false;
    // The bridge was woken by the end of a cycle: the loop is idle now.
    let mut after_cycle = false;
    let mut woke = Instant::now();
    let mut events = Vec::new();
    loop {
        let stopping = stop.requested();
        // The run ended one drain ago: by now the samples of its last cycles are in.
        let finish_run = std::mem::take(&mut run_finished);
        // The status first: every other sample of the cycles it reports is published by then, so
        // a pause of the bridge between two drains cannot show a cycle before its samples.
        drain(&status, |s| {
            lockstep |= s.flags.contains(CycleFlags::LOCKSTEP);
            run_finished |= s.flags.contains(CycleFlags::FINISHED);
            join.push(s);
        })?;
        drain(&measurement, |m| {
            if let Some(last) = last_measurement {
                stats.behind_drops += m.header.seq.saturating_sub(last + 1);
            }
            last_measurement = Some(m.header.seq);
            join.push(m);
        })?;
        drain(&truth, |t| join.push(t))?;
        drain(&state, |s| join.push(s))?;
        drain(&friction, |f| join.push(f))?;
        drain(&command, |c| join.push(c))?;
        drain(&trace, |t| join.push(t))?;
        let mut references = Vec::new();
        drain(&trajectory, |t| references.push(*t))?;
        for t in &references {
            recorder.event(t.header.seq, t.header.t_ns, &reference_event(t.spec_str(), t.header.seq, t.generation))?;
        }
        let mut changes = Vec::new();
        drain(&change, |c| changes.push(*c))?;
        for c in &changes {
            recorder.event(c.header.seq, c.header.t_ns, &change_event(c.text_str(), c.header.seq, c.generation))?;
        }
        // A finished run has no newer cycles to wait for, and the loop no longer needs the CPU.
        let ready = if stopping || finish_run { join.drain_all() } else { join.ready(STATUS_LAG) };
        stats.cycles += ready.len() as u64;
        for cycle in ready {
            recorder.push(&ViewerCycle::from_joined(&cycle, period_ns))?;
        }
        recorder.tick()?;
        if finish_run {
            recorder.flush()?;
        } else if lockstep {
            // No idle time to wait for: the loop runs as fast as it can.
            recorder.send_sealed(None)?;
        } else if after_cycle {
            recorder.send_sealed(Some(woke + budget))?;
        }
        let backlog = (join.open_cycles() + recorder.pending()) as u64;
        stats.max_backlog_cycles = stats.max_backlog_cycles.max(backlog);
        if stopping {
            break;
        }
        if recorder.has_sealed() && !lockstep && !run_finished {
            // Wait for the end of the next cycle, not one that ended while the bridge worked.
            ports::drain_events(&cycle_over);
            ports::wait_events_blocking(&cycle_over, &mut events).map_err(ipc)?;
            after_cycle = !events.is_empty();
        } else {
            std::thread::sleep(DRAIN_INTERVAL);
            after_cycle = false;
        }
        woke = Instant::now();
    }
    stats.late_samples = join.late();
    Ok(stats)
}
