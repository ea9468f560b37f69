//! The friction observer as a [`Stage`]: every state estimate, in seq order, with the reference
//! of the same cycle (evaluated from the operator's trajectory at t = `Period::cycle_time_s(k)`),
//! becomes the friction estimate of that cycle. Before the first trajectory there is nothing to
//! observe against: the cycle is skipped. A live change (`pneuservo set`: τz, the bound, the
//! kind) is in force from its cycle; the observer keeps its ŵ across a change of τz.

use pneuservo_core::control::compensator::Compensator;
use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_interfaces::topics::{ESTIMATOR_STATE, OBSERVER_FRICTION};
use pneuservo_interfaces::{EstimatorState, ObserverFriction, Role, Topic};
use pneuservo_runtime::convert::{EstimatorStateExt, FromCore};
use pneuservo_runtime::stage::{Cycle, Never, Skip, Stage, StepOutput};

#[derive(Debug)]
pub struct ObserverStage {
    params: Params,
    compensator: Compensator,
    /// The config it runs, when it follows the live changes.
    config: Option<Config>,
}

impl ObserverStage {
    pub fn new(params: &Params) -> ObserverStage {
        ObserverStage { params: params.clone(), compensator: Compensator::new(params), config: None }
    }

    /// The stage following the live changes of `config` (what `params` were resolved from).
    pub fn following(mut self, config: &Config) -> ObserverStage {
        self.config = Some(config.clone());
        self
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

    fn live_config(&self) -> Option<&Config> {
        self.config.as_ref()
    }

    fn retune(&mut self, config: &Config, params: &Params, seq: u64) {
        tracing::info!(seq, kind = ?params.controller.kind, tau_z_per_s = params.tau_z_per_s, "observer retuned");
        self.compensator = self.compensator.retuned(params);
        self.params = params.clone();
        self.config = Some(config.clone());
    }

    fn started(&self, domain: &str) {
        tracing::info!(kind = ?self.params.controller.kind, tau_z_per_s = self.params.tau_z_per_s, domain, "observer up");
    }
}

#[cfg(test)]
mod tests;
