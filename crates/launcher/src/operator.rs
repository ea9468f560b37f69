//! Changing the reference of a running set from a second `pneuservo` command: a new trajectory
//! on `pneuservo/operator/trajectory` with the next generation and a start cycle a little in the
//! future, so that every service has it before that cycle comes; every follower answers on
//! `pneuservo/operator/trajectory_ack`, and the command says who took it.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use pneuservo_core::config::params::Period;
use pneuservo_core::trajectory::Trajectory;
use std::collections::BTreeMap;

use pneuservo_interfaces::ports::{self, Ports, Publisher, Subscriber};
use pneuservo_interfaces::samples::AckVerdict;
use pneuservo_interfaces::topics::{Role, CONTROLLER_TRACE, ESTIMATOR_STATE, IO_STATUS, MEASUREMENT, OPERATOR_TRAJECTORY, TRAJECTORY_ACK};
use pneuservo_interfaces::{ControllerTrace, IoStatus, OperatorTrajectory, TrajectoryAck, ZeroCopySend};

/// What was published, and who took it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Retarget {
    pub generation: u64,
    /// The cycle at which the new trajectory's t = 0 lies.
    pub start_seq: u64,
    /// The cycle the set was at when we looked.
    pub current_seq: u64,
    /// The followers that took it (clock master, estimator, observer, controller).
    pub taken_by: Vec<Role>,
}

/// The followers of a live change that must answer: the clock master (either) and these.
pub(crate) const REQUIRED: [Role; 2] = [Role::Observer, Role::Controller];
/// The followers of the trajectory that must answer besides the clock master: the estimator
/// follows it too (the reference's velocity gates its mass estimate).
pub(crate) const TRAJECTORY_REQUIRED: [Role; 3] = [Role::Estimator, Role::Observer, Role::Controller];

/// Publishes `trajectory` to the set running in `domain`, to start `lead` after the cycle the
/// clock master last reported (at cycle 0 if the clock master waits for its first trajectory,
/// e.g. after a restart), with a generation past every one the set holds; then waits until every
/// follower answered. Fails if no set answers within `timeout`, or if a follower did not take it
/// (the error names it and why).
pub fn set_trajectory(
    domain: &str,
    iceoryx2_config: Option<&Path>,
    trajectory: &Trajectory,
    period: Period,
    lead: Duration,
    timeout: Duration,
) -> anyhow::Result<Retarget> {
    let ports = Ports::new(domain, "operator", iceoryx2_config).with_context(|| format!("cannot join domain `{domain}`"))?;
    // No subscriber of our own on the trajectory topic, whose 8 are for the set (plant, estimator,
    // observer, controller, logger, viewer, launcher) and a tool; the followers' answers say which
    // generation they hold. The service only for its port counts (an idle set against one still
    // starting).
    let trajectory_service = ports.service(&OPERATOR_TRAJECTORY)?;
    let status = ports.subscriber(&IO_STATUS, 64)?;
    // The controller reports the generation it runs in every trace.
    let trace = ports.subscriber(&CONTROLLER_TRACE, 64)?;
    // Every follower's last answer (history), then its answer to ours: the generation in force
    // even when the publisher of the current trajectory is gone, e.g. after a restart.
    let acks = ports.subscriber(&TRAJECTORY_ACK, 64)?;
    let publisher = ports.publisher(&OPERATOR_TRAJECTORY)?;
    let wake = ports.wake_notifier(&OPERATOR_TRAJECTORY)?;
    // An idle stage blocks on its input's wake-up: ringing it makes the estimator, the observer
    // and the controller take in (and answer) the trajectory topic at once.
    let nudge = ports.wake_notifier(&ESTIMATOR_STATE)?;
    let nudge_estimator = ports.wake_notifier(&MEASUREMENT)?;
    let started = Instant::now();
    let mut seen = Seen::default();
    let mut nudged = false;
    // The status subscriber only sees samples published after it connected: wait for one. An idle
    // set does not cycle: its followers answer when nudged.
    while started.elapsed() < timeout {
        seen.take(&status, &trace, &acks);
        let clock_answered = seen.clock().is_some();
        if seen.current_seq.is_some() && clock_answered && TRAJECTORY_REQUIRED.iter().all(|r| seen.acks.contains_key(r)) {
            break;
        }
        if !nudged && started.elapsed() > NUDGE_AFTER {
            ports::wake(&wake);
            ports::wake(&nudge);
            ports::wake(&nudge_estimator);
            nudged = true;
        }
        if seen.current_seq.is_none() && started.elapsed() > DISCOVERY && (clock_answered || seen.acks.is_empty()) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let generation = seen.generation() + 1;
    let start_seq = match (seen.current_seq, seen.clock()) {
        (Some(k), _) => {
            let lead_cycles = lead.as_nanos().div_ceil(u128::from(period.ns)) as u64;
            k + lead_cycles.max(1)
        }
        // A clock master waiting for its first trajectory (new, or restarted): from cycle 0,
        // unless a launcher (`up` holds its publisher from before it starts the set) is about to
        // send it its first.
        (None, Some(ack)) if ack.in_force == 0 => {
            if other_publishers(&trajectory_service) > 0 {
                bail!("the set in domain `{domain}` is still starting (its launcher has not sent its trajectory yet): try again");
            }
            0
        }
        (None, Some(_)) => bail!(
            "the set in domain `{domain}` has a trajectory but reported no cycle within {timeout:?} (is its clock master running, and not in lockstep?)"
        ),
        (None, None) => {
            if ports::subscriber_count(&trajectory_service) == 0 {
                bail!("no process set in domain `{domain}`: nothing subscribes to {}", OPERATOR_TRAJECTORY.name);
            }
            if other_publishers(&trajectory_service) > 0 {
                bail!("the set in domain `{domain}` is still starting (its launcher has not sent its trajectory yet): try again");
            }
            bail!("no clock master (plant or DAQ bridge) answered in domain `{domain}` within {timeout:?}: start it first");
        }
    };
    let sample = OperatorTrajectory::new(&trajectory.to_string(), generation, start_seq, period.ns)?;
    publisher.send_copy(sample).map_err(|e| anyhow::anyhow!("publish the trajectory: {e:?}"))?;
    ports::wake(&wake);
    ports::wake(&nudge);
    let expected = seen.expected(&TRAJECTORY_REQUIRED);
    let answers = wait_for_answers(&acks, generation, &expected, &publisher, CONFIRM_TIMEOUT.max(lead * 2));
    // Stay connected a moment more, so that the listeners that do not answer (the logger, the
    // viewer bridge) have taken the sample before this publisher and its history go.
    std::thread::sleep(LINGER);
    let (taken_by, problems) = verdicts(&expected, &answers, CONFIRM_TIMEOUT.max(lead * 2));
    if !problems.is_empty() {
        let names: Vec<&str> = taken_by.iter().map(|r| r.name()).collect();
        bail!(
            "trajectory {trajectory} (generation {generation}, from cycle {start_seq}) was published, but not every stage took it: {}; taken by: {}",
            problems.join("; "),
            if names.is_empty() { "none".to_string() } else { names.join(", ") }
        );
    }
    Ok(Retarget { generation, start_seq, current_seq: seen.current_seq.unwrap_or(0), taken_by })
}

/// Publishers of the trajectory topic besides our own.
fn other_publishers(service: &ports::PubSub<OperatorTrajectory>) -> usize {
    ports::publisher_count(service).saturating_sub(1)
}

/// How long an idle set is looked at before its followers are nudged, and before they count as
/// all there is.
const NUDGE_AFTER: Duration = Duration::from_millis(30);
pub(crate) const DISCOVERY: Duration = Duration::from_millis(300);
/// How long the publisher stays after the answers.
pub(crate) const LINGER: Duration = Duration::from_millis(200);
/// How long the followers have to answer.
const CONFIRM_TIMEOUT: Duration = Duration::from_secs(1);

/// What the set told us before we published.
#[derive(Debug, Default)]
pub(crate) struct Seen {
    /// The newest generation in the controller's trace.
    published: u64,
    pub(crate) current_seq: Option<u64>,
    /// Each follower's last answer.
    pub(crate) acks: BTreeMap<Role, TrajectoryAck>,
}

impl Seen {
    fn take(&mut self, status: &Subscriber<IoStatus>, trace: &Subscriber<ControllerTrace>, acks: &Subscriber<TrajectoryAck>) {
        while let Ok(Some(sample)) = trace.receive() {
            self.published = self.published.max(u64::from(sample.payload().trajectory_generation));
        }
        self.take_status(status, acks);
    }

    /// The newest cycle the clock master reported, and the followers' answers.
    pub(crate) fn take_status(&mut self, status: &Subscriber<IoStatus>, acks: &Subscriber<TrajectoryAck>) {
        while let Ok(Some(sample)) = status.receive() {
            self.current_seq = Some(sample.payload().header.seq);
        }
        while let Ok(Some(sample)) = acks.receive() {
            let ack = *sample.payload();
            if let Some(role) = Role::from_id(ack.role as usize) {
                self.acks.insert(role, ack);
            }
        }
    }

    /// The clock master's last answer.
    pub(crate) fn clock(&self) -> Option<&TrajectoryAck> {
        self.acks.get(&Role::Plant).or_else(|| self.acks.get(&Role::Daq))
    }

    /// The newest generation anyone holds or has seen.
    pub(crate) fn generation(&self) -> u64 {
        self.acks.values().map(|a| a.in_force.max(a.generation)).fold(self.published, u64::max)
    }

    /// Who must take the new trajectory: every follower that answered, the required stages and
    /// a clock master.
    pub(crate) fn expected(&self, required: &[Role]) -> Vec<Role> {
        let mut roles: Vec<Role> = self.acks.keys().copied().collect();
        if self.clock().is_none() {
            roles.push(Role::Plant);
        }
        for &r in required {
            if !roles.contains(&r) {
                roles.push(r);
            }
        }
        // The clock master first, then the chain's order.
        roles.sort_by_key(|r| if matches!(r, Role::Plant | Role::Daq) { 0 } else { *r as usize });
        roles
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Answer {
    Took,
    Refused(String),
}

/// The `expected` followers that took it, and what went wrong with the others.
pub(crate) fn verdicts(expected: &[Role], answers: &BTreeMap<Role, Answer>, timeout: Duration) -> (Vec<Role>, Vec<String>) {
    let taken_by = expected.iter().copied().filter(|r| answers.get(r) == Some(&Answer::Took)).collect();
    let problems = expected
        .iter()
        .filter_map(|r| match answers.get(r) {
            Some(Answer::Took) => None,
            Some(Answer::Refused(why)) => Some(format!("{} {why}", r.name())),
            None => Some(format!("{}: no answer within {timeout:?}", r.name())),
        })
        .collect();
    (taken_by, problems)
}

/// The answers to `generation` of the `expected` followers, until all answered or `timeout`.
pub(crate) fn wait_for_answers<T: std::fmt::Debug + ZeroCopySend + 'static>(
    acks: &Subscriber<TrajectoryAck>,
    generation: u64,
    expected: &[Role],
    publisher: &Publisher<T>,
    timeout: Duration,
) -> BTreeMap<Role, Answer> {
    let started = Instant::now();
    let mut answers = BTreeMap::new();
    // A restarted clock master may be the plant or the DAQ bridge: either answers for the other.
    let clock = |r: Role| if r == Role::Daq { Role::Plant } else { r };
    while started.elapsed() < timeout && !expected.iter().all(|r| answers.contains_key(&clock(*r))) {
        // Our history reaches a follower that connected since only when we update connections.
        ports::update_connections(publisher);
        while let Ok(Some(sample)) = acks.receive() {
            let ack = *sample.payload();
            let Some(role) = Role::from_id(ack.role as usize) else { continue };
            if ack.generation != generation {
                continue;
            }
            let answer = match ack.verdict() {
                Ok(AckVerdict::Accepted | AckVerdict::Already) => Answer::Took,
                Ok(AckVerdict::StaleGeneration) => Answer::Refused(format!("ignored it: generation {} in force is newer", ack.in_force)),
                Ok(AckVerdict::Invalid) => Answer::Refused("rejected it (see its log)".into()),
                Ok(AckVerdict::None) => Answer::Refused("answered with its start-up announcement".into()),
                Err(e) => Answer::Refused(format!("answered {e}")),
            };
            answers.insert(clock(role), answer);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    // Report under the role that was expected.
    expected.iter().filter_map(|r| answers.get(&clock(*r)).map(|a| (*r, a.clone()))).collect()
}
