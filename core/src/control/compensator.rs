//! The friction compensator's stage of a cycle, shared by the offline loop and the observer
//! service: the LuGre observer for `controller.kind = "lugre"`, nothing for `mss`.

use crate::config::ControllerKind;
use crate::control::position_surface_m;
use crate::estimation::estimator::StateEstimate;
use crate::model::friction::{FrictionEstimate, LugreObserver};
use crate::config::params::Params;
use crate::trajectory::ReferenceSample;

/// The friction compensator's part of a cycle: the observer for `lugre`, nothing for `mss`.
#[derive(Debug, Clone, PartialEq)]
pub enum Compensator {
    None,
    Lugre(LugreObserver),
}

impl Compensator {
    pub fn new(params: &Params) -> Compensator {
        match params.controller.kind {
            ControllerKind::Mss => Compensator::None,
            ControllerKind::Lugre => Compensator::Lugre(
                LugreObserver::new(params.friction, params.tau_z_per_s).with_bound(params.observer.friction_bound_n),
            ),
        }
    }

    pub fn step(&mut self, estimate: &StateEstimate, reference: &ReferenceSample, ts_s: f64) -> FrictionEstimate {
        match self {
            Compensator::None => FrictionEstimate::default(),
            Compensator::Lugre(observer) => {
                observer.step(estimate.x2_m_s, position_surface_m(estimate.x1_m, reference), ts_s)
            }
        }
    }
}
