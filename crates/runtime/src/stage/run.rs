//! The loop around a [`Stage`]: everything a stage does with IPC.

use std::path::Path;

use pneuservo_core::config::params::Params;
use pneuservo_interfaces::ports::{self, Notifier, PortError, Ports, Publisher, Subscriber};
use pneuservo_interfaces::samples::Measurement;
use pneuservo_interfaces::topics::{MEASUREMENT, STAGE_BUFFER};

use super::sample::Sample;
use super::seq::{SeqEvent, SeqTracker};
use super::side::SideInput;
use super::{Cycle, InputPolicy, Skip, Stage, StepOutput};
use crate::stop::Stop;
use crate::live_change::ChangeFollower;
use crate::trajectory::{TrajectoryFollower, TrajectorySchedule};
use crate::wait::InputWaiter;

#[derive(Debug, thiserror::Error)]
pub enum StageError {
    #[error(transparent)]
    Ports(#[from] PortError),
    #[error("{topic}: {why}")]
    Port { topic: &'static str, why: String },
    #[error("receive {topic}: {why}")]
    Receive { topic: &'static str, why: String },
    #[error("publish {topic}: {why}")]
    Publish { topic: &'static str, why: String },
    #[error("{topic} listener: {source}")]
    Wait { topic: &'static str, source: PortError },
}

/// Counters of a stage's run, returned when it stops.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct StageStats {
    /// Seq of the last input received.
    pub last_seq: Option<u64>,
    pub received: u64,
    /// Input cycles lost on the way (seq gaps).
    pub gaps: u64,
    /// Seq restarts, each of which reset the stage.
    pub resets: u64,
    /// Main outputs published.
    pub published: u64,
    /// Inputs not stepped on because a newer one had queued up ([`InputPolicy::Newest`]).
    pub superseded: u64,
    /// Steps skipped as [`Skip::Stale`].
    pub stale: u64,
    /// Steps skipped as [`Skip::NoReference`].
    pub without_reference: u64,
    /// Side inputs asked for that were missing or late.
    pub side_missing: u64,
}

/// The ports a step's result goes out on.
struct Outputs<S: Stage> {
    output: Publisher<S::Output>,
    wake: Notifier,
    trace: Option<Publisher<S::Trace>>,
}

/// What a step reads besides its input, kept up to date by the loop.
struct Context<S: Stage> {
    side: Option<SideInput<S::Side>>,
    follower: Option<TrajectoryFollower>,
    /// The schedule of a stage that follows no trajectory.
    no_trajectory: TrajectorySchedule,
    /// The live changes, if the stage follows them.
    changes: Option<ChangeFollower>,
    newest_measurement: Option<u64>,
}

/// Runs `stage` until `stop` is set (in a service: by SIGTERM/SIGINT).
pub fn run_stage<S: Stage>(stage: &mut S, params: &Params, domain: &str, iceoryx2_config: Option<&Path>, stop: &Stop) -> Result<StageStats, StageError> {
    let ports = Ports::new(domain, S::ROLE.name(), iceoryx2_config)?;
    // The outputs first: a second instance of a stage whose topic allows one publisher is refused
    // right here, before it takes any input.
    let outputs = Outputs::<S> {
        output: ports.publisher(&S::OUTPUT)?,
        wake: ports.wake_notifier(&S::OUTPUT)?,
        trace: S::TRACE.map(|t| ports.publisher(&t)).transpose()?,
    };
    let input = ports.subscriber(&S::INPUT, STAGE_BUFFER)?;
    let wake_in = ports.wake_listener(&S::INPUT)?;
    let mut ctx = Context::<S> {
        side: S::SIDE.map(|t| SideInput::open(&ports, &t)).transpose()?,
        follower: None,
        no_trajectory: TrajectorySchedule::new(params.rig.stroke_m, params.period),
        changes: stage.live_config().cloned().map(|config| ChangeFollower::new(&ports, S::ROLE, config, params.clone())).transpose()?,
        newest_measurement: None,
    };
    let measurements = if S::WATCHES_MEASUREMENT { Some(ports.subscriber(&MEASUREMENT, STAGE_BUFFER)?) } else { None };
    if S::FOLLOWS_TRAJECTORY {
        ctx.follower = Some(TrajectoryFollower::new(&ports, S::ROLE, params.rig.stroke_m, params.period)?);
    }
    let lifecycle = ports.lifecycle_notifier()?;
    ports.announce_ready(&lifecycle, S::ROLE);
    stage.started(domain);

    let mut tracker = SeqTracker::new();
    let mut stats = StageStats::default();
    let mut events = Vec::new();
    let mut waiter = InputWaiter::new(params.period.ns);
    let receive_err = |why: String| StageError::Receive { topic: S::INPUT.name, why };
    while !stop.requested() {
        waiter.wait(&wake_in, &mut events, stop).map_err(|source| StageError::Wait { topic: S::INPUT.name, source })?;
        if let Some(follower) = ctx.follower.as_mut() {
            follower.poll();
        }
        if let Some(changes) = ctx.changes.as_mut() {
            changes.poll();
        }
        if let Some(m) = &measurements {
            ctx.newest_measurement = newest_measurement(m)?.or(ctx.newest_measurement);
        }
        let mut newest = None;
        while let Some(sample) = input.receive().map_err(|e| receive_err(e.to_string()))? {
            let x = *sample.payload();
            drop(sample);
            track::<S>(stage, &mut tracker, &x);
            stats.received += 1;
            match S::INPUT_POLICY {
                InputPolicy::Every => step(stage, &x, &mut ctx, &outputs, &mut stats, stop)?,
                InputPolicy::Newest => {
                    if newest.replace(x).is_some() {
                        stats.superseded += 1;
                    }
                }
            }
        }
        if let Some(x) = newest {
            step(stage, &x, &mut ctx, &outputs, &mut stats, stop)?;
        }
    }
    stats.last_seq = tracker.last;
    stats.gaps = tracker.gaps;
    stats.resets = tracker.restarts;
    Ok(stats)
}

/// The seq of the newest measurement that queued up, if any: one publisher, in order, so the
/// last received is the newest (also across a restart).
fn newest_measurement(subscriber: &Subscriber<Measurement>) -> Result<Option<u64>, StageError> {
    let mut newest = None;
    while let Some(m) = subscriber.receive().map_err(|e| StageError::Receive { topic: MEASUREMENT.name, why: e.to_string() })? {
        newest = Some(m.header.seq);
    }
    Ok(newest)
}

fn track<S: Stage>(stage: &mut S, tracker: &mut SeqTracker, x: &S::Input) {
    let seq = x.header().seq;
    match tracker.observe(seq) {
        SeqEvent::InOrder => {}
        SeqEvent::Gap { missing } if x.resumed() => {
            tracing::warn!(topic = S::INPUT.name, seq, missing, "the clock master started again at cycle {seq}: {} reset", S::ROLE.name());
            stage.reset();
        }
        SeqEvent::Gap { missing } => tracing::warn!(topic = S::INPUT.name, seq, missing, "input samples lost"),
        SeqEvent::Restart { last } => {
            tracing::warn!(topic = S::INPUT.name, seq, last, "input seq went back: {} reset", S::ROLE.name());
            stage.reset();
        }
    }
}

fn step<S: Stage>(stage: &mut S, x: &S::Input, ctx: &mut Context<S>, outputs: &Outputs<S>, stats: &mut StageStats, stop: &Stop) -> Result<(), StageError> {
    let header = x.header();
    if let Some((config, params)) = ctx.changes.as_mut().and_then(|c| c.due(header.seq)) {
        stage.retune(config, params, header.seq);
    }
    let cycle = Cycle {
        header,
        trajectory: ctx.follower.as_ref().map_or(&ctx.no_trajectory, |f| f.schedule()),
        newest_measurement: ctx.newest_measurement,
    };
    let side = match (ctx.side.as_mut(), stage.side_wait(&cycle, x)) {
        (Some(side), Some(wait)) => {
            let got = side.fetch(header.seq, wait, stop)?;
            stats.side_missing += u64::from(got.is_none());
            got
        }
        _ => None,
    };
    match stage.step(&cycle, x, side.as_ref()) {
        StepOutput::Skip(Skip::Stale) => stats.stale += 1,
        StepOutput::Skip(Skip::NoReference) => stats.without_reference += 1,
        StepOutput::Publish { mut output, trace } => {
            if let (Some(publisher), Some(mut trace), Some(topic)) = (&outputs.trace, trace, S::TRACE) {
                trace.set_publish_count(stats.published);
                publisher.send_copy(trace).map_err(|e| StageError::Publish { topic: topic.name, why: e.to_string() })?;
            }
            output.set_publish_count(stats.published);
            outputs.output.send_copy(output).map_err(|e| StageError::Publish { topic: S::OUTPUT.name, why: e.to_string() })?;
            ports::wake(&outputs.wake);
            stats.published += 1;
            if let Some(follower) = ctx.follower.as_mut() {
                follower.prune(header.seq);
            }
        }
    }
    Ok(())
}
