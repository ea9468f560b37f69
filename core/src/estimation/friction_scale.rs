//! Online estimate of the friction's scale θ̂_F (`controller.adapt_friction`): how much stronger
//! or weaker the plant's break-away and Coulomb friction are than the model's.
//!
//! Why: the Kalman filter's d̂ carries whatever its friction model misses, but through the
//! filter's lag, and the observer that compensates friction runs the model's F_st and F_cl: at
//! every reversal and break-away the compensation of a friction ×2 is late by that lag, and a
//! friction ×0.5 is overcompensated at break-away. So the model's static map is scaled by θ̂_F
//! in both the filter's and the observer's LuGre model (the presliding stiffness σ0 and the
//! viscous σ2 are kept: a scale of F_st and F_cl is what wear, temperature and a new seal do).
//!
//! θ̂_F − 1 is fitted by forgetting least squares: what the unscaled model misses, d̂ plus the
//! scaled model's difference to it (both through d̂'s lag), against the unscaled model's non-viscous friction
//! through the same lag, and a constant (the rod's atmosphere force, a load). Against noise and
//! drift: no update within [`MIN_SPEED_M_S`] of a reversal (the presliding and Stribeck transients
//! are not a scale), a prior worth [`PRIOR_S`] of data, a memory of [`MEMORY_S`], the covariance
//! kept at the prior's size, and
//! θ̂_F projected onto the box's friction range where it is read.

use nalgebra::Vector2;

use crate::estimation::forgetting_least_squares::ForgettingLeastSquares;

pub use crate::estimation::kalman::DISTURBANCE_LAG_S as LAG_S;
/// Below this estimated speed a cycle changes nothing, m/s (three Stribeck velocities).
pub const MIN_SPEED_M_S: f64 = 0.03;
/// The fit's memory, s.
pub const MEMORY_S: f64 = 5.0;
/// The model's scale is worth this long a stretch of a Coulomb-sized regressor, s: the approach
/// from rest at the start of a run (saturated valves, d̂ settling) cannot move it far.
const PRIOR_S: f64 = 0.5;
/// The regressor's size for the prior, N (about F_cl).
const PRIOR_FORCE_N: f64 = 6.0;

#[derive(Debug, Clone, PartialEq)]
pub struct FrictionScaleEstimator {
    range: [f64; 2],
    /// e^(−Ts / LAG_S): how much of d̂'s lag is left after a period.
    lag: f64,
    lagged_model_n: f64,
    lagged_correction_n: f64,
    /// θ = [θ_F − 1, θ_0].
    fit: ForgettingLeastSquares<2>,
}

impl FrictionScaleEstimator {
    /// `range`: where θ̂_F may go (the box's friction range).
    pub fn new(range: [f64; 2], period_s: f64) -> FrictionScaleEstimator {
        FrictionScaleEstimator {
            range,
            lag: (-period_s / LAG_S).exp(),
            lagged_model_n: 0.0,
            lagged_correction_n: 0.0,
            fit: ForgettingLeastSquares::new(PRIOR_S / period_s * PRIOR_FORCE_N * PRIOR_FORCE_N, MEMORY_S, period_s),
        }
    }

    /// θ̂_F.
    pub fn scale(&self) -> f64 {
        (1.0 + self.fit.theta()[0]).clamp(self.range[0], self.range[1])
    }

    /// One cycle on the estimated velocity, the unscaled and the scaled model's friction at it,
    /// and the filter's d̂ (which ran with the scaled model).
    pub fn step(&mut self, velocity_hat_m_s: f64, model_friction_n: f64, scaled_friction_n: f64, disturbance_hat_n: f64) -> f64 {
        if ![velocity_hat_m_s, model_friction_n, scaled_friction_n, disturbance_hat_n].iter().all(|v| v.is_finite()) {
            return self.scale();
        }
        let lag = self.lag;
        self.lagged_model_n = lag * self.lagged_model_n + (1.0 - lag) * model_friction_n;
        self.lagged_correction_n = lag * self.lagged_correction_n + (1.0 - lag) * (scaled_friction_n - model_friction_n);
        if velocity_hat_m_s.abs() < MIN_SPEED_M_S {
            return self.scale();
        }
        self.fit.update(&Vector2::new(self.lagged_model_n, 1.0), disturbance_hat_n + self.lagged_correction_n);
        self.scale()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 0.5 Hz sine's Coulomb friction of a plant `scale` × the model's, seen through d̂'s lag,
    /// with the filter's model scaled as the estimate goes (as the estimator runs it).
    fn fit(scale: f64) -> f64 {
        let ts = 1.16e-3;
        let mut est = FrictionScaleEstimator::new([0.5, 2.0], ts);
        let w = std::f64::consts::PI;
        let lag = (-ts / LAG_S).exp();
        let mut d_hat = 0.0;
        for k in 0..30_000 {
            let v = 0.1 * w * (w * k as f64 * ts).cos();
            let model_n = 6.0 * v.signum();
            let scaled_n = est.scale() * model_n;
            // d̂ = what the scaled model misses, through the filter's lag, plus a constant load.
            d_hat = lag * d_hat + (1.0 - lag) * ((scale * model_n - scaled_n) + 1.5);
            est.step(v, model_n, scaled_n, d_hat);
        }
        est.scale()
    }

    #[test]
    fn it_finds_a_stronger_and_a_weaker_friction() {
        for scale in [2.0, 1.3, 1.0, 0.6] {
            let got = fit(scale);
            assert!((got / scale - 1.0).abs() < 0.03, "x{scale}: {got}");
        }
    }

    #[test]
    fn at_rest_or_on_bad_input_it_keeps_the_model_and_reads_within_the_box() {
        let mut est = FrictionScaleEstimator::new([0.5, 2.0], 1e-3);
        for _ in 0..10_000 {
            est.step(0.001, 25.0, 25.0, 12.0);
        }
        assert_eq!(est.scale(), 1.0);
        assert_eq!(est.step(f64::NAN, 1.0, 1.0, 1.0), 1.0);
        for k in 0..20_000 {
            // Friction five times the model's: read as the box's upper end.
            let sign = if (k / 1000) % 2 == 0 { 1.0 } else { -1.0 };
            est.step(0.2 * sign, 5.0 * sign, est.scale() * 5.0 * sign, 20.0 * sign);
        }
        assert_eq!(est.scale(), 2.0, "projected onto the box");
    }
}
