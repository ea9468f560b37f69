//! Waiting for a stage's input at 1 kHz without burning a core and without a cold wake-up.
//!
//! iceoryx2's `timed_wait` spins through 10,000 `sched_yield`s before it sleeps: half a core per
//! stage on this 2-core machine, which starved the loop. A plain blocking `sem_wait` costs nothing
//! while idle, but waking a blocked process on an idle virtual CPU took 15-60 µs per hop here
//! (p99 290 µs over the 4 hops of a cycle). The input of a stage comes once per period, so the
//! waiter sleeps (`clock_nanosleep`) until shortly before the next input is due, then polls with
//! `sched_yield` until it comes, and blocks only if it is much later than expected.
//!
//! A stage under SCHED_FIFO (`[realtime]`, or `chrt`) blocks at once instead: its `sched_yield`
//! would hand the core to no normal task (the logger, the viewer bridge), and a FIFO stage that
//! polls can starve its neighbours on 2 cores and run into the kernel's RT throttling. A blocked
//! FIFO task is woken ahead of every normal task, which is what the polling bought the others.

use pneuservo_interfaces::ports::{self, Listener, PortError};

use crate::signals::{monotonic_ns, sleep_until_ns};
use crate::stop::Stop;

#[derive(Debug, Clone)]
pub struct InputWaiter {
    period_ns: u64,
    /// How long before the expected arrival polling starts.
    early_ns: u64,
    last_arrival_ns: Option<u64>,
    /// Time between the last two inputs: shorter than the period in lockstep, where the next
    /// input follows as soon as the chain has run.
    last_gap_ns: u64,
    /// Block at once (the thread runs under a real-time policy).
    block: bool,
}

/// Polling starts this long before the input is due: the clock master's own wake-up jitter.
pub const DEFAULT_EARLY_NS: u64 = 250_000;

impl InputWaiter {
    pub fn new(period_ns: u64) -> InputWaiter {
        let block = crate::realtime::thread_is_realtime();
        InputWaiter { period_ns, early_ns: DEFAULT_EARLY_NS.min(period_ns / 2), last_arrival_ns: None, last_gap_ns: period_ns, block }
    }

    /// Returns the ids of the events that arrived; empty when a signal interrupted the wait or
    /// `stop` was set (the caller then looks at its token).
    pub fn wait(&mut self, listener: &Listener, ids: &mut Vec<usize>, stop: &Stop) -> Result<(), PortError> {
        ports::poll_events(listener, ids)?;
        if !ids.is_empty() {
            return self.arrived();
        }
        if let Some(last) = self.last_arrival_ns.filter(|_| !self.block && !self.running_ahead()) {
            let poll_from = (last + self.last_gap_ns.min(self.period_ns)).saturating_sub(self.early_ns);
            sleep_until_ns(poll_from, stop);
            let give_up = monotonic_ns().max(poll_from) + 2 * self.period_ns;
            while !stop.requested() && monotonic_ns() < give_up {
                ports::poll_events(listener, ids)?;
                if !ids.is_empty() {
                    return self.arrived();
                }
                std::thread::yield_now();
            }
            if stop.requested() {
                return Ok(());
            }
        }
        ports::wait_events_blocking(listener, ids)?;
        if ids.is_empty() {
            Ok(())
        } else {
            self.arrived()
        }
    }

    /// The inputs come faster than the period (lockstep): nothing is due at a time, so polling
    /// would only take the cores from the stages that have work, and from the logger, which
    /// then falls behind and loses samples (with the logger's disk writes, one of the two causes
    /// of the 128 per topic a lockstep run lost beside one busy process). Blocking costs a
    /// wake-up per hop instead.
    fn running_ahead(&self) -> bool {
        self.last_gap_ns < self.period_ns / 2
    }

    fn arrived(&mut self) -> Result<(), PortError> {
        let now = monotonic_ns();
        if let Some(last) = self.last_arrival_ns {
            self.last_gap_ns = now.saturating_sub(last);
        }
        self.last_arrival_ns = Some(now);
        Ok(())
    }
}
