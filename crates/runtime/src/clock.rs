//! The clock-master loop, shared by the plant simulator and the DAQ bridge (DESIGN §6, §8a).
//!
//! * **lockstep** (simulator only): after measurement k it waits for the command of cycle k, then
//!   integrates to k + 1; no wall-clock pacing, so the run is deterministic;
//! * **real time**: cycle k starts at t0 + k Ts on CLOCK_MONOTONIC. A command that has not
//!   arrived by the end of its cycle is counted as missed and the last one is held; after
//!   `safety.max_missed_cycles` consecutive misses the valves go to `safety.safe_state`.
//! * a backend that reports a [`BackendFault`] (a board error, a sensor out of its range) gets
//!   the safe valves whatever the commands; a fatal fault ends the loop after that cycle.

use pneuservo_core::config::SafeState;
use pneuservo_core::model::gas::VALVE_NEUTRAL_V;
use pneuservo_core::config::params::Params;
use pneuservo_core::model::plant::PlantTruth;
use pneuservo_core::model::sensor::SensorReading;
use crate::convert::{FromCore, MeasurementExt, ValveCommandExt};
use pneuservo_interfaces::ports::{self, Ports};
use crate::signals::{monotonic_ns, shutdown_requested, sleep_until_ns, POLL_SHUTDOWN};
use pneuservo_interfaces::samples::{CycleFlags, Watchdog, NO_LATENCY};
use pneuservo_interfaces::topics::{lifecycle, CONTROLLER_COMMAND, IO_STATUS, MEASUREMENT, OPERATOR_TRAJECTORY, PLANT_TRUTH, STAGE_BUFFER};
use crate::trajectory::TrajectoryFollower;
use pneuservo_interfaces::{CycleHeader, IoStatus, Measurement, PlantTruth as TruthSample, Role, ValveCommand};

use crate::latency::LatencyStats;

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
    /// Run this many cycles, then stop the loop, say so and idle until SIGTERM (None: forever).
    pub cycles: Option<u64>,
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

/// The valve voltages of the safe state.
pub fn safe_voltages(state: SafeState) -> (f64, f64) {
    match state {
        SafeState::Closed => (VALVE_NEUTRAL_V, VALVE_NEUTRAL_V),
        SafeState::Venting => (0.0, 0.0),
    }
}

/// Runs the clock master until SIGTERM/SIGINT (or, with `opts.cycles`, until the cycles are done
/// and then idles until SIGTERM so that the launcher can stop the set in order).
pub fn run_clock_master<B: ClockBackend>(backend: &mut B, params: &Params, opts: &ClockOptions, ports: &Ports, role: Role) -> anyhow::Result<ClockReport> {
    if opts.lockstep && !backend.simulated() {
        anyhow::bail!("lockstep needs the plant simulator: a rig cannot wait for its controller");
    }
    // The measurement publisher first: a second clock master in the domain is refused here.
    let measurements = ports.publisher(&MEASUREMENT)?;
    let wake_out = ports.wake_notifier(&MEASUREMENT)?;
    let truths = if backend.simulated() { Some(ports.publisher(&PLANT_TRUTH)?) } else { None };
    let statuses = ports.publisher(&IO_STATUS)?;
    let cycle_over = ports.wake_notifier(&IO_STATUS)?;
    let commands = ports.subscriber(&CONTROLLER_COMMAND, STAGE_BUFFER)?;
    let wake_in = ports.wake_listener(&CONTROLLER_COMMAND)?;
    let mut follower = TrajectoryFollower::new(ports, role, params.rig.stroke_m, params.period)?;
    let wake_trajectory = ports.wake_listener(&OPERATOR_TRAJECTORY)?;
    let lifecycle_out = ports.lifecycle_notifier()?;
    ports.announce_ready(&lifecycle_out, role);
    tracing::info!(lockstep = opts.lockstep, cycles = ?opts.cycles, period_us = params.period.ns / 1000, domain = ports.domain(), "{} up: waiting for a trajectory", role.name());

    let mut events = Vec::new();
    let err = |what: &str, e: &dyn std::fmt::Debug| anyhow::anyhow!("{what}: {e:?}");
    while !follower.has_trajectory() {
        if shutdown_requested() {
            return Ok(ClockReport::default());
        }
        ports::wait_events_blocking(&wake_trajectory, &mut events).map_err(|e| anyhow::anyhow!("trajectory listener: {e}"))?;
        follower.poll();
    }
    // Commands from before the start are not for this run.
    while commands.receive().map_err(|e| err("receive command", &e))?.is_some() {}
    ports::drain_events(&wake_in);

    let ts = params.period.s;
    let period_ns = params.period.ns;
    let max_missed = params.safety.max_missed_cycles;
    let safe = safe_voltages(params.safety.safe_state);
    let mut base_flags = CycleFlags::empty();
    base_flags.set(CycleFlags::SIMULATED, backend.simulated());
    base_flags.set(CycleFlags::LOCKSTEP, opts.lockstep);

    let mut latency = LatencyStats::default();
    let mut report = ClockReport::default();
    // Until the first command arrives a missed cycle holds the safe state, not a guess.
    let mut held = safe;
    let mut consecutive: u32 = 0;
    let mut in_safe_state = false;
    let mut previous_missed = false;
    let mut running = (0u64, 0u64, 0u64);
    // Real time: cycle k starts at t0 + k Ts; a little lead so that cycle 0 is paced as well.
    let t0 = monotonic_ns() + period_ns;
    let mut k: u64 = 0;

    'cycles: loop {
        if opts.cycles.is_some_and(|n| k >= n) {
            break;
        }
        let mut wake_late_ns = 0;
        if !opts.lockstep {
            let start = t0 + k * period_ns;
            sleep_until_ns(start);
            wake_late_ns = monotonic_ns().saturating_sub(start);
        }
        if shutdown_requested() {
            break;
        }
        let header = CycleHeader::new(k, period_ns);
        let (reading, truth) = backend.sample();
        let fault = backend.fault();
        if fault.is_some() && !in_safe_state {
            tracing::error!(seq = k, "board fault: valves to the safe state {:?}", params.safety.safe_state);
            ports::notify(&lifecycle_out, lifecycle::SAFE_STATE);
            in_safe_state = true;
        }
        let mut bits = base_flags;
        bits.set(CycleFlags::COMMAND_MISSED, previous_missed);
        bits.set(CycleFlags::SAFE_STATE, in_safe_state);
        if let (Some(publisher), Some(truth)) = (&truths, truth) {
            publisher.send_copy(TruthSample::from_core(header, &truth)).map_err(|e| err("publish plant/truth", &e))?;
        }
        let published_ns = monotonic_ns();
        measurements.send_copy(Measurement::from_reading(header, &reading, bits)).map_err(|e| err("publish measurement", &e))?;
        ports::wake(&wake_out);

        // Wait for the command of cycle k: in lockstep for as long as it takes, in real time until
        // the end of the cycle.
        let deadline = t0 + (k + 1) * period_ns;
        let mut command: Option<ValveCommand> = None;
        let mut latency_ns = NO_LATENCY;
        loop {
            while let Some(sample) = commands.receive().map_err(|e| err("receive command", &e))? {
                let c = *sample.payload();
                if c.header.seq == k && command.is_none() {
                    latency_ns = monotonic_ns().saturating_sub(published_ns);
                    command = Some(c);
                } else {
                    report.late_commands += 1;
                }
            }
            if command.is_some() || fault == Some(BackendFault::Fatal) {
                break;
            }
            if shutdown_requested() {
                break 'cycles;
            }
            let wait = if opts.lockstep {
                POLL_SHUTDOWN
            } else {
                let now = monotonic_ns();
                if now >= deadline {
                    break;
                }
                std::time::Duration::from_nanos(deadline - now).min(POLL_SHUTDOWN)
            };
            ports::wait_events(&wake_in, wait, &mut events).map_err(|e| anyhow::anyhow!("command listener: {e}"))?;
        }

        let watchdog_state = match command {
            _ if fault.is_some() => {
                if let Some(c) = command {
                    latency.record(latency_ns);
                    held = c.valve_pair_v().into();
                }
                report.safe_state_cycles += 1;
                backend.apply(safe.0, safe.1, ts);
                Watchdog::SafeState
            }
            Some(c) => {
                if in_safe_state {
                    tracing::warn!(seq = k, "fresh commands again: leaving the safe state");
                }
                consecutive = 0;
                in_safe_state = false;
                previous_missed = false;
                held = c.valve_pair_v().into();
                latency.record(latency_ns);
                backend.apply(held.0, held.1, ts);
                Watchdog::Ok
            }
            None => {
                report.missed_cycles += 1;
                consecutive = consecutive.saturating_add(1);
                previous_missed = true;
                if consecutive >= max_missed {
                    if !in_safe_state {
                        tracing::error!(seq = k, consecutive, "no command for {consecutive} cycles: valves to the safe state {:?}", params.safety.safe_state);
                        ports::notify(&lifecycle_out, lifecycle::SAFE_STATE);
                    }
                    in_safe_state = true;
                    report.safe_state_cycles += 1;
                    backend.apply(safe.0, safe.1, ts);
                    Watchdog::SafeState
                } else {
                    backend.apply(held.0, held.1, ts);
                    Watchdog::Holding
                }
            }
        };

        // The board failed while this cycle's command went out (a write error, a board gone
        // between the read and the write): the cycle ends in the safe state, as far as the board
        // still answers, and its status says so.
        let watchdog_state = if fault.is_none() && backend.fault().is_some() {
            tracing::error!(seq = k, "board fault: valves to the safe state {:?}", params.safety.safe_state);
            ports::notify(&lifecycle_out, lifecycle::SAFE_STATE);
            in_safe_state = true;
            report.safe_state_cycles += 1;
            backend.apply(safe.0, safe.1, ts);
            Watchdog::SafeState
        } else {
            watchdog_state
        };

        if k % 256 == 0 {
            running = (latency.quantile_ns(0.5), latency.quantile_ns(0.99), latency.max_ns());
        }
        let finished = opts.cycles.is_some_and(|n| k + 1 >= n);
        let status = IoStatus {
            header,
            command_latency_ns: latency_ns,
            wake_late_ns,
            late_commands: report.late_commands,
            missed_cycles: report.missed_cycles,
            safe_state_cycles: report.safe_state_cycles,
            consecutive_missed: consecutive,
            watchdog: watchdog_state.into(),
            latency_p50_ns: running.0,
            latency_p99_ns: running.1,
            latency_max_ns: running.2.max(latency.max_ns()),
            flags: if finished { base_flags | CycleFlags::FINISHED } else { base_flags },
            reserved: 0,
        };
        statuses.send_copy(status).map_err(|e| err("publish io/status", &e))?;
        ports::wake(&cycle_over);
        // Off the cycle's critical path: answer a trajectory change (the clock master needs no
        // reference, but `pneuservo trajectory` asks every follower whether it took it).
        follower.poll();
        k += 1;
        report.cycles = k;
        if fault == Some(BackendFault::Fatal) || backend.fault() == Some(BackendFault::Fatal) {
            break;
        }
    }

    report.latency_p50_ns = latency.quantile_ns(0.5);
    report.latency_p99_ns = latency.quantile_ns(0.99);
    report.latency_max_ns = latency.max_ns();
    tracing::info!(?report, "{}: cycles done", role.name());
    if opts.cycles.is_some_and(|n| report.cycles >= n) && backend.fault() != Some(BackendFault::Fatal) {
        // The valves stay where the safety config puts them, and the set is told we are done.
        backend.apply(safe.0, safe.1, ts);
        ports::notify(&lifecycle_out, lifecycle::CLOCK_FINISHED);
        while !shutdown_requested() {
            ports::wait_events_blocking(&wake_trajectory, &mut events).map_err(|e| anyhow::anyhow!("trajectory listener: {e}"))?;
            follower.poll();
        }
    }
    Ok(report)
}
