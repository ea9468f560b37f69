//! Following `pneuservo/operator/trajectory`: every service that needs the reference evaluates
//! the trajectory itself at t = `Period::cycle_time_s(k - start)`, so no reference sample has to
//! travel through the chain and every process sees the very same bits.

use pneuservo_core::config::params::Period;
use pneuservo_core::trajectory::{ReferenceSample, Trajectory};

use pneuservo_interfaces::ports::{self, PortError, Ports, Publisher, Subscriber};
use pneuservo_interfaces::samples::{AckVerdict, CycleHeader, OperatorTrajectory, TrajectoryAck};
use pneuservo_interfaces::topics::{Role, OPERATOR_TRAJECTORY, TRAJECTORY_ACK};

/// What a follower did with one published trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Accepted,
    /// The very trajectory (generation, start, spec) it holds: a history replayed.
    Already,
    /// Not newer than the generation in force: ignored, with a warning.
    StaleGeneration { in_force: u64 },
    /// The spec does not parse or leaves the stroke.
    Invalid,
}

impl Verdict {
    /// The [`AckVerdict`] of the sample.
    pub fn code(self) -> AckVerdict {
        match self {
            Verdict::Accepted => AckVerdict::Accepted,
            Verdict::Already => AckVerdict::Already,
            Verdict::StaleGeneration { .. } => AckVerdict::StaleGeneration,
            Verdict::Invalid => AckVerdict::Invalid,
        }
    }
}

/// One accepted trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveTrajectory {
    pub trajectory: Trajectory,
    pub generation: u64,
    /// The cycle at which its t = 0 lies.
    pub start_seq: u64,
}

/// The accepted trajectories by start cycle, with no IPC: what a stage's pure `step` reads the
/// reference from, and what a test builds by hand.
#[derive(Debug, Clone)]
pub struct TrajectorySchedule {
    stroke_m: f64,
    period: Period,
    /// Accepted trajectories, by start cycle (ascending).
    schedule: Vec<ActiveTrajectory>,
    rejected: u64,
}

impl TrajectorySchedule {
    pub fn new(stroke_m: f64, period: Period) -> TrajectorySchedule {
        TrajectorySchedule { stroke_m, period, schedule: Vec::new(), rejected: 0 }
    }

    /// Takes in one published trajectory; returns true if it was accepted.
    pub fn accept(&mut self, msg: &OperatorTrajectory) -> bool {
        self.take(msg) == Verdict::Accepted
    }

    /// Takes in one published trajectory. A spec that does not parse or leaves the stroke is
    /// rejected (and logged), never clamped; a generation not newer than the one in force is
    /// ignored with a warning (quietly if it is the very trajectory held: a history replayed).
    pub fn take(&mut self, msg: &OperatorTrajectory) -> Verdict {
        let (generation, start_seq) = (msg.generation, msg.header.seq);
        match Trajectory::parse(msg.spec_str()).and_then(|t| t.check_stroke(self.stroke_m).map(|()| t)) {
            Ok(trajectory) => {
                let in_force = self.in_force();
                if generation <= in_force {
                    if self.schedule.iter().any(|a| a.generation == generation && a.start_seq == start_seq && a.trajectory == trajectory) {
                        tracing::debug!(generation, start_seq, "trajectory {trajectory} again: already held");
                        return Verdict::Already;
                    }
                    self.rejected += 1;
                    tracing::warn!(
                        generation,
                        start_seq,
                        in_force,
                        "ignored trajectory {trajectory}: generation {generation} is not newer than generation {in_force} in force (its publisher did not know the generation in force)"
                    );
                    return Verdict::StaleGeneration { in_force };
                }
                tracing::info!(generation, start_seq, "trajectory {trajectory}");
                self.schedule.retain(|a| a.start_seq < start_seq);
                self.schedule.push(ActiveTrajectory { trajectory, generation, start_seq });
                Verdict::Accepted
            }
            Err(e) => {
                self.rejected += 1;
                tracing::error!(generation, start_seq, "rejected trajectory: {e}");
                Verdict::Invalid
            }
        }
    }

    /// The newest generation held (0: none yet).
    pub fn in_force(&self) -> u64 {
        self.schedule.iter().map(|a| a.generation).max().unwrap_or(0)
    }

    pub fn has_trajectory(&self) -> bool {
        !self.schedule.is_empty()
    }

    /// The trajectory that applies at cycle `k`, if any.
    pub fn active_at(&self, k: u64) -> Option<&ActiveTrajectory> {
        self.schedule.iter().rev().find(|a| a.start_seq <= k)
    }

    /// The reference at cycle `k`, with the generation it comes from.
    pub fn reference_at(&self, k: u64) -> Option<(ReferenceSample, &ActiveTrajectory)> {
        let active = self.active_at(k)?;
        Some((active.trajectory.sample(self.period.cycle_time_s(k - active.start_seq)), active))
    }

    /// Forgets trajectories that were superseded before cycle `k`.
    pub fn prune(&mut self, k: u64) {
        if let Some(pos) = self.schedule.iter().rposition(|a| a.start_seq <= k) {
            self.schedule.drain(..pos);
        }
    }

    /// Ignored and rejected trajectories.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

/// A [`TrajectorySchedule`] fed from `operator/trajectory`, answering each trajectory on
/// `operator/trajectory_ack`.
#[derive(Debug)]
pub struct TrajectoryFollower {
    subscriber: Subscriber<OperatorTrajectory>,
    acks: Publisher<TrajectoryAck>,
    role: Role,
    schedule: TrajectorySchedule,
}

impl TrajectoryFollower {
    /// Subscribes `role` to the trajectories and announces it on the acknowledgements.
    pub fn new(ports: &Ports, role: Role, stroke_m: f64, period: Period) -> Result<TrajectoryFollower, PortError> {
        let subscriber = ports.subscriber(&OPERATOR_TRAJECTORY, 4)?;
        let acks = ports.publisher(&TRAJECTORY_ACK)?;
        let follower = TrajectoryFollower { subscriber, acks, role, schedule: TrajectorySchedule::new(stroke_m, period) };
        follower.answer(&TrajectoryAck { role: role as u32, ..TrajectoryAck::default() });
        Ok(follower)
    }

    /// Takes in newly published trajectories, answering each; returns true if any was
    /// accepted. Also hands the last answer to subscribers that connected since.
    pub fn poll(&mut self) -> bool {
        let mut changed = false;
        while let Ok(Some(sample)) = self.subscriber.receive() {
            let msg = *sample.payload();
            let verdict = self.schedule.take(&msg);
            changed |= verdict == Verdict::Accepted;
            self.answer(&TrajectoryAck {
                header: CycleHeader { seq: msg.header.seq, t_ns: msg.header.t_ns },
                generation: msg.generation,
                in_force: self.schedule.in_force(),
                role: self.role as u32,
                verdict: verdict.code().into(),
            });
        }
        ports::update_connections(&self.acks);
        changed
    }

    fn answer(&self, ack: &TrajectoryAck) {
        // An answer that cannot go out costs `pneuservo trajectory` its confirmation, not the loop.
        if let Err(e) = self.acks.send_copy(*ack) {
            tracing::warn!(generation = ack.generation, "cannot publish the trajectory acknowledgement: {e:?}");
        }
    }

    pub fn schedule(&self) -> &TrajectorySchedule {
        &self.schedule
    }

    pub fn has_trajectory(&self) -> bool {
        self.schedule.has_trajectory()
    }

    pub fn active_at(&self, k: u64) -> Option<&ActiveTrajectory> {
        self.schedule.active_at(k)
    }

    pub fn reference_at(&self, k: u64) -> Option<(ReferenceSample, &ActiveTrajectory)> {
        self.schedule.reference_at(k)
    }

    pub fn prune(&mut self, k: u64) {
        self.schedule.prune(k)
    }

    pub fn rejected(&self) -> u64 {
        self.schedule.rejected()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(spec: &str, generation: u64, start_seq: u64) -> OperatorTrajectory {
        OperatorTrajectory::new(spec, generation, start_seq, 1_000_000).expect("spec fits")
    }

    #[test]
    fn a_newer_generation_is_taken_an_older_ignored_and_a_replay_quietly_kept() {
        let mut s = TrajectorySchedule::new(0.3, Period::from_us(1000));
        assert_eq!(s.take(&msg("sine:0.15,0.1,0.2", 1, 0)), Verdict::Accepted);
        assert_eq!(s.take(&msg("sine:0.15,0.1,0.2", 1, 0)), Verdict::Already);
        // A publisher that did not know generation 1 (a restarted clock master's first).
        assert_eq!(s.take(&msg("step:0.05", 1, 0)), Verdict::StaleGeneration { in_force: 1 });
        assert_eq!((s.in_force(), s.rejected()), (1, 1));
        assert_eq!(s.take(&msg("step:0.4", 2, 0)), Verdict::Invalid);
        // Generation 2 at cycle 0 of a new clock epoch replaces everything from cycle 0 on.
        assert_eq!(s.take(&msg("step:0.05", 2, 0)), Verdict::Accepted);
        let (reference, active) = s.reference_at(0).expect("in force");
        assert_eq!((active.generation, reference.x_m), (2, 0.05));
        assert_eq!(s.in_force(), 2);
    }
}
