//! What every service process needs around its loop: SIGTERM/SIGINT handling and the monotonic
//! clock.
//!
//! The stages block on their input event with iceoryx2's `blocking_wait` (a plain `sem_wait`):
//! its `timed_wait` spins through 10,000 `sched_yield`s before it sleeps, which on this 2-core
//! machine cost half a core per stage and starved the loop. A blocked `sem_wait` is woken by a
//! signal only if the signal handler is installed without `SA_RESTART` and runs on the waiting
//! thread; the services are single-threaded, so a plain `sigaction` here does both.
//!
//! The handler sets a [`Stop`] token that the process's `main` got from [`stop_on_signals`] and
//! passes to its loops; no loop reads a process-wide flag.

use std::sync::OnceLock;

use crate::stop::Stop;

/// The token the signal handler sets (a handler takes no argument, so it must find it here), and
/// whether the handlers were installed. Only the handler reads it; the loops hold clones.
static SIGNALLED: OnceLock<(Stop, Result<(), SignalError>)> = OnceLock::new();

/// A signal handler could not be installed.
#[derive(Debug, Clone, thiserror::Error)]
#[error("cannot install the handler of signal {signal}: {why}")]
pub struct SignalError {
    pub signal: i32,
    /// The OS error's text (an `io::Error` is not `Clone`, and the result is kept for every caller).
    pub why: String,
}

extern "C" fn on_signal(_: libc::c_int) {
    // An initialised OnceLock read and an atomic store: async-signal-safe.
    if let Some((stop, _)) = SIGNALLED.get() {
        stop.request();
    }
}

/// Installs the SIGTERM/SIGINT/SIGHUP handler (once per process) and returns the token it sets,
/// for `main` to pass to its loops. The handler interrupts a blocking wait (no `SA_RESTART`), so a
/// loop sees its token at once and drops its ports: nothing is left behind in the domain.
pub fn stop_on_signals() -> Result<Stop, SignalError> {
    let (stop, installed) = SIGNALLED.get_or_init(|| (Stop::new(), install_handlers()));
    installed.clone().map(|()| stop.clone())
}

fn install_handlers() -> Result<(), SignalError> {
    for sig in [libc::SIGTERM, libc::SIGINT, libc::SIGHUP] {
        // SAFETY: a zeroed sigaction with a valid handler and an empty mask is a valid
        // argument; the handler only performs an atomic store.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as *const () as libc::sighandler_t;
            libc::sigemptyset(&mut action.sa_mask);
            action.sa_flags = 0;
            libc::sigaction(sig, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(SignalError { signal: sig, why: std::io::Error::last_os_error().to_string() });
        }
    }
    Ok(())
}

/// Sets this thread's timer slack to 1 ns. Linux lets a normal thread's sleeps end up to 50 µs
/// late by default (to batch wake-ups); a 1 kHz loop wants its deadlines exactly. Best effort:
/// the loop still runs, with the default slack, where the kernel refuses.
pub fn tighten_timer_slack() {
    // SAFETY: prctl(PR_SET_TIMERSLACK) takes a plain integer and touches no memory of ours.
    let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
    if rc != 0 {
        tracing::warn!("cannot set the timer slack: {}", std::io::Error::last_os_error());
    }
}

/// Ignores SIGXFSZ: a write past the file size limit (RLIMIT_FSIZE) then fails with EFBIG, which
/// the service reports (and exits with [`crate::cli::EXIT_NO_SPACE`]), instead of the signal
/// killing the process without a word.
pub fn fail_writes_past_the_file_size_limit() {
    // SAFETY: SIG_IGN for SIGXFSZ installs no handler code.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

/// Longest a loop blocks before it looks at its stop token again.
pub const POLL_SHUTDOWN: std::time::Duration = std::time::Duration::from_millis(50);

/// CLOCK_MONOTONIC, ns.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (absolute, so no drift accumulates), or
/// until a signal interrupts it once `stop` is set.
pub fn sleep_until_ns(deadline_ns: u64, stop: &Stop) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remainder pointer may be null for TIMER_ABSTIME.
        let rc = unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) };
        if rc != libc::EINTR || stop.requested() {
            return;
        }
    }
}
