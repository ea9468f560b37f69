//! The friction compensator's stage of a cycle, shared by the offline loop and the observer
//! service: the LuGre observer for `controller.kind = "lugre"`, nothing for `mss`.
//!
//! With `estimator.kalman_bristle_state` the estimator's filter carries the bristle state, and
//! its friction (in the state estimate, and so in the state sample) is what the compensator
//! takes wherever the observer would run on x̂2 (the Stribeck part of the map; the observer on
//! ẋ1d beyond it). A restarted observer stage has nothing of it to rebuild: the filter's state
//! lives in the estimator.

use crate::config::ControllerKind;
use crate::control::observer_velocity::{weighted_m_s, ObserverVelocity};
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
    /// velocity it runs on; `filter_shares_shape`: the estimator's bristle-state filter runs a
    /// model of the same Stribeck shape, so the shape it evaluated at v̂ is this model's too.
    Lugre { observer: LugreObserver, model: LugreModel, scale: f64, velocity: ObserverVelocity, filter_shares_shape: bool },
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
                filter_shares_shape: params.estimator.kalman_friction.is_some_and(|f| f.model.same_stribeck_shape(&params.friction)),
            },
        }
    }

    /// The compensator of `params` (a live change), keeping the observer's state ŵ when both
    /// run the observer: a new τz or bound acts on what was learnt, so F̂ does not jump.
    pub fn retuned(&self, params: &Params) -> Compensator {
        match (self, Compensator::new(params)) {
            (Compensator::Lugre { observer: old, .. }, Compensator::Lugre { observer, model, scale, velocity, filter_shares_shape }) => {
                Compensator::Lugre { observer: observer.with_bristle_hat_m(old.bristle_hat_m()), model, scale, velocity, filter_shares_shape }
            }
            (_, new) => new,
        }
    }

    pub fn step(&mut self, estimate: &StateEstimate, reference: &ReferenceSample, ts_s: f64) -> FrictionEstimate {
        match self {
            Compensator::None => FrictionEstimate::default(),
            Compensator::Lugre { observer, model, scale, velocity, filter_shares_shape } => {
                // θ̂_F from the estimator scales the static map; ŵ is kept, so F̂ does not jump.
                let wanted = estimate.friction_scale_hat;
                // A sample without the field (zero) or a damaged one keeps the scale in force.
                if wanted != *scale && wanted.is_finite() && wanted > 0.0 {
                    *scale = wanted;
                    observer.set_model(model.with_static_map_scaled(wanted));
                }
                let s1_m = position_surface_m(estimate.x1_m, reference);
                let Some(filtered) = estimate.filter_friction else {
                    let v_m_s = velocity.velocity_m_s(estimate.x2_m_s, reference.v_m_s, observer.model());
                    return observer.step(v_m_s, s1_m, ts_s);
                };
                // The weight once (two evaluations of the map), the observer's velocity from it.
                let known_at_estimate = filtered.shape_at_velocity.filter(|_| *filter_shares_shape);
                let (weight, shapes) = velocity.desired_weight_and_shapes(estimate.x2_m_s, reference.v_m_s, observer.model(), known_at_estimate);
                let observer_m_s = weighted_m_s(estimate.x2_m_s, reference.v_m_s, weight);
                // A weight that rounds away (slow, or fast beyond the Stribeck part: about half
                // the cycles of a sine) leaves one of the two velocities, whose curve is known.
                let known = shapes.and_then(|[at_estimate, at_desired]| {
                    if observer_m_s == estimate.x2_m_s {
                        Some(at_estimate)
                    } else {
                        (observer_m_s == reference.v_m_s).then_some(at_desired)
                    }
                });
                let observed = match known {
                    Some(shape) => observer.step_with_shape(observer_m_s, s1_m, ts_s, shape),
                    None => observer.step(observer_m_s, s1_m, ts_s),
                };
                let mix = |observed: f64, filtered: f64| weight * observed + (1.0 - weight) * filtered;
                // Both parts are within the observer's bound, and so is their mix; a NaN weight
                // (a non-finite velocity) must not reach the law either.
                let friction_hat_n = mix(observed.friction_hat_n, filtered.friction_n);
                FrictionEstimate {
                    friction_hat_n: if friction_hat_n.is_finite() { friction_hat_n } else { observed.friction_hat_n },
                    bristle_hat_m: mix(observed.bristle_hat_m, filtered.bristle_m),
                    bristle_rate_hat_m_s: mix(observed.bristle_rate_hat_m_s, filtered.bristle_rate_m_s),
                    stribeck_n: observed.stribeck_n,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::estimation::estimator::FilterFriction;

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
    fn the_filters_friction_is_taken_where_the_map_is_steep_and_the_observer_beyond() {
        let (_, p) = compensator(&["controller.kind=lugre", "sensors.profile=rig", "estimator.kalman_bristle_state=true"]);
        let filtered = FilterFriction { friction_n: 17.0, bristle_m: 2e-5, bristle_rate_m_s: 1e-4, shape_at_velocity: None };
        let at = |x2_m_s: f64, v_ref_m_s: f64, filter: Option<FilterFriction>| {
            let mut c = Compensator::new(&p);
            let estimate = StateEstimate { x1_m: 0.1, x2_m_s, filter_friction: filter, ..StateEstimate::default() };
            let reference = ReferenceSample { x_m: 0.1, v_m_s: v_ref_m_s, a_m_s2: 0.0, j_m_s3: 0.0 };
            c.step(&estimate, &reference, p.period.s).friction_hat_n
        };
        // A slow creep: the map is steep, the observer's weight is 0 and F̂ is the filter's.
        assert_eq!(at(0.002, 0.002, Some(filtered)), 17.0);
        // A fast pass: the observer on ẋ1d alone, as without the filter.
        assert_eq!(at(0.3, 0.3, Some(filtered)), at(0.3, 0.3, None));
        assert_ne!(at(0.3, 0.3, None), 17.0);
    }

    #[test]
    fn the_bristle_state_without_the_friction_model_is_refused_by_name() {
        let sets = ["estimator.kalman_bristle_state=true", "estimator.kalman_friction_model=false"].map(String::from);
        let config = Config::default().with_overrides(&sets).expect("types");
        let err = Params::new(&config).expect_err("no friction model");
        assert!(err.to_string().contains("estimator.kalman_bristle_state"), "{err}");
    }

    #[test]
    fn a_blend_band_that_is_not_positive_is_refused_by_name() {
        let config = Config::default().with_overrides(&["observer.velocity=blend".to_string(), "observer.velocity_blend_m_s=0".to_string()]).expect("types");
        let err = Params::new(&config).expect_err("zero band");
        assert!(err.to_string().contains("observer.velocity_blend_m_s"), "{err}");
    }
}
