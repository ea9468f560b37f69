//! Following `pneuservo/operator/trajectory`: every service that needs the reference evaluates
//! the trajectory itself at t = `Period::cycle_time_s(k - start)`, so no reference sample has to
//! travel through the chain and every process sees the very same bits.

use pneuservo_core::params::Period;
use pneuservo_core::trajectory::{ReferenceSample, Trajectory};

use pneuservo_interfaces::ports::{PortError, Ports, Subscriber};
use pneuservo_interfaces::samples::OperatorTrajectory;
use pneuservo_interfaces::topics::OPERATOR_TRAJECTORY;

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

    /// Takes in one published trajectory; returns true if it was accepted. A spec that does not
    /// parse or leaves the stroke is rejected (and logged), never clamped; an old generation is
    /// ignored.
    pub fn accept(&mut self, msg: &OperatorTrajectory) -> bool {
        match Trajectory::parse(msg.spec_str()).and_then(|t| t.check_stroke(self.stroke_m).map(|()| t)) {
            Ok(trajectory) => {
                if self.schedule.iter().any(|a| a.generation >= msg.generation) {
                    return false;
                }
                tracing::info!(generation = msg.generation, start_seq = msg.header.seq, "trajectory {trajectory}");
                self.schedule.retain(|a| a.start_seq < msg.header.seq);
                self.schedule.push(ActiveTrajectory { trajectory, generation: msg.generation, start_seq: msg.header.seq });
                true
            }
            Err(e) => {
                self.rejected += 1;
                tracing::error!(generation = msg.generation, "rejected trajectory: {e}");
                false
            }
        }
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

    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

/// A [`TrajectorySchedule`] fed from `operator/trajectory`.
#[derive(Debug)]
pub struct TrajectoryFollower {
    subscriber: Subscriber<OperatorTrajectory>,
    schedule: TrajectorySchedule,
}

impl TrajectoryFollower {
    pub fn new(ports: &Ports, stroke_m: f64, period: Period) -> Result<TrajectoryFollower, PortError> {
        let subscriber = ports.subscriber(&OPERATOR_TRAJECTORY, 4)?;
        Ok(TrajectoryFollower { subscriber, schedule: TrajectorySchedule::new(stroke_m, period) })
    }

    /// Takes in newly published trajectories; returns true if any was accepted.
    pub fn poll(&mut self) -> bool {
        let mut changed = false;
        while let Ok(Some(sample)) = self.subscriber.receive() {
            let msg = *sample.payload();
            changed |= self.schedule.accept(&msg);
        }
        changed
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
