//! Recursive least squares with exponential forgetting and a capped covariance: the fit behind
//! the online mass ([`crate::estimation::mass_estimate`]) and friction-scale
//! ([`crate::estimation::friction_scale`]) estimates.

use nalgebra::{SMatrix, SVector};

/// θ and the inverse information P of y ≈ xᵀθ.
#[derive(Debug, Clone, PartialEq)]
pub struct ForgettingLeastSquares<const N: usize> {
    theta: SVector<f64, N>,
    covariance: SMatrix<f64, N, N>,
    forgetting: f64,
    max_trace: f64,
}

impl<const N: usize> ForgettingLeastSquares<N> {
    /// θ = 0 with a prior of `prior_information` per regressor (in the units of x²: the weight of
    /// one update with a regressor of that square); a memory of `memory_s` at one update per
    /// `period_s`.
    pub fn new(prior_information: f64, memory_s: f64, period_s: f64) -> ForgettingLeastSquares<N> {
        let prior = SMatrix::<f64, N, N>::identity() / prior_information;
        ForgettingLeastSquares { theta: SVector::zeros(), max_trace: prior.trace(), covariance: prior, forgetting: (-period_s / memory_s).exp() }
    }

    pub fn theta(&self) -> &SVector<f64, N> {
        &self.theta
    }

    /// One update on the regressors `x` and the measurement `y`. A step that would make θ or P
    /// non-finite changes nothing.
    pub fn update(&mut self, x: &SVector<f64, N>, y: f64) {
        let px = self.covariance * x;
        let gain = px / (self.forgetting + x.dot(&px));
        let theta = self.theta + gain * (y - x.dot(&self.theta));
        let mut covariance = (self.covariance - gain * px.transpose()) / self.forgetting;
        // Forgetting inflates P along a direction the regressors do not excite (a long stretch of
        // one sign of v); kept at the prior's size, the fit cannot wind up.
        let trace = covariance.trace();
        if trace > self.max_trace {
            covariance *= self.max_trace / trace;
        }
        // The fit itself is not projected: clamping one parameter of a least-squares fit lets the
        // others wind up to make up for it. The callers project what they read.
        if theta.iter().chain(covariance.iter()).all(|v| v.is_finite()) {
            self.theta = theta;
            self.covariance = covariance;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn it_fits_a_line_and_ignores_a_non_finite_measurement() {
        let mut fit = ForgettingLeastSquares::<2>::new(1e-3, 5.0, 1e-3);
        for k in 0..5_000 {
            let x = (k as f64 * 0.01).sin();
            fit.update(&Vector2::new(x, 1.0), 3.0 * x - 0.5);
        }
        fit.update(&Vector2::new(1.0, 1.0), f64::NAN);
        assert!((fit.theta()[0] - 3.0).abs() < 1e-6 && (fit.theta()[1] + 0.5).abs() < 1e-6, "{}", fit.theta());
    }
}
