//! Online estimate of the moving mass M̂ (`controller.adapt_mass`): the Kalman filter's M and the
//! law's (x3d = M ẋ2d + ..., and ẋ3d's known part).
//!
//! Why: the velocity loop's feedforward is designed with the model's mass, and a payload of ×5 or
//! more turns the delay-limited loop into a 3 Hz limit cycle (docs/delay-aware-design.md); a
//! Kalman filter that keeps the model's M then predicts ten times the acceleration the force
//! gives, and its v̂ is wrong in every transient, which the law alone cannot mend. The filter
//! measures the error: running M_f v̇ = x3 − d, its d̂ holds (M − M_f) a besides the friction it
//! does not model. So d̂ + (M_f − M_model) â, what d̂ would be with the model's mass, is fitted by
//! forgetting recursive least squares: ≈ θ_a â + θ_f sign(v_ref) + θ_0, with â the acceleration of
//! v̂, and the sign and the correction's (M_f − M_model) a, through the lag d̂ has (a first-order low-pass of [`LAG_S`]), and
//! M̂ = M_model + θ_a. Over a sine, a and sign(v) are orthogonal, so the friction error does not
//! leak into the mass. Against noise and drift: no update while |â| is below [`MIN_ACCEL_M_S2`]
//! or the reference's speed below [`MIN_SPEED_M_S`] (a hold or a slow move says nothing of the
//! mass), a memory of [`MEMORY_S`], and M̂ projected onto `[design.uncertainty]`'s mass range.
//! A reference at rest (a step: it jumps, so its velocity is 0) leaves the move to the loop: then
//! v̂ takes the reference's place, clear of the stroke's ends and above [`STEP_MIN_ACCEL_M_S2`].

use nalgebra::Vector3;

use crate::estimation::forgetting_least_squares::ForgettingLeastSquares;

pub use crate::estimation::kalman::DISTURBANCE_LAG_S as LAG_S;
/// Below this acceleration a cycle changes nothing, m/s².
pub const MIN_ACCEL_M_S2: f64 = 0.3;
/// Below this reference speed a cycle changes nothing, m/s (three Stribeck velocities).
pub const MIN_SPEED_M_S: f64 = 0.03;
/// Below this acceleration a cycle of a reference at rest changes nothing, m/s². A step's first
/// cycles above 0.3 m/s² carry d̂'s friction transient with little acceleration, and decided the
/// fit (a 10 mm step on the model: M̂ at the box's 0.25 kg); above 3 m/s² the model's steps keep
/// M̂ within 2 % and a 5 kg plant's 0.25 m step finds its mass on the first approach.
pub const STEP_MIN_ACCEL_M_S2: f64 = 3.0;
/// The fit's memory, s.
pub const MEMORY_S: f64 = 5.0;
/// The prior's weight per regressor, × the period, (m/s²)² s: about one cycle of a 1 m/s² move,
/// so the first moves outside the dead zone decide (the dead zone keeps the start's approach out).
const PRIOR_INFORMATION: f64 = 1.0;

#[derive(Debug, Clone, PartialEq)]
pub struct MassEstimator {
    model_mass_kg: f64,
    range_kg: [f64; 2],
    period_s: f64,
    /// e^(−Ts / LAG_S): how much of d̂'s lag is left after a period.
    lag: f64,
    lagged_accel_m_s2: f64,
    lagged_sign: f64,
    /// (M_f − M_model) a through d̂'s lag: what the filter's own mass took out of d̂.
    lagged_mass_force_n: f64,
    last_velocity_m_s: Option<f64>,
    /// θ = [θ_a, θ_f, θ_0].
    fit: ForgettingLeastSquares<3>,
}

impl MassEstimator {
    /// `range_kg`: where M̂ may go (the box's mass range), kg.
    pub fn new(model_mass_kg: f64, range_kg: [f64; 2], period_s: f64) -> MassEstimator {
        MassEstimator {
            model_mass_kg,
            range_kg,
            period_s,
            lag: (-period_s / LAG_S).exp(),
            lagged_accel_m_s2: 0.0,
            lagged_sign: 0.0,
            lagged_mass_force_n: 0.0,
            last_velocity_m_s: None,
            fit: ForgettingLeastSquares::new(PRIOR_INFORMATION * period_s, MEMORY_S, period_s),
        }
    }

    /// M̂, kg.
    pub fn mass_kg(&self) -> f64 {
        (self.model_mass_kg + self.fit.theta()[0]).clamp(self.range_kg[0], self.range_kg[1])
    }

    /// One cycle on the Kalman filter's v̂ and d̂, the reference's velocity, the mass
    /// `filter_mass_kg` the filter ran, and whether the piston is clear of the stroke's ends.
    pub fn step(&mut self, velocity_hat_m_s: f64, reference_velocity_m_s: f64, disturbance_hat_n: f64, filter_mass_kg: f64, clear_of_the_ends: bool) -> f64 {
        if !(velocity_hat_m_s.is_finite() && reference_velocity_m_s.is_finite() && disturbance_hat_n.is_finite() && filter_mass_kg.is_finite()) {
            return self.mass_kg();
        }
        // What moves: the reference, or the loop itself when the reference is at rest (a step);
        // near an end the stop's reaction and impact are in d̂, and they are not mass.
        let (moving_m_s, min_accel_m_s2) = match (reference_velocity_m_s != 0.0, clear_of_the_ends) {
            (true, _) => (reference_velocity_m_s, MIN_ACCEL_M_S2),
            (false, true) => (velocity_hat_m_s, STEP_MIN_ACCEL_M_S2),
            (false, false) => (0.0, STEP_MIN_ACCEL_M_S2),
        };
        let accel_m_s2 = self.last_velocity_m_s.map_or(0.0, |last| (velocity_hat_m_s - last) / self.period_s);
        self.last_velocity_m_s = Some(velocity_hat_m_s);
        let lag = self.lag;
        self.lagged_accel_m_s2 = lag * self.lagged_accel_m_s2 + (1.0 - lag) * accel_m_s2;
        let sign = if moving_m_s == 0.0 { 0.0 } else { moving_m_s.signum() };
        self.lagged_sign = lag * self.lagged_sign + (1.0 - lag) * sign;
        // d̂ takes a change of the filter's mass with its own lag: the correction takes the same.
        self.lagged_mass_force_n = lag * self.lagged_mass_force_n + (1.0 - lag) * (filter_mass_kg - self.model_mass_kg) * accel_m_s2;
        // Near a reversal the friction's own transient (Stribeck, presliding) is in d̂ and in
        // phase with the acceleration: those cycles would read friction as mass.
        // A hold or a slow move says nothing of the mass.
        if self.lagged_accel_m_s2.abs() < min_accel_m_s2 || moving_m_s.abs() < MIN_SPEED_M_S {
            return self.mass_kg();
        }
        let with_model_mass_n = disturbance_hat_n + self.lagged_mass_force_n;
        self.fit.update(&Vector3::new(self.lagged_accel_m_s2, self.lagged_sign, 1.0), with_model_mass_n);
        self.mass_kg()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// d̂ of a plant of `mass` seen by a filter of 0.5 kg on a 0.1 Hz sine, with a friction error.
    fn fit(mass: f64) -> f64 {
        let ts = 1.16e-3;
        let mut est = MassEstimator::new(0.5, [0.25, 5.0], ts);
        let w = 2.0 * std::f64::consts::PI * 0.5;
        let mut lagged = 0.0;
        for k in 0..60_000 {
            let t = k as f64 * ts;
            let (v, a) = (0.1 * w * (w * t).cos(), -0.1 * w * w * (w * t).sin());
            let lag = (-ts / LAG_S).exp();
            lagged = lag * lagged + (1.0 - lag) * ((mass - 0.5) * a + 2.0 * v.signum());
            est.step(v, v, lagged, 0.5, true);
        }
        est.mass_kg()
    }

    #[test]
    fn it_finds_a_heavier_and_a_lighter_plant() {
        for mass in [5.0, 2.5, 0.5, 0.3] {
            let got = fit(mass);
            assert!((got / mass - 1.0).abs() < 0.05, "{mass} kg: {got}");
        }
    }

    /// d̂ of a plant of `mass` over a step's approach (the reference at rest, the loop moving it:
    /// ±`accel` for 0.15 s each way, then a hold), seen by a filter of 0.5 kg, with friction.
    fn step_fit(mass: f64, accel: f64, clear_of_the_ends: bool) -> f64 {
        let ts = 1.16e-3;
        let mut est = MassEstimator::new(0.5, [0.25, 5.0], ts);
        let (mut v, mut lagged) = (0.0, 0.0);
        let lag = (-ts / LAG_S).exp();
        for k in 0..2000 {
            let t = k as f64 * ts;
            let a = if t < 0.15 { accel } else if t < 0.3 { -accel } else { 0.0 };
            v += a * ts;
            lagged = lag * lagged + (1.0 - lag) * ((mass - 0.5) * a + 3.0 * v.signum());
            est.step(v, 0.0, lagged, 0.5, clear_of_the_ends);
        }
        est.mass_kg()
    }

    #[test]
    fn a_step_s_approach_finds_the_mass_clear_of_the_ends_and_only_when_fast() {
        for mass in [5.0, 2.5] {
            let got = step_fit(mass, 10.0, true);
            assert!((got / mass - 1.0).abs() < 0.05, "{mass} kg: {got}");
        }
        // At an end the stop is in d̂: nothing is fitted there.
        assert_eq!(step_fit(5.0, 10.0, false), 0.5);
        // A slow approach (below STEP_MIN_ACCEL_M_S2) says nothing.
        assert_eq!(step_fit(5.0, 0.5 * STEP_MIN_ACCEL_M_S2, true), 0.5);
    }

    #[test]
    fn at_rest_it_keeps_the_model_and_bad_input_changes_nothing() {
        let mut est = MassEstimator::new(0.5, [0.25, 5.0], 1e-3);
        for _ in 0..10_000 {
            est.step(0.0, 0.0, 12.0, 0.5, true);
        }
        assert_eq!(est.mass_kg(), 0.5);
        assert_eq!(est.step(f64::NAN, 0.0, 1.0, 0.5, true), 0.5);
    }
}
