//! The clock-master loop, shared by the plant simulator and the DAQ bridge (docs/design.md §6, §9).
//!
//! * **lockstep** (simulator only): after measurement k it waits for the command of cycle k, then
//!   integrates to k + 1; no wall-clock pacing, so the run is deterministic;
//! * **real time**: cycle k starts at t0 + k Ts on CLOCK_MONOTONIC. A command that has not
//!   arrived by the end of its cycle is counted as missed and the last one is held; after
//!   `safety.max_missed_cycles` consecutive misses the valves go to `safety.safe_state`.
//! * a backend that reports a [`BackendFault`] (a board error, a sensor out of its range) gets
//!   the safe valves whatever the commands; a fatal fault ends the loop after that cycle.
//!
//! The watchdog and these rules are the pure [`cycle::ClockCycle`], tested without IPC; the
//! ports are [`io`]; [`run_clock_master`] only joins them to the backend and the clock.

pub mod cycle;
mod io;

use pneuservo_core::config::params::Params;
use pneuservo_core::config::SafeState;
use pneuservo_core::model::gas::VALVE_NEUTRAL_V;
use pneuservo_core::simulation::plant::PlantTruth;
use pneuservo_core::model::sensor::SensorReading;
use pneuservo_interfaces::samples::NO_LATENCY;
use pneuservo_interfaces::{CycleHeader, Ports, Role};

use crate::latency::LatencyStats;
use crate::signals::{monotonic_ns, sleep_until_ns};
use crate::stop::Stop;
use cycle::{ClockCounters, ClockCycle, CycleConfig, CycleTiming};
use io::{Arrival, ClockPorts};

/// What the clock master drives: the simulated cylinder or a DAQ board.
pub trait ClockBackend {
    /// True for the simulator (it publishes `plant/truth`).
    fn simulated(&self) -> bool;
    /// Reads the sensors at the start of the cycle (the simulator also returns the truth).
    fn sample(&mut self) -> (SensorReading, Option<PlantTruth>);
    /// Applies valve voltages for the period `[t_k, t_k + ts_s)` (the simulator integrates it).
    fn apply(&mut self, u1_v: f64, u2_v: f64, ts_s: f64);
    /// A fault that overrides the commands with the safe valves (None: healthy). Asked after
    /// each `sample` and `apply`.
    fn fault(&self) -> Option<BackendFault> {
        None
    }
}

/// What a faulty backend needs of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendFault {
    /// The valves stay safe, the loop goes on (a sensor out of its range: the set keeps logging).
    HoldSafe,
    /// The valves go safe (if the board still answers) and the loop ends after this cycle.
    Fatal,
}

#[derive(Debug, Clone, Default)]
pub struct ClockOptions {
    /// No wall-clock pacing: wait for each cycle's command (simulator only).
    pub lockstep: bool,
    /// Run until the run's cycle count reaches this, then stop the loop, say so and idle until
    /// SIGTERM (None: forever).
    pub cycles: Option<u64>,
    /// The first cycle to run (0: a run's start). A clock master started again mid-run picks up
    /// the run's count here, so the trajectory, the live changes and the log go on from where
    /// they were; its first cycle is flagged `RESUMED`.
    pub first_seq: u64,
    /// When `first_seq` was due (CLOCK_MONOTONIC, ns; a restart in real time): the cycles that
    /// went by while this clock master started are skipped, so the count stays on the run's
    /// wall clock and the ones no clock master ran show as a gap in the log.
    pub first_seq_due_ns: Option<u64>,
    /// The config the clock master runs: given, it follows the live changes of
    /// `operator/change` (`pneuservo set`: the safety limits) and answers them.
    pub config: Option<pneuservo_core::config::Config>,
}

/// What a run of the clock master did.
#[derive(Debug, Clone, Copy, Default)]
pub struct ClockReport {
    pub cycles: u64,
    pub missed_cycles: u64,
    pub late_commands: u64,
    pub safe_state_cycles: u64,
    pub latency_p50_ns: u64,
    pub latency_p99_ns: u64,
    pub latency_max_ns: u64,
}

impl ClockReport {
    fn new(c: ClockCounters, latency: &LatencyStats) -> ClockReport {
        ClockReport {
            cycles: c.cycles,
            missed_cycles: c.missed_cycles,
            late_commands: c.late_commands,
            safe_state_cycles: c.safe_state_cycles,
            latency_p50_ns: latency.quantile_ns(0.5),
            latency_p99_ns: latency.quantile_ns(0.99),
            latency_max_ns: latency.max_ns(),
        }
    }
}

/// The valve voltages of the safe state.
pub fn safe_voltages(state: SafeState) -> (f64, f64) {
    match state {
        SafeState::Closed => (VALVE_NEUTRAL_V, VALVE_NEUTRAL_V),
        SafeState::Venting => (0.0, 0.0),
    }
}

/// Runs the clock master until `stop` is set (or, with `opts.cycles`, until the cycles are done
/// and then idles until `stop`, so that the launcher can stop the set in order).
pub fn run_clock_master<B: ClockBackend>(backend: &mut B, params: &Params, opts: &ClockOptions, ports: &Ports, role: Role, stop: &Stop) -> anyhow::Result<ClockReport> {
    if opts.lockstep && !backend.simulated() {
        anyhow::bail!("lockstep needs the plant simulator: a rig cannot wait for its controller");
    }
    let mut io = ClockPorts::open(ports, role, backend.simulated(), params, opts.config.as_ref())?;
    tracing::info!(lockstep = opts.lockstep, cycles = ?opts.cycles, period_us = params.period.ns / 1000, domain = ports.domain(), "{} up: waiting for a trajectory", role.name());
    if !io.wait_for_start(stop)? {
        return Ok(ClockReport::default());
    }
    let period_ns = params.period.ns;
    let (opts, t0) = &paced_from(opts, period_ns, role);
    let config = CycleConfig::new(params, opts, backend.simulated());
    let mut cycle = ClockCycle::new(config);
    let ts = params.period.s;
    let mut latency = LatencyStats::default();
    let mut running = (0, 0, 0);
    let mut safety = params.safety;
    while !cycle.done() {
        let k = cycle.seq();
        let start_ns = *t0 + (k - opts.first_seq) * period_ns;
        let mut wake_late_ns = 0;
        if !opts.lockstep {
            sleep_until_ns(start_ns, stop);
            wake_late_ns = monotonic_ns().saturating_sub(start_ns);
        }
        if stop.requested() {
            break;
        }
        if let Some(live) = io.changes_due(k) {
            safety = live.safety;
            cycle.set_safety(safety.safe_state, safety.max_missed_cycles);
        }
        let header = CycleHeader::new(k, period_ns);
        let (reading, truth) = backend.sample();
        let fault = backend.fault();
        let published_ns = io.publish_measurement(header, &reading, truth, cycle.measurement_bits(fault))?;
        let no_wait = fault == Some(BackendFault::Fatal);
        let config = cycle.config();
        let (command, latency_ns) = match io.receive_command(&mut cycle, &config, start_ns + period_ns, published_ns, no_wait, stop)? {
            Arrival::Stopped => break,
            Arrival::Missing => (None, NO_LATENCY),
            Arrival::Command { command, latency_ns } => {
                latency.record(latency_ns);
                (Some(command), latency_ns)
            }
        };
        let outcome = cycle.step(fault, command.as_ref(), |u1_v, u2_v| {
            backend.apply(u1_v, u2_v, ts);
            backend.fault()
        });
        io.announce(&outcome, safety.safe_state);
        if k % 256 == 0 {
            running = (latency.quantile_ns(0.5), latency.quantile_ns(0.99), latency.max_ns());
        }
        let timing = CycleTiming { command_latency_ns: latency_ns, wake_late_ns, latency_p50_ns: running.0, latency_p99_ns: running.1, latency_max_ns: running.2.max(latency.max_ns()) };
        io.end_cycle(outcome.io_status(header, timing))?;
        if outcome.ends_run {
            break;
        }
    }
    let report = ClockReport::new(cycle.counters(), &latency);
    tracing::info!(?report, "{}: cycles done", role.name());
    if cycle.done() && backend.fault() != Some(BackendFault::Fatal) {
        // The valves stay where the safety config puts them, and the set is told we are done.
        let (u1_v, u2_v) = cycle.safe_voltages();
        backend.apply(u1_v, u2_v, ts);
        io.idle_until_stopped(stop)?;
    }
    Ok(report)
}

/// The options the loop runs with and when its first cycle starts (CLOCK_MONOTONIC): cycle k
/// starts at t0 + (k - first) Ts, with a little lead so that the first cycle is paced as well. A
/// restart stays on the run's grid, past the cycles that went by while it started.
fn paced_from(opts: &ClockOptions, period_ns: u64, role: Role) -> (ClockOptions, u64) {
    let mut opts = opts.clone();
    let t0 = match opts.first_seq_due_ns.filter(|_| !opts.lockstep) {
        Some(due_ns) => {
            let behind = (monotonic_ns() + period_ns).saturating_sub(due_ns).div_ceil(period_ns);
            opts.first_seq += behind;
            due_ns + behind * period_ns
        }
        None => monotonic_ns() + period_ns,
    };
    if opts.first_seq > 0 {
        tracing::warn!(first_seq = opts.first_seq, "{} started again mid-run: picking up at cycle {}", role.name(), opts.first_seq);
    }
    (opts, t0)
}
