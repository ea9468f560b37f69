//! The MSS controller process: `estimator/state` + `observer/friction` → `controller/command`
//! and `controller/trace`.
//!
//! Per cycle k: the newest state estimate (a state older than the newest measurement is stale and
//! never commanded from), the reference at t = `Period::cycle_time_s(k)`, for `lugre` the friction
//! estimate of the very same seq (if the observer is missing or late, plain MSS for this cycle and
//! the mode says so), then `MssController::step` built by `closed_loop::controller_for`. A
//! non-finite command is never published: it is replaced by neutral and flagged.

use std::time::{Duration, Instant};

use pneuservo_core::closed_loop::controller_for;
use pneuservo_core::config::ControllerKind;
use pneuservo_core::control::MssController;
use pneuservo_core::friction::FrictionEstimate;
use pneuservo_core::params::Params;
use pneuservo_runtime::convert::{ControllerTraceExt, EstimatorStateExt, ObserverFrictionExt, ValveCommandExt};
use pneuservo_interfaces::ports::{self, Ports};
use pneuservo_runtime::signals::{shutdown_requested, POLL_SHUTDOWN};
use pneuservo_interfaces::samples::{command_flags, command_mode};
use pneuservo_interfaces::topics::{CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, MEASUREMENT, OBSERVER_FRICTION, STAGE_BUFFER};
use pneuservo_runtime::trajectory::TrajectoryFollower;
use pneuservo_interfaces::{ControllerTrace, ObserverFriction, Role, ValveCommand};

#[derive(Debug, Clone)]
pub struct ControllerOptions {
    /// Lockstep: wait for the observer's estimate as long as the observer is running.
    pub lockstep: bool,
    /// Real time: how long to wait for the friction estimate of a cycle after its state arrived.
    pub friction_wait: Duration,
}

impl ControllerOptions {
    pub fn new(params: &Params, lockstep: bool) -> ControllerOptions {
        ControllerOptions { lockstep, friction_wait: Duration::from_nanos(params.period.ns / 2) }
    }
}

/// Counters reported when the controller stops.
#[derive(Debug, Default, Clone, Copy)]
pub struct ControllerStats {
    pub commands: u64,
    pub stale_states: u64,
    pub fallback_cycles: u64,
    pub non_finite: u64,
    pub without_reference: u64,
}

/// Runs until SIGTERM/SIGINT.
pub fn run(params: &Params, opts: &ControllerOptions, domain: &str, iceoryx2_config: Option<&std::path::Path>) -> anyhow::Result<ControllerStats> {
    let ports = Ports::new(domain, Role::Controller.name(), iceoryx2_config)?;
    // The command publisher first: a second controller in the domain is refused right here.
    let commands = ports.publisher(&CONTROLLER_COMMAND)?;
    let wake_plant = ports.wake_notifier(&CONTROLLER_COMMAND)?;
    let traces = ports.publisher(&CONTROLLER_TRACE)?;
    let states = ports.subscriber(&ESTIMATOR_STATE, STAGE_BUFFER)?;
    let wake_state = ports.wake_listener(&ESTIMATOR_STATE)?;
    let friction_service = ports.service(&OBSERVER_FRICTION)?;
    let frictions = friction_service.subscriber_builder().buffer_size(STAGE_BUFFER).create().map_err(|e| anyhow::anyhow!("observer/friction subscriber: {e:?}"))?;
    let wake_friction = ports.wake_listener(&OBSERVER_FRICTION)?;
    let measurements = ports.subscriber(&MEASUREMENT, STAGE_BUFFER)?;
    let mut follower = TrajectoryFollower::new(&ports, params.rig.stroke_m, params.period)?;
    let lifecycle = ports.lifecycle_notifier()?;
    ports.announce_ready(&lifecycle, Role::Controller);
    tracing::info!(kind = ?params.controller.kind, lockstep = opts.lockstep, domain, "controller up");

    let lugre = params.controller.kind == ControllerKind::Lugre;
    let mut controller: Option<(u64, MssController)> = None;
    let mut stats = ControllerStats::default();
    let mut last_commanded: Option<u64> = None;
    let mut newest_measurement: Option<u64> = None;
    let mut pending_friction: Option<ObserverFriction> = None;
    let mut events = Vec::new();
    let mut waiter = pneuservo_runtime::wait::InputWaiter::new(params.period.ns);
    let err = |what: &str, e: &dyn std::fmt::Debug| anyhow::anyhow!("{what}: {e:?}");

    while !shutdown_requested() {
        waiter.wait(&wake_state, &mut events).map_err(|e| anyhow::anyhow!("state listener: {e}"))?;
        follower.poll();
        while let Some(m) = measurements.receive().map_err(|e| err("receive measurement", &e))? {
            // One publisher, in order: the last received is the newest (also across a restart).
            newest_measurement = Some(m.header.seq);
        }
        let mut newest = None;
        while let Some(s) = states.receive().map_err(|e| err("receive estimator/state", &e))? {
            if newest.is_some() {
                stats.stale_states += 1;
            }
            newest = Some(*s.payload());
        }
        let Some(state) = newest else { continue };
        let seq = state.header.seq;
        if newest_measurement.is_some_and(|n| n > seq) || last_commanded == Some(seq) {
            // Stale: a newer cycle has begun (or this one was commanded already).
            stats.stale_states += 1;
            continue;
        }
        let Some((reference, active)) = follower.reference_at(seq) else {
            stats.without_reference += 1;
            continue;
        };
        let generation = active.generation;
        if controller.as_ref().is_none_or(|(g, _)| *g != generation) {
            controller = Some((generation, controller_for(params, &active.trajectory)));
        }
        let Some((_, law)) = controller.as_mut() else { continue };

        let (friction, mode) = if lugre {
            match friction_of(seq, opts, &frictions, &wake_friction, &friction_service, &mut pending_friction)? {
                Some(f) => (f.estimate(), command_mode::LUGRE),
                None => {
                    stats.fallback_cycles += 1;
                    if stats.fallback_cycles == 1 || stats.fallback_cycles % 1000 == 0 {
                        tracing::warn!(seq, fallback_cycles = stats.fallback_cycles, "no friction estimate for this cycle: plain MSS");
                    }
                    (FrictionEstimate::default(), command_mode::LUGRE_FALLBACK_MSS)
                }
            }
        } else {
            (FrictionEstimate::default(), command_mode::MSS)
        };
        let friction_hat_n = friction.friction_hat_n;

        let estimate = state.estimate();
        let control = law.step(&reference, &estimate, &friction);
        let mut command = ValveCommand::from_control(state.header, &control, mode);
        if !command.is_finite() {
            // Cannot happen with core's law (it neutralises a non-finite u), checked anyway.
            command.u_v = 0.0;
            command.u1_v = 2.5;
            command.u2_v = 2.5;
            command.flags |= command_flags::NON_FINITE;
        }
        if command.flags & command_flags::NON_FINITE != 0 {
            stats.non_finite += 1;
            if stats.non_finite == 1 || stats.non_finite % 1000 == 0 {
                tracing::warn!(seq, non_finite = stats.non_finite, "non-finite control input: neutral command");
            }
        }
        command.publish_count = stats.commands;
        let mut trace = ControllerTrace::from_control(state.header, &reference, &control, friction_hat_n, mode, generation as u32);
        trace.publish_count = stats.commands;
        traces.send_copy(trace).map_err(|e| err("publish controller/trace", &e))?;
        commands.send_copy(command).map_err(|e| err("publish controller/command", &e))?;
        ports::wake(&wake_plant);
        last_commanded = Some(seq);
        stats.commands += 1;
        follower.prune(seq);
    }
    tracing::info!(?stats, "controller stopped");
    Ok(stats)
}

/// The observer's estimate of cycle `seq`, or None if it is missing (observer not running, or
/// not in time in real time, or it skipped the cycle).
fn friction_of(
    seq: u64,
    opts: &ControllerOptions,
    frictions: &pneuservo_interfaces::Subscriber<ObserverFriction>,
    wake: &pneuservo_interfaces::Listener,
    service: &pneuservo_interfaces::ports::PubSub<ObserverFriction>,
    pending: &mut Option<ObserverFriction>,
) -> anyhow::Result<Option<ObserverFriction>> {
    let started = Instant::now();
    let mut events = Vec::new();
    loop {
        // An estimate of a later cycle, kept from a previous call.
        if let Some(p) = *pending {
            if p.header.seq == seq {
                *pending = None;
                return Ok(Some(p));
            }
            if p.header.seq > seq {
                return Ok(None);
            }
            *pending = None;
        }
        while let Some(f) = frictions.receive().map_err(|e| anyhow::anyhow!("receive observer/friction: {e:?}"))? {
            let f = *f.payload();
            if f.header.seq == seq {
                return Ok(Some(f));
            }
            if f.header.seq > seq {
                *pending = Some(f);
                return Ok(None);
            }
        }
        if shutdown_requested() {
            return Ok(None);
        }
        let wait = if opts.lockstep {
            if ports::publisher_count(service) == 0 {
                return Ok(None);
            }
            POLL_SHUTDOWN
        } else {
            match opts.friction_wait.checked_sub(started.elapsed()) {
                Some(left) if !left.is_zero() => left.min(POLL_SHUTDOWN),
                _ => return Ok(None),
            }
        };
        ports::wait_events(wake, wait, &mut events).map_err(|e| anyhow::anyhow!("friction listener: {e}"))?;
    }
}
