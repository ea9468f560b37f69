//! The clock master's ports: everything [`super::run_clock_master`] does with IPC.

use pneuservo_core::config::SafeState;
use pneuservo_core::simulation::plant::PlantTruth;
use pneuservo_core::model::sensor::SensorReading;
use pneuservo_core::config::params::Params;
use pneuservo_interfaces::ports::{self, Listener, Notifier, Ports, Publisher, Subscriber};
use pneuservo_interfaces::topics::{lifecycle, CONTROLLER_COMMAND, IO_STATUS, MEASUREMENT, OPERATOR_TRAJECTORY, PLANT_TRUTH, STAGE_BUFFER};
use pneuservo_interfaces::samples::CycleFlags;
use pneuservo_interfaces::{CycleHeader, IoStatus, Measurement, PlantTruth as TruthSample, Role, ValveCommand};

use super::cycle::{ClockCycle, CycleConfig, CycleOutcome, SafeCause};
use crate::convert::{FromCore, MeasurementExt};
use crate::signals::{monotonic_ns, sleep_until_ns};
use crate::stop::Stop;
use crate::live_change::ChangeFollower;
use crate::trajectory::TrajectoryFollower;

/// How often a clock master waiting for its first trajectory looks for one.
const START_POLL_NS: u64 = 2_000_000;
/// How often a clock master under SCHED_FIFO looks for its command: what it adds to the
/// command's latency at most.
const COMMAND_POLL_NS: u64 = 20_000;

fn failed(what: &str, e: &dyn std::fmt::Debug) -> anyhow::Error {
    anyhow::anyhow!("{what}: {e:?}")
}

/// What the wait for a cycle's command ended with.
#[derive(Debug, Clone, Copy)]
pub(super) enum Arrival {
    /// Taken, `latency_ns` after the cycle's measurement went out.
    Command { command: ValveCommand, latency_ns: u64 },
    Missing,
    Stopped,
}

pub(super) struct ClockPorts {
    measurements: Publisher<Measurement>,
    wake_out: Notifier,
    truths: Option<Publisher<TruthSample>>,
    statuses: Publisher<IoStatus>,
    cycle_over: Notifier,
    commands: Subscriber<ValveCommand>,
    wake_in: Listener,
    /// The clock master needs no reference, but `pneuservo trajectory` asks every follower
    /// whether it took a change, and the run starts with the first trajectory.
    pub follower: TrajectoryFollower,
    wake_trajectory: Listener,
    /// The live changes (`pneuservo set`), when the clock master was given its config.
    changes: Option<ChangeFollower>,
    lifecycle: Notifier,
    events: Vec<usize>,
    /// The thread runs under a real-time policy: it waits for commands without spinning.
    realtime: bool,
}

impl ClockPorts {
    /// Opens the ports and announces the clock master ready.
    pub fn open(ports: &Ports, role: Role, simulated: bool, params: &Params, config: Option<&pneuservo_core::config::Config>) -> anyhow::Result<ClockPorts> {
        // The measurement publisher first: a second clock master in the domain is refused here.
        let measurements = ports.publisher(&MEASUREMENT)?;
        let io = ClockPorts {
            measurements,
            wake_out: ports.wake_notifier(&MEASUREMENT)?,
            truths: if simulated { Some(ports.publisher(&PLANT_TRUTH)?) } else { None },
            statuses: ports.publisher(&IO_STATUS)?,
            cycle_over: ports.wake_notifier(&IO_STATUS)?,
            commands: ports.subscriber(&CONTROLLER_COMMAND, STAGE_BUFFER)?,
            wake_in: ports.wake_listener(&CONTROLLER_COMMAND)?,
            follower: TrajectoryFollower::new(ports, role, params.rig.stroke_m, params.period)?,
            wake_trajectory: ports.wake_listener(&OPERATOR_TRAJECTORY)?,
            changes: config.map(|c| ChangeFollower::new(ports, role, c.clone(), params.clone())).transpose()?,
            lifecycle: ports.lifecycle_notifier()?,
            events: Vec::new(),
            realtime: crate::realtime::thread_is_realtime(),
        };
        ports.announce_ready(&io.lifecycle, role);
        Ok(io)
    }

    /// Waits for the first trajectory, then drops the commands from before it (they are not for
    /// this run). False: stopped first.
    pub fn wait_for_start(&mut self, stop: &Stop) -> anyhow::Result<bool> {
        // Polled, not blocked on: a restarted clock master gets the trajectory from the topic's
        // history, which no event announces.
        self.follower.poll();
        while !self.follower.has_trajectory() {
            if stop.requested() {
                return Ok(false);
            }
            ports::poll_events(&self.wake_trajectory, &mut self.events).map_err(|e| anyhow::anyhow!("trajectory listener: {e}"))?;
            if !self.follower.poll() {
                sleep_until_ns(monotonic_ns() + START_POLL_NS, stop);
            }
        }
        while self.commands.receive().map_err(|e| failed("receive command", &e))?.is_some() {}
        ports::drain_events(&self.wake_in);
        Ok(true)
    }

    /// Publishes the cycle's truth (simulator) and measurement, wakes the estimator and returns
    /// when the measurement went out (CLOCK_MONOTONIC, ns).
    pub fn publish_measurement(&self, header: CycleHeader, reading: &SensorReading, truth: Option<PlantTruth>, bits: CycleFlags) -> anyhow::Result<u64> {
        if let (Some(publisher), Some(truth)) = (&self.truths, truth) {
            publisher.send_copy(TruthSample::from_core(header, &truth)).map_err(|e| failed("publish plant/truth", &e))?;
        }
        let published_ns = monotonic_ns();
        self.measurements.send_copy(Measurement::from_reading(header, reading, bits)).map_err(|e| failed("publish measurement", &e))?;
        ports::wake(&self.wake_out);
        Ok(published_ns)
    }

    /// Receives until `cycle` took the command of the cycle in force, its cycle is over
    /// (`deadline_ns`: the start of the next one), `stop` is set, or, with `no_wait`, at once.
    pub fn receive_command(&mut self, cycle: &mut ClockCycle, config: &CycleConfig, deadline_ns: u64, published_ns: u64, no_wait: bool, stop: &Stop) -> anyhow::Result<Arrival> {
        let mut arrival = Arrival::Missing;
        loop {
            while let Some(sample) = self.commands.receive().map_err(|e| failed("receive command", &e))? {
                let command = *sample.payload();
                if cycle.take(&command, matches!(arrival, Arrival::Command { .. })) {
                    arrival = Arrival::Command { command, latency_ns: monotonic_ns().saturating_sub(published_ns) };
                }
            }
            if matches!(arrival, Arrival::Command { .. }) || no_wait {
                return Ok(arrival);
            }
            if stop.requested() {
                return Ok(Arrival::Stopped);
            }
            let Some(wait) = config.command_wait(monotonic_ns(), deadline_ns) else { return Ok(Arrival::Missing) };
            if self.realtime {
                // iceoryx2's timed wait on a semaphore spins through `sched_yield` first, which
                // under SCHED_FIFO keeps the core from every normal task and every stage below
                // us: short sleeps instead.
                sleep_until_ns(monotonic_ns() + (wait.as_nanos() as u64).min(COMMAND_POLL_NS), stop);
                ports::poll_events(&self.wake_in, &mut self.events).map_err(|e| anyhow::anyhow!("command listener: {e}"))?;
            } else {
                ports::wait_events(&self.wake_in, wait, &mut self.events).map_err(|e| anyhow::anyhow!("command listener: {e}"))?;
            }
        }
    }

    /// Says what the watchdog did this cycle: the log, and the set through the lifecycle event.
    pub fn announce(&self, outcome: &CycleOutcome, safe_state: SafeState) {
        let seq = outcome.seq;
        if outcome.left_safe_state {
            tracing::warn!(seq, "fresh commands again: leaving the safe state");
        }
        match outcome.entered_safe_state {
            None => return,
            Some(SafeCause::BoardFault) => tracing::error!(seq, "board fault: valves to the safe state {safe_state:?}"),
            Some(SafeCause::Missed { consecutive }) => {
                tracing::error!(seq, consecutive, "no command for {consecutive} cycles: valves to the safe state {safe_state:?}")
            }
        }
        ports::notify(&self.lifecycle, lifecycle::SAFE_STATE);
    }

    /// Publishes the cycle's status (the cycle is over) and answers a trajectory change, off the
    /// cycle's critical path.
    pub fn end_cycle(&mut self, status: IoStatus) -> anyhow::Result<()> {
        self.statuses.send_copy(status).map_err(|e| failed("publish io/status", &e))?;
        ports::wake(&self.cycle_over);
        self.follower.poll();
        if let Some(changes) = self.changes.as_mut() {
            changes.poll();
        }
        Ok(())
    }

    /// The parameters of a live change in force from cycle `k`, if one is.
    pub fn changes_due(&mut self, k: u64) -> Option<&Params> {
        self.changes.as_mut()?.due(k).map(|(_, params)| params)
    }

    /// Tells the set the cycles are done, then keeps answering trajectory changes until stopped
    /// (the launcher stops the set in order).
    pub fn idle_until_stopped(&mut self, stop: &Stop) -> anyhow::Result<()> {
        ports::notify(&self.lifecycle, lifecycle::CLOCK_FINISHED);
        while !stop.requested() {
            ports::wait_events_blocking(&self.wake_trajectory, &mut self.events).map_err(|e| anyhow::anyhow!("trajectory listener: {e}"))?;
            self.follower.poll();
            if let Some(changes) = self.changes.as_mut() {
                changes.poll();
            }
        }
        Ok(())
    }
}
