//! The estimator as a [`Stage`]: every measurement, in seq order (the differentiator has state,
//! so none may be skipped), becomes the state estimate of the same cycle.

use pneuservo_core::estimation::estimator::Estimator;
use pneuservo_core::config::params::Params;
use pneuservo_interfaces::topics::{ESTIMATOR_STATE, MEASUREMENT};
use pneuservo_interfaces::{EstimatorState, Measurement, Role, Topic};
use pneuservo_runtime::convert::{FromCore, MeasurementExt};
use pneuservo_runtime::stage::{Cycle, Never, Stage, StepOutput};

#[derive(Debug)]
pub struct EstimatorStage {
    params: Params,
    estimator: Estimator,
}

impl EstimatorStage {
    pub fn new(params: &Params) -> EstimatorStage {
        EstimatorStage { params: params.clone(), estimator: Self::fresh(params) }
    }

    fn fresh(params: &Params) -> Estimator {
        Estimator::new(&params.estimator, &params.rig, params.period.s)
    }
}

impl Stage for EstimatorStage {
    type Input = Measurement;
    type Output = EstimatorState;
    type Trace = Never;
    type Side = Never;
    const ROLE: Role = Role::Estimator;
    const INPUT: Topic<Measurement> = MEASUREMENT;
    const OUTPUT: Topic<EstimatorState> = ESTIMATOR_STATE;
    /// The reference's velocity gates the mass estimate's fit.
    const FOLLOWS_TRAJECTORY: bool = true;

    fn step(&mut self, cycle: &Cycle<'_>, m: &Measurement, _: Option<&Never>) -> StepOutput<EstimatorState, Never> {
        // Before a trajectory (or between two) nothing moves the mass fit, as in the offline loop's
        // zero reference velocity of a hold.
        let reference_velocity_m_s = cycle.trajectory.reference_at(cycle.header.seq).map_or(0.0, |(r, _)| r.v_m_s);
        let estimate = self.estimator.step(&m.reading(), reference_velocity_m_s);
        StepOutput::Publish { output: EstimatorState::from_core(cycle.header, &estimate), trace: None }
    }

    fn reset(&mut self) {
        self.estimator = Self::fresh(&self.params);
    }

    fn started(&self, domain: &str) {
        tracing::info!(kind = %self.estimator.kind(), domain, "estimator up");
    }
}

#[cfg(test)]
mod tests;
