//! One cycle of the clock master as a pure machine (copper-rs's split of a task from its
//! runtime): the command of the cycle or its absence and the backend's fault go in; the valve
//! voltages, the watchdog state and the fields of `io/status` come out. No IPC, no clock: the
//! loop around it ([`super::run_clock_master`]) receives, waits, publishes and notifies.
//!
//! The watchdog's rules:
//! * a command is taken only if it is of the cycle in force ([`crate::staleness`]) and its u is
//!   finite (the clock master's one finite guard); any other is counted as late and never reaches a valve;
//! * a cycle without its command holds the last command taken; before the first one, the safe
//!   state of the config (so a missed cycle never holds a guess);
//! * `safety.max_missed_cycles` consecutive misses put the valves into the safe state;
//! * a backend fault (seen after the cycle's sample, or after its write) puts them there
//!   whatever the commands, for as long as the fault lasts; a fatal one ends the run;
//! * recovery: the first command taken in a cycle without a fault leaves the safe state at once.
//!   It is made from this cycle's measurement like any other, so it is as good as the controller
//!   can make one; waiting for more would hold the valves on nothing while the plant moves.

use pneuservo_core::config::params::Params;
use pneuservo_core::config::SafeState;
use pneuservo_interfaces::samples::{CycleFlags, Watchdog};
use pneuservo_interfaces::{CycleHeader, IoStatus, ValveCommand};

use super::{safe_voltages, BackendFault, ClockOptions};
use crate::convert::ValveCommandExt;
use crate::signals::POLL_SHUTDOWN;
use crate::staleness::{freshness, Freshness};

/// What the machine needs of the config and the options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleConfig {
    pub safe_state: SafeState,
    /// `safety.max_missed_cycles`: consecutive misses that trip the watchdog.
    pub max_missed_cycles: u32,
    /// The backend is the plant simulator.
    pub simulated: bool,
    pub lockstep: bool,
    /// The run's cycle count at which the loop stops (None: until stopped).
    pub cycles: Option<u64>,
    /// The first cycle this clock master runs: 0, or where a restarted one picks up the run.
    pub first_seq: u64,
}

impl CycleConfig {
    pub fn new(params: &Params, opts: &ClockOptions, simulated: bool) -> CycleConfig {
        CycleConfig {
            safe_state: params.safety.safe_state,
            max_missed_cycles: params.safety.max_missed_cycles,
            simulated,
            lockstep: opts.lockstep,
            cycles: opts.cycles,
            first_seq: opts.first_seq,
        }
    }

    /// How long the loop may still wait for the command (None: its cycle is over, the command
    /// missed). Lockstep waits as long as it takes, in slices so that a stop is seen;
    /// `deadline_ns` is the start of the next cycle.
    pub fn command_wait(&self, now_ns: u64, deadline_ns: u64) -> Option<std::time::Duration> {
        if self.lockstep {
            return Some(POLL_SHUTDOWN);
        }
        (now_ns < deadline_ns).then(|| std::time::Duration::from_nanos(deadline_ns - now_ns).min(POLL_SHUTDOWN))
    }
}

/// Why the valves went to the safe state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafeCause {
    BoardFault,
    Missed { consecutive: u32 },
}

/// The watchdog's counters over the run so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClockCounters {
    pub cycles: u64,
    pub missed_cycles: u64,
    pub late_commands: u64,
    pub safe_state_cycles: u64,
    pub consecutive_missed: u32,
}

/// What one cycle did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleOutcome {
    pub seq: u64,
    /// The voltages the valves were left at for the period, V.
    pub valves: (f64, f64),
    pub watchdog: Watchdog,
    /// Set in the cycle the valves went safe (the loop says so once).
    pub entered_safe_state: Option<SafeCause>,
    /// Set in the cycle a fresh command ended the safe state.
    pub left_safe_state: bool,
    /// A fatal backend fault: this was the last cycle.
    pub ends_run: bool,
    /// The counters after this cycle.
    pub counters: ClockCounters,
    /// SIMULATED, LOCKSTEP, FINISHED, RESUMED.
    pub flags: CycleFlags,
}

/// The timing figures of `io/status`, measured by the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycleTiming {
    pub command_latency_ns: u64,
    pub wake_late_ns: u64,
    pub latency_p50_ns: u64,
    pub latency_p99_ns: u64,
    pub latency_max_ns: u64,
}

impl CycleOutcome {
    /// The cycle's `io/status` sample.
    pub fn io_status(&self, header: CycleHeader, timing: CycleTiming) -> IoStatus {
        IoStatus {
            header,
            command_latency_ns: timing.command_latency_ns,
            wake_late_ns: timing.wake_late_ns,
            late_commands: self.counters.late_commands,
            missed_cycles: self.counters.missed_cycles,
            safe_state_cycles: self.counters.safe_state_cycles,
            consecutive_missed: self.counters.consecutive_missed,
            watchdog: self.watchdog.into(),
            latency_p50_ns: timing.latency_p50_ns,
            latency_p99_ns: timing.latency_p99_ns,
            latency_max_ns: timing.latency_max_ns,
            flags: self.flags,
            reserved: 0,
        }
    }
}

/// The watchdog and the cycle count of a clock master.
#[derive(Debug, Clone)]
pub struct ClockCycle {
    config: CycleConfig,
    safe: (f64, f64),
    /// The cycle in force.
    seq: u64,
    held: (f64, f64),
    in_safe_state: bool,
    previous_missed: bool,
    counters: ClockCounters,
}

impl ClockCycle {
    pub fn new(config: CycleConfig) -> ClockCycle {
        let safe = safe_voltages(config.safe_state);
        ClockCycle { config, safe, seq: config.first_seq, held: safe, in_safe_state: false, previous_missed: false, counters: ClockCounters::default() }
    }

    pub fn config(&self) -> CycleConfig {
        self.config
    }

    /// A live change of the safety limits (`pneuservo set`), in force from the next cycle: a
    /// run of missed cycles already counted counts against the new limit.
    pub fn set_safety(&mut self, safe_state: SafeState, max_missed_cycles: u32) {
        self.config.safe_state = safe_state;
        self.config.max_missed_cycles = max_missed_cycles;
        self.safe = safe_voltages(safe_state);
    }

    /// The cycle in force (the next one [`ClockCycle::step`] runs).
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// All the cycles asked for have run.
    pub fn done(&self) -> bool {
        self.config.cycles.is_some_and(|n| self.seq >= n)
    }

    pub fn counters(&self) -> ClockCounters {
        self.counters
    }

    pub fn safe_voltages(&self) -> (f64, f64) {
        self.safe
    }

    /// The status bits of this cycle's measurement, `fault` being the backend's after its sample.
    pub fn measurement_bits(&self, fault: Option<BackendFault>) -> CycleFlags {
        let mut bits = self.base_flags();
        bits.set(CycleFlags::COMMAND_MISSED, self.previous_missed);
        bits.set(CycleFlags::SAFE_STATE, self.in_safe_state || fault.is_some());
        bits
    }

    /// The flags every sample of the run carries.
    fn base_flags(&self) -> CycleFlags {
        let mut bits = CycleFlags::empty();
        bits.set(CycleFlags::SIMULATED, self.config.simulated);
        bits.set(CycleFlags::LOCKSTEP, self.config.lockstep);
        bits.set(CycleFlags::RESUMED, self.config.first_seq > 0 && self.seq == self.config.first_seq);
        bits
    }

    /// Whether `command`, received while the cycle in force waits for its command, is that
    /// command (`have_one`: one was taken already). Any other is counted as late.
    pub fn take(&mut self, command: &ValveCommand, have_one: bool) -> bool {
        let taken = !have_one && freshness(command.header.seq, self.seq) == Freshness::Current && command.u_v.is_finite();
        self.counters.late_commands += u64::from(!taken);
        taken
    }

    /// The cycle in force, once its command was taken or missed: decides the valves, hands them
    /// to `write` (which applies them for the period and returns the backend's fault after the
    /// write) and moves on to the next cycle. `fault` is the backend's after the cycle's sample.
    pub fn step(&mut self, fault: Option<BackendFault>, command: Option<&ValveCommand>, mut write: impl FnMut(f64, f64) -> Option<BackendFault>) -> CycleOutcome {
        let mut entered = fault.and_then(|_| self.enter_safe_state(SafeCause::BoardFault));
        let mut left = false;
        let (mut valves, mut state) = match (fault, command) {
            (Some(_), command) => {
                if let Some(c) = command {
                    self.held = c.valve_pair_v().into();
                }
                (self.safe, Watchdog::SafeState)
            }
            (None, Some(c)) => {
                left = std::mem::take(&mut self.in_safe_state);
                self.counters.consecutive_missed = 0;
                self.previous_missed = false;
                self.held = c.valve_pair_v().into();
                (self.held, Watchdog::Ok)
            }
            (None, None) => {
                self.counters.missed_cycles += 1;
                self.counters.consecutive_missed = self.counters.consecutive_missed.saturating_add(1);
                self.previous_missed = true;
                let consecutive = self.counters.consecutive_missed;
                if consecutive >= self.config.max_missed_cycles {
                    entered = self.enter_safe_state(SafeCause::Missed { consecutive });
                    (self.safe, Watchdog::SafeState)
                } else {
                    (self.held, Watchdog::Holding)
                }
            }
        };
        let after_write = write(valves.0, valves.1);
        // The board failed while this cycle's voltages went out (a write error, a board gone
        // between the read and the write): the cycle ends safe, as far as the board still answers.
        if fault.is_none() && after_write.is_some() {
            entered = self.enter_safe_state(SafeCause::BoardFault).or(entered);
            write(self.safe.0, self.safe.1);
            (valves, state) = (self.safe, Watchdog::SafeState);
        }
        self.counters.safe_state_cycles += u64::from(state == Watchdog::SafeState);
        let seq = self.seq;
        let mut flags = self.base_flags();
        self.seq += 1;
        self.counters.cycles += 1;
        flags.set(CycleFlags::FINISHED, self.done());
        CycleOutcome {
            seq,
            valves,
            watchdog: state,
            entered_safe_state: entered,
            left_safe_state: left,
            ends_run: fault == Some(BackendFault::Fatal) || after_write == Some(BackendFault::Fatal),
            counters: self.counters,
            flags,
        }
    }

    /// The one way into the safe state; `Some(cause)` only when the valves were not safe yet.
    fn enter_safe_state(&mut self, cause: SafeCause) -> Option<SafeCause> {
        (!std::mem::replace(&mut self.in_safe_state, true)).then_some(cause)
    }
}

#[cfg(test)]
mod tests;
