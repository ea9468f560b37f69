//! The friction compensator's stage of a cycle, shared by the offline loop and the observer
//! service: the LuGre observer for `controller.kind = "lugre"`, nothing for `mss`.

use crate::config::ControllerKind;
use crate::control::observer_velocity::ObserverVelocity;
use crate::control::position_surface_m;
use crate::estimation::estimator::StateEstimate;
use crate::model::friction::{FrictionEstimate, LugreModel, LugreObserver};
use crate::config::params::Params;
use crate::trajectory::ReferenceSample;

/// The friction compensator's part of a cycle: the observer for `lugre`, nothing for `mss`.
#[derive(Debug, Clone, PartialEq)]
pub enum Compensator {
    None,
    /// The observer, with the model its static map is scaled from, the scale in force and the
    /// velocity it runs on.
    Lugre { observer: LugreObserver, model: LugreModel, scale: f64, velocity: ObserverVelocity },
}

impl Compensator {
    pub fn new(params: &Params) -> Compensator {
        match params.controller.kind {
            ControllerKind::Mss => Compensator::None,
            ControllerKind::Lugre => Compensator::Lugre {
                observer: LugreObserver::new(params.friction, params.tau_z_per_s).with_bound(params.observer.friction_bound_n),
                model: params.friction,
                scale: 1.0,
                velocity: params.observer.velocity,
            },
        }
    }

    /// The compensator of `params` (a live change), keeping the observer's state ŵ when both
    /// run the observer: a new τz or bound acts on what was learnt, so F̂ does not jump.
    pub fn retuned(&self, params: &Params) -> Compensator {
        match (self, Compensator::new(params)) {
            (Compensator::Lugre { observer: old, .. }, Compensator::Lugre { observer, model, scale, velocity }) => {
                Compensator::Lugre { observer: observer.with_bristle_hat_m(old.bristle_hat_m()), model, scale, velocity }
            }
            (_, new) => new,
        }
    }

    pub fn step(&mut self, estimate: &StateEstimate, reference: &ReferenceSample, ts_s: f64) -> FrictionEstimate {
        match self {
            Compensator::None => FrictionEstimate::default(),
            Compensator::Lugre { observer, model, scale, velocity } => {
                // θ̂_F from the estimator scales the static map; ŵ is kept, so F̂ does not jump.
                let wanted = estimate.friction_scale_hat;
                // A sample without the field (zero) or a damaged one keeps the scale in force.
                if wanted != *scale && wanted.is_finite() && wanted > 0.0 {
                    *scale = wanted;
                    observer.set_model(model.with_static_map_scaled(wanted));
                }
                let v_m_s = velocity.velocity_m_s(estimate.x2_m_s, reference.v_m_s, observer.model());
                observer.step(v_m_s, position_surface_m(estimate.x1_m, reference), ts_s)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn compensator(sets: &[&str]) -> (Compensator, Params) {
        let config = Config::default().with_overrides(&sets.iter().map(|s| s.to_string()).collect::<Vec<_>>()).expect("overrides");
        let params = Params::designed(&config).expect("valid");
        (Compensator::new(&params), params)
    }

    #[test]
    fn the_observer_runs_on_the_velocity_observer_velocity_names() {
        let estimate = StateEstimate { x1_m: 0.1, x2_m_s: 0.002, ..StateEstimate::default() };
        let reference = ReferenceSample { x_m: 0.1, v_m_s: 0.05, a_m_s2: 0.0, j_m_s3: 0.0 };
        let friction_at = |sets: &[&str]| {
            let (mut c, _) = compensator(sets);
            (0..50).map(|_| c.step(&estimate, &reference, 1e-3).friction_hat_n).last().expect("steps")
        };
        let alone = |v: f64| {
            let (_, p) = compensator(&["controller.kind=lugre"]);
            let mut o = LugreObserver::new(p.friction, p.tau_z_per_s).with_bound(p.observer.friction_bound_n);
            (0..50).map(|_| o.step(v, 0.0, 1e-3).friction_hat_n).last().expect("steps")
        };
        assert_eq!(friction_at(&["controller.kind=lugre", "observer.velocity=estimate"]), alone(0.002));
        // auto's default: at 2 mm/s the map is steep, so the estimate.
        assert_eq!(compensator(&["controller.kind=lugre"]).1.observer.velocity, ObserverVelocity::BeyondStribeck { force_n: 0.05 });
        assert_eq!(friction_at(&["controller.kind=lugre"]), alone(0.002));
        assert_eq!(friction_at(&["controller.kind=lugre", "observer.velocity=desired"]), alone(0.05));
        // e = -48 mm/s, 48 times the band: the blend is all but the estimate.
        let blend = friction_at(&["controller.kind=lugre", "observer.velocity=blend", "observer.velocity_blend_m_s=0.001"]);
        assert!((blend - alone(0.002)).abs() < 0.05 * (alone(0.05) - alone(0.002)).abs(), "{blend}");
    }

    #[test]
    fn a_blend_band_that_is_not_positive_is_refused_by_name() {
        let config = Config::default().with_overrides(&["observer.velocity=blend".to_string(), "observer.velocity_blend_m_s=0".to_string()]).expect("types");
        let err = Params::new(&config).expect_err("zero band");
        assert!(err.to_string().contains("observer.velocity_blend_m_s"), "{err}");
    }
}
