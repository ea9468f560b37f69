//! The law a run follows: the MSS law, and for a friction experiment with break-away ramps the
//! force loop during its tests. One step for the offline loop and the controller process alike.

use crate::control::force_loop::ForceLoop;
use crate::control::gains::MssGains;
use crate::control::{controller_for, ControlOutput, MssController};
use crate::estimation::estimator::StateEstimate;
use crate::trajectory::friction_experiment::FrictionExperiment;
use crate::model::friction::FrictionEstimate;
use crate::config::params::Params;
use crate::trajectory::{ReferenceSample, Trajectory};

#[derive(Debug, Clone, PartialEq)]
pub struct ControlLaw {
    mss: MssController,
    breakaway: Option<(FrictionExperiment, ForceLoop)>,
}

impl ControlLaw {
    pub fn gains(&self) -> &MssGains {
        self.mss.gains()
    }

    /// One step at `t_s` into the trajectory (what selects a break-away test).
    pub fn step(&mut self, t_s: f64, r: &ReferenceSample, x: &StateEstimate, friction: &FrictionEstimate) -> ControlOutput {
        if let Some((experiment, force)) = self.breakaway.as_mut() {
            force.observe(x.x1_m);
            if let Some(test) = experiment.force_test_at(t_s) {
                return force.step(&test, r, x).control;
            }
        }
        self.mss.step(r, x, friction)
    }
}

/// The law for a trajectory: MSS (gains from its bounds), with the force loop for ramps.
pub fn law_for(params: &Params, trajectory: &Trajectory) -> ControlLaw {
    let breakaway = match trajectory {
        Trajectory::Friction(e) if e.ramps.is_some() => Some((e.clone(), ForceLoop::new(&params.rig, params.controller.u_limit_v, params.period.s))),
        _ => None,
    };
    ControlLaw { mss: controller_for(params, trajectory), breakaway }
}
