//! The friction observer as a [`Stage`]: every state estimate, in seq order, with the reference
//! of the same cycle (evaluated from the operator's trajectory at t = `Period::cycle_time_s(k)`),
//! becomes the friction estimate of that cycle. Before the first trajectory there is nothing to
//! observe against: the cycle is skipped.

use pneuservo_core::control::compensator::Compensator;
use pneuservo_core::config::params::Params;
use pneuservo_interfaces::topics::{ESTIMATOR_STATE, OBSERVER_FRICTION};
use pneuservo_interfaces::{EstimatorState, ObserverFriction, Role, Topic};
use pneuservo_runtime::convert::{EstimatorStateExt, FromCore};
use pneuservo_runtime::stage::{Cycle, Never, Skip, Stage, StepOutput};

#[derive(Debug)]
pub struct ObserverStage {
    params: Params,
    compensator: Compensator,
}

impl ObserverStage {
    pub fn new(params: &Params) -> ObserverStage {
        ObserverStage { params: params.clone(), compensator: Compensator::new(params) }
    }
}

impl Stage for ObserverStage {
    type Input = EstimatorState;
    type Output = ObserverFriction;
    type Trace = Never;
    type Side = Never;
    const ROLE: Role = Role::Observer;
    const INPUT: Topic<EstimatorState> = ESTIMATOR_STATE;
    const OUTPUT: Topic<ObserverFriction> = OBSERVER_FRICTION;
    const FOLLOWS_TRAJECTORY: bool = true;

    fn step(&mut self, cycle: &Cycle<'_>, s: &EstimatorState, _: Option<&Never>) -> StepOutput<ObserverFriction, Never> {
        let Some((reference, _)) = cycle.trajectory.reference_at(cycle.header.seq) else {
            return StepOutput::Skip(Skip::NoReference);
        };
        let friction = self.compensator.step(&s.estimate(), &reference, self.params.period.s);
        StepOutput::Publish { output: ObserverFriction::from_core(cycle.header, &friction), trace: None }
    }

    fn reset(&mut self) {
        self.compensator = Compensator::new(&self.params);
    }

    fn started(&self, domain: &str) {
        tracing::info!(kind = ?self.params.controller.kind, tau_z_per_s = self.params.tau_z_per_s, domain, "observer up");
    }
}

#[cfg(test)]
mod tests;
