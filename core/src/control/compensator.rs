//! The friction compensator's stage of a cycle, shared by the offline loop and the observer
//! service: the LuGre observer for `controller.kind = "lugre"`, nothing for `mss`.

use crate::config::ControllerKind;
use crate::control::position_surface_m;
use crate::estimation::estimator::StateEstimate;
use crate::model::friction::{FrictionEstimate, LugreModel, LugreObserver};
use crate::config::params::Params;
use crate::trajectory::ReferenceSample;

/// The friction compensator's part of a cycle: the observer for `lugre`, nothing for `mss`.
#[derive(Debug, Clone, PartialEq)]
pub enum Compensator {
    None,
    /// The observer, with the model its static map is scaled from and the scale in force.
    Lugre { observer: LugreObserver, model: LugreModel, scale: f64 },
}

impl Compensator {
    pub fn new(params: &Params) -> Compensator {
        match params.controller.kind {
            ControllerKind::Mss => Compensator::None,
            ControllerKind::Lugre => Compensator::Lugre {
                observer: LugreObserver::new(params.friction, params.tau_z_per_s).with_bound(params.observer.friction_bound_n),
                model: params.friction,
                scale: 1.0,
            },
        }
    }

    /// The compensator of `params` (a live change), keeping the observer's state ŵ when both
    /// run the observer: a new τz or bound acts on what was learnt, so F̂ does not jump.
    pub fn retuned(&self, params: &Params) -> Compensator {
        match (self, Compensator::new(params)) {
            (Compensator::Lugre { observer: old, .. }, Compensator::Lugre { observer, model, scale }) => {
                Compensator::Lugre { observer: observer.with_bristle_hat_m(old.bristle_hat_m()), model, scale }
            }
            (_, new) => new,
        }
    }

    pub fn step(&mut self, estimate: &StateEstimate, reference: &ReferenceSample, ts_s: f64) -> FrictionEstimate {
        match self {
            Compensator::None => FrictionEstimate::default(),
            Compensator::Lugre { observer, model, scale } => {
                // θ̂_F from the estimator scales the static map; ŵ is kept, so F̂ does not jump.
                let wanted = estimate.friction_scale_hat;
                // A sample without the field (zero) or a damaged one keeps the scale in force.
                if wanted != *scale && wanted.is_finite() && wanted > 0.0 {
                    *scale = wanted;
                    observer.set_model(model.with_static_map_scaled(wanted));
                }
                observer.step(estimate.x2_m_s, position_surface_m(estimate.x1_m, reference), ts_s)
            }
        }
    }
}
