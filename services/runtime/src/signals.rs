//! What every service process needs around its loop: SIGTERM/SIGINT handling and the monotonic
//! clock.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

static SHUTDOWN: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();

/// Installs the SIGTERM/SIGINT/SIGHUP handler that sets the shutdown flag (idempotent).
/// Loops block on their listeners with timeouts of at most [`POLL_SHUTDOWN`], so a process stops
/// within that time and drops its ports: nothing is left behind in the domain.
pub fn install_signal_handlers() -> Result<(), String> {
    INSTALLED
        .get_or_init(|| ctrlc::set_handler(|| SHUTDOWN.store(true, Ordering::SeqCst)).map_err(|e| e.to_string()))
        .clone()
}

/// Longest a loop blocks before it looks at the shutdown flag again.
pub const POLL_SHUTDOWN: std::time::Duration = std::time::Duration::from_millis(50);

pub fn shutdown_requested() -> bool {
    SHUTDOWN.load(Ordering::SeqCst)
}

/// Asks the loops of this process to stop (as SIGTERM does).
pub fn request_shutdown() {
    SHUTDOWN.store(true, Ordering::SeqCst);
}

/// CLOCK_MONOTONIC, ns.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (absolute, so no drift accumulates).
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remainder pointer may be null for TIMER_ABSTIME.
        let rc = unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) };
        if rc != libc::EINTR || shutdown_requested() {
            return;
        }
    }
}
