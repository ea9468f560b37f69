//! The velocity the LuGre observer runs on (`observer.velocity`): the estimate (the paper's
//! x2), the reference's, a blend that takes the reference's where the two agree (as Yao's
//! desired-compensation adaptive robust control evaluates its regressor on the desired
//! trajectory), or, auto's default, the reference's only where the map's Stribeck part is spent
//! at both velocities (`beyond_stribeck`). The estimate carries the Kalman filter's velocity
//! noise (about 3 mm/s RMS on the rig stand-in, against the map's Stribeck velocities); the
//! reference has none, but it is not what the piston does when the piston lags, and within the
//! Stribeck part, where the map is steep, that difference is worth more than the noise.

pub use crate::config::params::ObserverVelocity;
use crate::model::friction::{LugreModel, StribeckShape};

/// The velocity `weight` of the way from the estimate to the reference's, m/s (the estimate
/// itself, to the bit, where the weight's share rounds away).
pub fn weighted_m_s(estimate_m_s: f64, desired_m_s: f64, weight: f64) -> f64 {
    estimate_m_s + weight * (desired_m_s - estimate_m_s)
}

impl ObserverVelocity {
    /// How much of the reference's velocity [`Self::velocity_m_s`] takes, 0 (the estimate) to 1
    /// (the reference's): where it is below 1 the map is steep, and a compensator that has the
    /// bristle-state filter's friction takes that instead, by the rest.
    pub fn desired_weight(self, estimate_m_s: f64, desired_m_s: f64, model: &LugreModel) -> f64 {
        self.desired_weight_and_shapes(estimate_m_s, desired_m_s, model, None).0
    }

    /// [`Self::desired_weight`], with the Stribeck shapes it evaluated at the estimate and at the
    /// reference's velocity, in that order (`beyond_stribeck` only): an observer whose velocity
    /// is one of the two to the bit need not evaluate its curve again. `known_at_estimate`: the
    /// model's shape at the estimate, where the caller has it.
    pub fn desired_weight_and_shapes(
        self,
        estimate_m_s: f64,
        desired_m_s: f64,
        model: &LugreModel,
        known_at_estimate: Option<StribeckShape>,
    ) -> (f64, Option<[StribeckShape; 2]>) {
        match self {
            ObserverVelocity::BeyondStribeck { force_n } => {
                if estimate_m_s * desired_m_s <= 0.0 {
                    return (0.0, None);
                }
                let at_estimate = known_at_estimate.unwrap_or_else(|| model.stribeck_shape(estimate_m_s));
                let shapes = [at_estimate, model.stribeck_shape(desired_m_s)];
                let stribeck_n = |v: f64, shape: StribeckShape| model.stribeck_from_shape(v, shape).0 - model.set(v).coulomb_force_n;
                ((-(stribeck_n(desired_m_s, shapes[1]) + stribeck_n(estimate_m_s, shapes[0])) / force_n).exp(), Some(shapes))
            }
            ObserverVelocity::Estimate => (0.0, None),
            ObserverVelocity::Desired => (1.0, None),
            ObserverVelocity::Blend { band_m_s } => {
                let e = estimate_m_s - desired_m_s;
                (band_m_s * band_m_s / (e * e + band_m_s * band_m_s), None)
            }
        }
    }

    /// The velocity of this cycle, m/s, from the estimate and the reference's velocity, with
    /// the friction map the observer runs.
    pub fn velocity_m_s(self, estimate_m_s: f64, desired_m_s: f64, model: &LugreModel) -> f64 {
        match self {
            ObserverVelocity::BeyondStribeck { .. } => {
                // Across a reversal the two differ in sign, and the map in its steepest part.
                if estimate_m_s * desired_m_s <= 0.0 {
                    return estimate_m_s;
                }
                weighted_m_s(estimate_m_s, desired_m_s, self.desired_weight(estimate_m_s, desired_m_s, model))
            }
            ObserverVelocity::Estimate => estimate_m_s,
            ObserverVelocity::Desired => desired_m_s,
            ObserverVelocity::Blend { band_m_s } => {
                let e = estimate_m_s - desired_m_s;
                let e2 = e * e;
                desired_m_s + e * (e2 / (e2 + band_m_s * band_m_s))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blend_takes_the_reference_where_the_two_agree_and_the_estimate_where_they_do_not() {
        let m = model();
        let blend = ObserverVelocity::Blend { band_m_s: 0.001 };
        // |e| = b / 10: within 1 % of b of the reference.
        let near = blend.velocity_m_s(0.0501, 0.05, &m);
        assert!((near - 0.05).abs() < 1e-6, "{near}");
        // |e| = 100 b: off the estimate by about b²/|e|.
        let far = blend.velocity_m_s(-0.05, 0.05, &m);
        assert!((far + 0.05).abs() < 1.01 * 0.001 * 0.001 / 0.1, "{far}");
        // |e| = b: half-way.
        assert!((blend.velocity_m_s(0.051, 0.05, &m) - 0.0505).abs() < 1e-12);
        assert_eq!(ObserverVelocity::Estimate.velocity_m_s(0.2, 0.1, &m), 0.2);
        assert_eq!(ObserverVelocity::Desired.velocity_m_s(0.2, 0.1, &m), 0.1);
    }

    #[test]
    fn a_non_finite_estimate_is_not_hidden_by_the_blend() {
        // The observer resets its state on a non-finite input; the blends must pass it on.
        let m = model();
        assert!(!ObserverVelocity::Blend { band_m_s: 0.001 }.velocity_m_s(f64::NAN, 0.05, &m).is_finite());
        assert!(!ObserverVelocity::BeyondStribeck { force_n: 0.2 }.velocity_m_s(f64::NAN, 0.05, &m).is_finite());
    }

    #[test]
    fn beyond_stribeck_takes_the_reference_only_where_the_map_is_flat_at_both() {
        let m = model();
        let v = ObserverVelocity::BeyondStribeck { force_n: 0.2 };
        // Fast, same direction: the map's Stribeck part is nil at both, the reference wins.
        assert!((v.velocity_m_s(0.31, 0.30, &m) - 0.30).abs() < 1e-9);
        // Slow (5 mm/s, under v_s): the estimate.
        assert!((v.velocity_m_s(0.004, 0.005, &m) - 0.004).abs() < 1e-6);
        // A reversal: the estimate, whatever the speeds.
        assert_eq!(v.velocity_m_s(-0.3, 0.3, &m), -0.3);
        // The retract side's long tail (n = 1.2, v_s = 15 mm/s): still mostly the estimate at 40 mm/s.
        let at_40 = v.velocity_m_s(-0.041, -0.040, &m);
        assert!((at_40 + 0.041).abs() < 0.5e-3, "{at_40}");
    }

    fn model() -> LugreModel {
        crate::config::params::Params::designed(&crate::config::Config::default()).expect("defaults").friction
    }
}
