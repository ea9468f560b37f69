//! One direction's F_st, v_s, n, F_cl, σ2 fitted by Levenberg-Marquardt to the steady points
//! (the static curve) and the break-away forces (the simulation of `breakaway`) together, σ0
//! and σ1 held, with standard errors from the Jacobian at the optimum. The simulation's
//! Jacobian is taken by forward differences.
//!
//! Parameters θ = [F_cl, F_st, ln v_s, ln n, σ2] (v_s and n stay positive).

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{storage::Owned, DVector, Dyn, OMatrix, Vector5, U5};

use crate::identification::breakaway::{simulated_breakaway_n, BreakawayTest};
use crate::identification::segments::FrictionPoint;
use crate::identification::stribeck_fit::{Estimate, StribeckFit, MAX_RELATIVE_STD_ERROR};
use crate::model::friction::LugreSet;

/// The assumed standard error of one measured break-away force, N (the force sensors' noise
/// at the crossing, and the crossing's timing).
pub const BREAKAWAY_SIGMA_N: f64 = 0.3;

struct Joint<'a> {
    /// |v|, |F|, σ of the steady points.
    points: Vec<(f64, f64, f64)>,
    /// The tests with their measured break-away.
    tests: Vec<(&'a BreakawayTest, f64)>,
    sigma0_n_per_m: f64,
    sigma1_n_s_per_m: f64,
    mass_kg: f64,
    theta: Vector5<f64>,
}

fn set_of(theta: &Vector5<f64>) -> LugreSet {
    LugreSet { coulomb_force_n: theta[0], static_force_n: theta[1], stribeck_velocity_m_s: theta[2].exp(), stribeck_exponent: theta[3].exp(), viscous_n_s_per_m: theta[4] }
}

impl Joint<'_> {
    fn residuals_at(&self, theta: &Vector5<f64>) -> Option<DVector<f64>> {
        let set = set_of(theta);
        let curve = |v: f64| set.coulomb_force_n + (set.static_force_n - set.coulomb_force_n) * (-(v / set.stribeck_velocity_m_s).powf(set.stribeck_exponent)).exp() + set.viscous_n_s_per_m * v;
        let points = self.points.iter().map(|(v, f, s)| (curve(*v) - f) / s);
        let tests = self.tests.iter().map(|(t, measured)| {
            // No break-away within the logged demand: as if at its end, so the fit is pushed back.
            let last = t.applied_n.last().copied().unwrap_or(0.0);
            let sim = simulated_breakaway_n(t, &set, self.sigma0_n_per_m, self.sigma1_n_s_per_m, self.mass_kg).unwrap_or(last + 1.0);
            (sim - measured) / BREAKAWAY_SIGMA_N
        });
        let r = DVector::from_iterator(self.points.len() + self.tests.len(), points.chain(tests));
        (r.iter().all(|x| x.is_finite()) && set.static_force_n > 0.0).then_some(r)
    }
}

impl LeastSquaresProblem<f64, Dyn, U5> for Joint<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, U5>;
    type ParameterStorage = Owned<f64, U5>;

    fn set_params(&mut self, x: &Vector5<f64>) {
        self.theta = *x;
    }

    fn params(&self) -> Vector5<f64> {
        self.theta
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.residuals_at(&self.theta)
    }

    fn jacobian(&self) -> Option<OMatrix<f64, Dyn, U5>> {
        let r0 = self.residuals_at(&self.theta)?;
        let mut j = OMatrix::<f64, Dyn, U5>::zeros(r0.len());
        for i in 0..5 {
            let h = if i == 2 || i == 3 { 1e-3 } else { 1e-3 * self.theta[i].abs().max(1.0) };
            let mut t = self.theta;
            t[i] += h;
            let r = self.residuals_at(&t)?;
            j.set_column(i, &((r - &r0) / h));
        }
        Some(j)
    }
}

/// The joint fit of one direction, from `start` (e.g. the steady points' own fit).
/// `wide`: from a few starts of v_s and n besides `start`'s (a first fit); else from `start` alone
/// (a refinement of a previous fit).
pub fn fit_joint(points: &[FrictionPoint], tests: &[&BreakawayTest], start: &LugreSet, wide: bool, sigma0_n_per_m: f64, sigma1_n_s_per_m: f64, mass_kg: f64) -> Result<StribeckFit, String> {
    let measured: Vec<(&BreakawayTest, f64)> = tests.iter().filter_map(|t| t.breakaway_n.map(|b| (*t, b))).collect();
    if measured.len() < 3 {
        return Err(format!("{} usable break-away tests, at least 3 needed", measured.len()));
    }
    let pts: Vec<(f64, f64, f64)> = points.iter().map(|p| (p.velocity_m_s.abs(), p.friction_n.abs(), p.friction_std_error_n)).collect();
    let dof = (pts.len() + measured.len()).saturating_sub(5).max(1) as f64;
    let mut best: Option<(f64, Vector5<f64>)> = None;
    let starts: &[(f64, f64)] = if wide { &[(1.0, start.stribeck_exponent), (0.5, 1.5), (2.0, 1.5)] } else { &[(1.0, start.stribeck_exponent)] };
    for &(vs_scale, n0) in starts {
        let theta = Vector5::new(start.coulomb_force_n, start.static_force_n, (start.stribeck_velocity_m_s * vs_scale).ln(), n0.ln(), start.viscous_n_s_per_m);
        let problem = Joint { points: pts.clone(), tests: measured.clone(), sigma0_n_per_m, sigma1_n_s_per_m, mass_kg, theta };
        let (solved, report) = LevenbergMarquardt::new().with_ftol(1e-7).with_xtol(1e-7).with_patience(30).minimize(problem);
        if report.objective_function.is_finite() && best.as_ref().is_none_or(|(o, _)| report.objective_function < *o) {
            best = Some((report.objective_function, solved.theta));
        }
    }
    let (objective, theta) = best.ok_or("the joint fit did not converge from any start")?;
    let problem = Joint { points: pts.clone(), tests: measured.clone(), sigma0_n_per_m, sigma1_n_s_per_m, mass_kg, theta };
    let j = problem.jacobian().ok_or("non-finite Jacobian at the optimum")?;
    let reduced = 2.0 * objective / dof;
    let cov = (j.transpose() * &j).try_inverse().ok_or("the parameters are not determined by these points and tests (singular normal matrix)")?;
    let se = |i: usize| (cov[(i, i)] * reduced.max(1.0)).sqrt();
    let (vs, n) = (theta[2].exp(), theta[3].exp());
    let estimate = |value: f64, std_error: f64| Estimate { value, std_error, determined: std_error.is_finite() && std_error < MAX_RELATIVE_STD_ERROR * value.abs() };
    Ok(StribeckFit {
        coulomb_force_n: estimate(theta[0], se(0)),
        static_force_n: estimate(theta[1], se(1)),
        stribeck_velocity_m_s: estimate(vs, vs * se(2)),
        stribeck_exponent: estimate(n, n * se(3)),
        viscous_n_s_per_m: estimate(theta[4], se(4)),
        reduced_chi2: reduced,
        points: pts.len() + measured.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRUTH: LugreSet = LugreSet { static_force_n: 40.0, coulomb_force_n: 8.0, stribeck_velocity_m_s: 0.02, stribeck_exponent: 1.8, viscous_n_s_per_m: 35.0 };

    #[test]
    fn exact_breakaways_and_points_give_the_parameters_back() {
        let period_s = 1e-3;
        let mut tests: Vec<BreakawayTest> = [2.0, 4.0, 8.0, 16.0, 32.0]
            .iter()
            .map(|&rate| {
                let applied_n = (0..(60.0 / rate / period_s) as usize).map(|k| rate * (k + 1) as f64 * period_s).collect();
                BreakawayTest { sign: 1.0, rate_n_s: rate, t_start_s: 0.0, applied_n, period_s, breakaway_n: None, tracking_error_n: 0.0, creep: Vec::new() }
            })
            .collect();
        for t in &mut tests {
            t.breakaway_n = simulated_breakaway_n(t, &TRUTH, 12_000.0, 0.3, 0.5);
        }
        let points: Vec<FrictionPoint> = [0.02, 0.03, 0.05, 0.08, 0.1, 0.2, 0.3]
            .iter()
            .map(|&v| {
                let f = TRUTH.coulomb_force_n + (TRUTH.static_force_n - TRUTH.coulomb_force_n) * (-(v / TRUTH.stribeck_velocity_m_s).powf(TRUTH.stribeck_exponent)).exp() + TRUTH.viscous_n_s_per_m * v;
                FrictionPoint { velocity_m_s: v, friction_n: f, friction_std_error_n: 0.05, acceleration_m_s2: 0.0, position_wobble_m: 0.0, reference_velocity_m_s: v, samples: 100, t_start_s: 0.0 }
            })
            .collect();
        let refs: Vec<&BreakawayTest> = tests.iter().collect();
        let start = LugreSet { static_force_n: 30.0, coulomb_force_n: 7.0, stribeck_velocity_m_s: 0.01, stribeck_exponent: 2.5, viscous_n_s_per_m: 30.0 };
        let fit = fit_joint(&points, &refs, &start, true, 12_000.0, 0.3, 0.5).expect("fits");
        for (e, truth) in [(fit.static_force_n, 40.0), (fit.coulomb_force_n, 8.0), (fit.stribeck_velocity_m_s, 0.02), (fit.stribeck_exponent, 1.8), (fit.viscous_n_s_per_m, 35.0)] {
            assert!((e.value / truth - 1.0).abs() < 0.01 && e.determined, "{e:?} vs {truth}: {fit:?}");
        }
    }
}
