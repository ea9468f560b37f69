//! Online estimate of the moving mass M̂ (`controller.adapt_mass`): the law's M in x3d = M ẋ2d + ...
//! and in ẋ3d's known part.
//!
//! Why: the velocity loop's feedforward is designed with the model's mass, and a payload of ×5 or
//! more turns the delay-limited loop into a 3 Hz limit cycle (docs/delay-aware-design.md). The
//! Kalman filter, which runs M v̇ = x3 − d with the model's M, already measures the error: its d̂
//! holds (M − M_model) a besides the friction it does not model. So d̂ is fitted by forgetting
//! recursive least squares on three regressors of the reference, which is noise-free:
//! d̂ ≈ θ_a â + θ_f sign(v_ref) + θ_0, with â the reference acceleration through the lag d̂ has
//! (a first-order low-pass of [`LAG_S`]). M̂ = M_model + θ_a. Over a sine, a and sign(v) are
//! orthogonal, so the friction error does not leak into the mass. Against noise and drift: no
//! update while |â| is below [`MIN_ACCEL_M_S2`] (a dead zone: a hold or a slow move says nothing
//! of the mass), a memory of [`MEMORY_S`], and M̂ projected onto `[design.uncertainty]`'s mass range where the law reads it.

use nalgebra::Vector3;

use crate::estimation::forgetting_least_squares::ForgettingLeastSquares;

pub use crate::estimation::kalman::DISTURBANCE_LAG_S as LAG_S;
/// Below this reference acceleration a cycle changes nothing, m/s².
pub const MIN_ACCEL_M_S2: f64 = 0.3;
/// Below this reference speed a cycle changes nothing, m/s (three Stribeck velocities).
pub const MIN_SPEED_M_S: f64 = 0.03;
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
    lagged_accel_m_s2: f64,
    lagged_sign: f64,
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
            lagged_accel_m_s2: 0.0,
            lagged_sign: 0.0,
            last_velocity_m_s: None,
            fit: ForgettingLeastSquares::new(PRIOR_INFORMATION * period_s, MEMORY_S, period_s),
        }
    }

    /// M̂, kg.
    pub fn mass_kg(&self) -> f64 {
        (self.model_mass_kg + self.fit.theta()[0]).clamp(self.range_kg[0], self.range_kg[1])
    }

    /// One cycle on the estimated velocity, the reference's velocity and the Kalman filter's d̂.
    pub fn step(&mut self, velocity_hat_m_s: f64, reference_velocity_m_s: f64, disturbance_hat_n: f64) -> f64 {
        if !(velocity_hat_m_s.is_finite() && reference_velocity_m_s.is_finite() && disturbance_hat_n.is_finite()) {
            return self.mass_kg();
        }
        let accel_m_s2 = self.last_velocity_m_s.map_or(0.0, |last| (velocity_hat_m_s - last) / self.period_s);
        self.last_velocity_m_s = Some(velocity_hat_m_s);
        let lag = (-self.period_s / LAG_S).exp();
        self.lagged_accel_m_s2 = lag * self.lagged_accel_m_s2 + (1.0 - lag) * accel_m_s2;
        let sign = if reference_velocity_m_s == 0.0 { 0.0 } else { reference_velocity_m_s.signum() };
        self.lagged_sign = lag * self.lagged_sign + (1.0 - lag) * sign;
        // Near a reversal the friction's own transient (Stribeck, presliding) is in d̂ and in
        // phase with the acceleration: those cycles would read friction as mass.
        if self.lagged_accel_m_s2.abs() < MIN_ACCEL_M_S2 || reference_velocity_m_s.abs() < MIN_SPEED_M_S {
            return self.mass_kg();
        }
        self.fit.update(&Vector3::new(self.lagged_accel_m_s2, self.lagged_sign, 1.0), disturbance_hat_n);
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
            est.step(v, v, lagged);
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

    #[test]
    fn at_rest_it_keeps_the_model_and_bad_input_changes_nothing() {
        let mut est = MassEstimator::new(0.5, [0.25, 5.0], 1e-3);
        for _ in 0..10_000 {
            est.step(0.0, 0.0, 12.0);
        }
        assert_eq!(est.mass_kg(), 0.5);
        assert_eq!(est.step(f64::NAN, 0.0, 1.0), 0.5);
    }
}
