//! The live bridge: every topic of the set, with the viewer's own buffers, into the recorder.
//!
//! The viewer never slows the loop: it subscribes with large buffers of its own (a slow viewer
//! overwrites its oldest samples, iceoryx2's safe overflow, and the gaps are counted; the logger,
//! not the viewer, is the record), needs no per-cycle wake-up and drains every few milliseconds.

use std::time::Duration;

use pneuservo_interfaces::ports::{Ports, Subscriber};
use pneuservo_interfaces::topics::{
    CONTROLLER_COMMAND, CONTROLLER_TRACE, IO_STATUS, LOGGER_BUFFER, MEASUREMENT, OBSERVER_FRICTION, PLANT_TRUTH,
};
use pneuservo_interfaces::{Role, ZeroCopySend};
use pneuservo_runtime::cli::CommonArgs;
use pneuservo_runtime::signals::shutdown_requested;

use crate::assemble::CycleAssembler;
use crate::{Recorder, ViewerError};

/// How often the bridge drains its subscribers.
pub const DRAIN_INTERVAL: Duration = Duration::from_millis(5);
/// A cycle is shown once the clock master has reported this many newer cycles.
pub const STATUS_LAG: u64 = 4;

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

/// Gives this thread, and every thread it starts afterwards (Rerun's encoder and sink threads),
/// the lowest CPU priority: on a 2-core PC the bridge must never take a core from the loop; it
/// catches up within its 4096-sample buffers. Call it before opening the recorder.
pub fn lower_priority() {
    // SAFETY: setpriority with plain integers; on Linux PRIO_PROCESS with 0 is the calling thread.
    if unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, 19) } != 0 {
        eprintln!("pneuservo-viewer: cannot lower the bridge's priority: {}", std::io::Error::last_os_error());
    }
}

/// Runs until SIGTERM/SIGINT, then hands out the cycles still open.
pub fn run_live(args: &CommonArgs, recorder: &mut Recorder) -> Result<LiveStats, ViewerError> {
    let loaded = pneuservo_runtime::cli::load_config(args.config.as_deref()).map_err(|e| ViewerError::Ipc(format!("{e:#}")))?;
    let ports = Ports::new(&args.domain, Role::Viewer.name(), args.iceoryx2_config.as_deref()).map_err(ipc)?;
    let measurement = ports.subscriber(&MEASUREMENT, LOGGER_BUFFER).map_err(ipc)?;
    let truth = ports.subscriber(&PLANT_TRUTH, LOGGER_BUFFER).map_err(ipc)?;
    let friction = ports.subscriber(&OBSERVER_FRICTION, LOGGER_BUFFER).map_err(ipc)?;
    let command = ports.subscriber(&CONTROLLER_COMMAND, LOGGER_BUFFER).map_err(ipc)?;
    let trace = ports.subscriber(&CONTROLLER_TRACE, LOGGER_BUFFER).map_err(ipc)?;
    let status = ports.subscriber(&IO_STATUS, LOGGER_BUFFER).map_err(ipc)?;
    let lifecycle = ports.lifecycle_notifier().map_err(ipc)?;
    ports.announce_ready(&lifecycle, Role::Viewer);

    let mut assembler = CycleAssembler::new(loaded.params.period.ns);
    let mut stats = LiveStats::default();
    let mut last_measurement: Option<u64> = None;
    loop {
        let stopping = shutdown_requested();
        drain(&measurement, |m| {
            if let Some(last) = last_measurement {
                stats.behind_drops += m.header.seq.saturating_sub(last + 1);
            }
            last_measurement = Some(m.header.seq);
            assembler.measurement(m);
        })?;
        drain(&truth, |t| assembler.truth(t))?;
        drain(&friction, |f| assembler.friction(f))?;
        drain(&command, |c| assembler.command(c))?;
        drain(&trace, |t| assembler.trace(t))?;
        drain(&status, |s| assembler.status(s))?;
        let ready = if stopping { assembler.drain_all() } else { assembler.ready(STATUS_LAG) };
        for cycle in &ready {
            recorder.push(cycle)?;
        }
        stats.cycles += ready.len() as u64;
        recorder.tick()?;
        let backlog = (assembler.open_cycles() + recorder.pending()) as u64;
        stats.max_backlog_cycles = stats.max_backlog_cycles.max(backlog);
        if stopping {
            break;
        }
        std::thread::sleep(DRAIN_INTERVAL);
    }
    stats.late_samples = assembler.late();
    Ok(stats)
}
