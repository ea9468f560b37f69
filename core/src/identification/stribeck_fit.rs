//! Fitting one direction's static curve |F| = F_cl + (F_st - F_cl) exp(-(|v|/v_s)^n) + σ2 |v|
//! to the static-map points, by Levenberg-Marquardt (the `levenberg-marquardt` crate), with
//! standard errors from the weighted Jacobian at the optimum.
//!
//! Parameters: θ = [F_cl, F_st, ln v_s, ln n, σ2] (v_s and n stay positive); residuals are
//! (model - measured) / σ of each point.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{storage::Owned, DVector, Dyn, OMatrix, Vector5, U5};

use crate::model::friction::LugreSet;
use crate::identification::segments::FrictionPoint;

/// A fitted value with its standard error; `determined` false: the data did not determine it
/// and `value` is the configured one, kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub value: f64,
    pub std_error: f64,
    pub determined: bool,
}

impl Estimate {
    pub fn fitted(value: f64, std_error: f64) -> Estimate {
        Estimate { value, std_error, determined: true }
    }

    pub fn kept(value: f64) -> Estimate {
        Estimate { value, std_error: f64::NAN, determined: false }
    }
}

/// A Stribeck parameter counts as determined when its standard error is below this fraction of it.
pub const MAX_RELATIVE_STD_ERROR: f64 = 0.3;

/// One direction's fitted static parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StribeckFit {
    pub static_force_n: Estimate,
    pub coulomb_force_n: Estimate,
    pub stribeck_velocity_m_s: Estimate,
    pub stribeck_exponent: Estimate,
    pub viscous_n_s_per_m: Estimate,
    /// χ² / (points - 5).
    pub reduced_chi2: f64,
    pub points: usize,
}

impl StribeckFit {
    /// The fitted values as a LuGre set.
    pub fn set(&self) -> LugreSet {
        LugreSet {
            static_force_n: self.static_force_n.value,
            coulomb_force_n: self.coulomb_force_n.value,
            stribeck_velocity_m_s: self.stribeck_velocity_m_s.value,
            stribeck_exponent: self.stribeck_exponent.value,
            viscous_n_s_per_m: self.viscous_n_s_per_m.value,
        }
    }
}

/// Fewest points a direction needs: five parameters and some redundancy.
pub const MIN_POINTS: usize = 8;

struct Curve {
    speed_m_s: Vec<f64>,
    force_n: Vec<f64>,
    sigma_n: Vec<f64>,
    theta: Vector5<f64>,
}

fn curve_n(theta: &Vector5<f64>, v: f64) -> f64 {
    let (fc, fs, vs, n, s2) = (theta[0], theta[1], theta[2].exp(), theta[3].exp(), theta[4]);
    fc + (fs - fc) * (-(v / vs).powf(n)).exp() + s2 * v
}

impl LeastSquaresProblem<f64, Dyn, U5> for Curve {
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
        let r = DVector::from_iterator(
            self.speed_m_s.len(),
            (0..self.speed_m_s.len()).map(|i| (curve_n(&self.theta, self.speed_m_s[i]) - self.force_n[i]) / self.sigma_n[i]),
        );
        r.iter().all(|x| x.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<OMatrix<f64, Dyn, U5>> {
        let t = &self.theta;
        let (fc, fs, vs, n) = (t[0], t[1], t[2].exp(), t[3].exp());
        let mut j = OMatrix::<f64, Dyn, U5>::zeros(self.speed_m_s.len());
        for (i, &v) in self.speed_m_s.iter().enumerate() {
            let ratio = v / vs;
            let u = ratio.powf(n);
            let e = (-u).exp();
            let w = 1.0 / self.sigma_n[i];
            j[(i, 0)] = (1.0 - e) * w;
            j[(i, 1)] = e * w;
            j[(i, 2)] = (fs - fc) * e * n * u * w;
            j[(i, 3)] = -(fs - fc) * e * u * n * ratio.ln() * w;
            j[(i, 4)] = v * w;
        }
        j.iter().all(|x| x.is_finite()).then_some(j)
    }
}

/// Fits one direction's points (velocity and force of one sign; the fit uses |v|, |F|): all
/// five parameters where the points reach into the Stribeck region; where they do not (F_st,
/// v_s or n with a standard error above [`MAX_RELATIVE_STD_ERROR`] of itself, or a singular
/// fit), F_cl and σ2 alone by weighted linear least squares, keeping `current`'s F_st, v_s, n.
/// Returns why not when the points cannot determine even F_cl and σ2.
pub fn fit_stribeck(points: &[FrictionPoint], current: &LugreSet) -> Result<StribeckFit, String> {
    if points.len() < MIN_POINTS {
        return Err(format!("{} steady constant-velocity segments, at least {MIN_POINTS} needed", points.len()));
    }
    if let Ok(full) = fit_all(points) {
        let good = |e: &Estimate| e.std_error.is_finite() && e.std_error < MAX_RELATIVE_STD_ERROR * e.value.abs();
        if good(&full.static_force_n) && good(&full.stribeck_velocity_m_s) && good(&full.stribeck_exponent) {
            return Ok(full);
        }
    }
    fit_linear(points, current)
}

/// Fewest points of the F_cl, σ2 line alone.
pub const MIN_LINE_POINTS: usize = 3;

/// |F| = F_cl + σ2 |v|, weighted by 1/σ², the rest kept (the start of the joint fit).
pub fn fit_linear(points: &[FrictionPoint], current: &LugreSet) -> Result<StribeckFit, String> {
    if points.len() < MIN_LINE_POINTS {
        return Err(format!("{} steady constant-velocity segments, at least {MIN_LINE_POINTS} needed", points.len()));
    }
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in points {
        let (x, y, w) = (p.velocity_m_s.abs(), p.friction_n.abs(), p.friction_std_error_n.powi(-2));
        sw += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
    }
    let det = sw * sxx - sx * sx;
    if det.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err("all steady segments have the same speed: F_cl and σ2 are not determined".into());
    }
    let slope = (sw * sxy - sx * sy) / det;
    let intercept = (sy - slope * sx) / sw;
    let chi2: f64 = points.iter().map(|p| ((intercept + slope * p.velocity_m_s.abs() - p.friction_n.abs()) / p.friction_std_error_n).powi(2)).sum();
    let reduced = chi2 / (points.len() - 2) as f64;
    Ok(StribeckFit {
        coulomb_force_n: Estimate::fitted(intercept, (sxx / det * reduced.max(1.0)).sqrt()),
        viscous_n_s_per_m: Estimate::fitted(slope, (sw / det * reduced.max(1.0)).sqrt()),
        static_force_n: Estimate::kept(current.static_force_n),
        stribeck_velocity_m_s: Estimate::kept(current.stribeck_velocity_m_s),
        stribeck_exponent: Estimate::kept(current.stribeck_exponent),
        reduced_chi2: reduced,
        points: points.len(),
    })
}

fn fit_all(points: &[FrictionPoint]) -> Result<StribeckFit, String> {
    let mut pts: Vec<(f64, f64, f64)> = points.iter().map(|p| (p.velocity_m_s.abs(), p.friction_n.abs(), p.friction_std_error_n)).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (v_lo, v_hi) = (pts[0].0, pts[pts.len() - 1].0);
    if v_hi < 4.0 * v_lo {
        return Err(format!("the segments span only {v_lo:.4} to {v_hi:.4} m/s; the Stribeck curve needs a wider range of speeds"));
    }
    // Start: σ2 from the two fastest points, F_cl under the fastest, F_st at the slowest.
    let (a, b) = (pts[pts.len() - 2], pts[pts.len() - 1]);
    let s2 = ((b.1 - a.1) / (b.0 - a.0)).max(0.0);
    let fc = (b.1 - s2 * b.0).max(0.1);
    let fs = pts[0].1.max(fc * 1.01);
    // v_s where the Stribeck part has fallen to 1/e.
    let vs = pts.iter().find(|p| (p.1 - s2 * p.0 - fc) < (fs - fc) / std::f64::consts::E).map_or(v_lo * 5.0, |p| p.0);
    let base = Curve { speed_m_s: pts.iter().map(|p| p.0).collect(), force_n: pts.iter().map(|p| p.1).collect(), sigma_n: pts.iter().map(|p| p.2).collect(), theta: Vector5::zeros() };
    let mut best: Option<(f64, Curve)> = None;
    for n0 in [1.0f64, 1.5, 2.0, 3.0] {
        for vs0 in [vs, vs * 0.5, vs * 2.0] {
            let start = Curve { theta: Vector5::new(fc, fs, vs0.ln(), n0.ln(), s2), ..base.clone_data() };
            let (solved, report) = LevenbergMarquardt::new().minimize(start);
            if !report.termination.was_successful() || !report.objective_function.is_finite() {
                continue;
            }
            if best.as_ref().is_none_or(|(o, _)| report.objective_function < *o) {
                best = Some((report.objective_function, solved));
            }
        }
    }
    let (objective, c) = best.ok_or("the least-squares fit did not converge from any start")?;
    let dof = (pts.len() - 5) as f64;
    let reduced = 2.0 * objective / dof;
    let j = c.jacobian().ok_or("non-finite Jacobian at the optimum")?;
    let cov = (j.transpose() * &j).try_inverse().ok_or("the parameters are not determined by these points (singular normal matrix)")?;
    let se = |i: usize| (cov[(i, i)] * reduced.max(1.0)).sqrt();
    let t = c.theta;
    let (vs, n) = (t[2].exp(), t[3].exp());
    Ok(StribeckFit {
        coulomb_force_n: Estimate::fitted(t[0], se(0)),
        static_force_n: Estimate::fitted(t[1], se(1)),
        stribeck_velocity_m_s: Estimate::fitted(vs, vs * se(2)),
        stribeck_exponent: Estimate::fitted(n, n * se(3)),
        viscous_n_s_per_m: Estimate::fitted(t[4], se(4)),
        reduced_chi2: reduced,
        points: pts.len(),
    })
}

impl Curve {
    fn clone_data(&self) -> Curve {
        Curve { speed_m_s: self.speed_m_s.clone(), force_n: self.force_n.clone(), sigma_n: self.sigma_n.clone(), theta: self.theta }
    }
}

/// The fitted curve at |v|, N (for plots).
pub fn fitted_force_n(fit: &StribeckFit, speed_m_s: f64) -> f64 {
    let (fc, fs) = (fit.coulomb_force_n.value, fit.static_force_n.value);
    let (vs, n) = (fit.stribeck_velocity_m_s.value, fit.stribeck_exponent.value);
    fc + (fs - fc) * (-(speed_m_s / vs).powf(n)).exp() + fit.viscous_n_s_per_m.value * speed_m_s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(fs: f64, fc: f64, vs: f64, n: f64, s2: f64, wobble_n: f64) -> Vec<FrictionPoint> {
        (0..20)
            .map(|i| {
                let v = 0.002 * 200f64.powf(f64::from(i) / 19.0);
                let f = fc + (fs - fc) * (-(v / vs).powf(n)).exp() + s2 * v + if i % 2 == 0 { wobble_n } else { -wobble_n };
                FrictionPoint { velocity_m_s: v, friction_n: f, friction_std_error_n: 0.05, acceleration_m_s2: 0.0, position_wobble_m: 0.0, reference_velocity_m_s: v, samples: 100, t_start_s: 0.0 }
            })
            .collect()
    }

    const CURRENT: LugreSet = LugreSet { static_force_n: 30.0, coulomb_force_n: 5.6, stribeck_velocity_m_s: 0.01, stribeck_exponent: 2.5, viscous_n_s_per_m: 25.0 };

    #[test]
    fn exact_points_give_the_parameters_back() {
        let fit = fit_stribeck(&points(40.0, 8.0, 0.02, 1.8, 35.0, 0.0), &CURRENT).expect("fits");
        assert!(fit.static_force_n.determined && fit.stribeck_exponent.determined);
        assert!((fit.static_force_n.value - 40.0).abs() < 1e-4, "{fit:?}");
        assert!((fit.coulomb_force_n.value - 8.0).abs() < 1e-4);
        assert!((fit.stribeck_velocity_m_s.value - 0.02).abs() < 1e-6);
        assert!((fit.stribeck_exponent.value - 1.8).abs() < 1e-4);
        assert!((fit.viscous_n_s_per_m.value - 35.0).abs() < 1e-3);
    }

    #[test]
    fn noisy_points_give_errors_that_cover_the_truth() {
        let fit = fit_stribeck(&points(33.0, 7.0, 0.025, 1.5, 35.0, 0.1), &CURRENT).expect("fits");
        for (e, truth) in [(fit.static_force_n, 33.0), (fit.coulomb_force_n, 7.0), (fit.viscous_n_s_per_m, 35.0), (fit.stribeck_velocity_m_s, 0.025)] {
            assert!(e.std_error > 0.0 && (e.value - truth).abs() < 4.0 * e.std_error + 1e-3 * truth, "{e:?} vs {truth}");
        }
    }

    #[test]
    fn too_few_or_too_narrow_points_are_refused() {
        let p = points(40.0, 8.0, 0.02, 1.8, 35.0, 0.0);
        assert!(fit_stribeck(&p[..5], &CURRENT).expect_err("few").contains("at least 8"));
        let same: Vec<FrictionPoint> = p.iter().map(|q| FrictionPoint { velocity_m_s: 0.1, ..*q }).collect();
        assert!(fit_stribeck(&same, &CURRENT).expect_err("same").contains("same speed"));
    }

    #[test]
    fn points_above_the_stribeck_region_give_f_cl_and_sigma2_and_keep_the_rest() {
        let fast: Vec<FrictionPoint> = points(40.0, 8.0, 0.02, 1.8, 35.0, 0.05).into_iter().filter(|p| p.velocity_m_s > 0.05).collect();
        let fit = fit_stribeck(&fast, &CURRENT).expect("fits");
        assert!((fit.coulomb_force_n.value - 8.0).abs() < 0.2 && (fit.viscous_n_s_per_m.value - 35.0).abs() < 1.0, "{fit:?}");
        assert!(!fit.static_force_n.determined && !fit.stribeck_velocity_m_s.determined && !fit.stribeck_exponent.determined);
        assert_eq!(fit.static_force_n.value, 30.0);
    }
}
