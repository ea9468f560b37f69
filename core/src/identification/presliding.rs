//! σ0 from the presliding phase: a small position sine well below break-away, where the
//! friction is the bristles' spring, F ≈ σ0 (x - x_rest) (x_rest creeps slowly: both are detrended). The slope comes from regressing the
//! measured position on the measured force (the force's noise is small against its swing, the
//! position's quantization is not), σ0 = 1 / slope.

use crate::identification::stribeck_fit::Estimate;
use crate::identification::{IdentSample, PistonForce};

/// Largest reference excursion of a presliding run, m.
pub const MAX_PRESLIDING_EXCURSION_M: f64 = 5e-3;
/// Shortest usable presliding run, s.
pub const MIN_PRESLIDING_S: f64 = 2.0;
/// The first part of the run is discarded (the bristles settle from wherever the last pass left them), s.
pub const PRESLIDING_SETTLE_S: f64 = 1.0;

/// Index ranges of runs where the reference moves continuously but stays within
/// [`MAX_PRESLIDING_EXCURSION_M`] of where it started.
pub fn presliding_runs(samples: &[IdentSample]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        if samples[i].v_ref_m_s == 0.0 {
            i += 1;
            continue;
        }
        let start = i;
        let x0 = samples[start].x_ref_m;
        let mut small = true;
        while i < samples.len() && samples[i].v_ref_m_s != 0.0 {
            small &= (samples[i].x_ref_m - x0).abs() <= MAX_PRESLIDING_EXCURSION_M;
            i += 1;
        }
        if small && samples[i - 1].t_s - samples[start].t_s >= MIN_PRESLIDING_S {
            runs.push((start, i));
        }
    }
    runs
}

/// σ0 with its standard error from all presliding runs, or None if there are none.
pub fn bristle_stiffness(samples: &[IdentSample], piston: &PistonForce) -> Option<Estimate> {
    let mut pairs: Vec<(f64, f64)> = Vec::new();
    for (a, b) in presliding_runs(samples) {
        let t0 = samples[a].t_s + PRESLIDING_SETTLE_S;
        let run: Vec<(f64, f64, f64)> = samples[a..b]
            .iter()
            .filter(|s| s.t_s >= t0)
            .map(|s| (s.t_s, piston.net_force_n(s) - piston.mass_kg * s.a_ref_m_s2, s.x_m))
            .collect();
        // Each run about its own rest point, which creeps: both detrended in time.
        let f = detrend(&run.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>());
        let x = detrend(&run.iter().map(|p| (p.0, p.2)).collect::<Vec<_>>());
        pairs.extend(f.into_iter().zip(x));
    }
    if pairs.len() < 100 {
        return None;
    }
    let n = pairs.len() as f64;
    let sff: f64 = pairs.iter().map(|p| p.0 * p.0).sum();
    let sfx: f64 = pairs.iter().map(|p| p.0 * p.1).sum();
    let slope = sfx / sff;
    let resid: f64 = pairs.iter().map(|p| (p.1 - slope * p.0).powi(2)).sum::<f64>() / (n - 2.0);
    let slope_se = (resid / sff).sqrt();
    (slope > 0.0 && slope.is_finite()).then(|| Estimate::fitted(1.0 / slope, slope_se / (slope * slope)))
}

/// y minus its least-squares line in t.
fn detrend(points: &[(f64, f64)]) -> Vec<f64> {
    let n = points.len() as f64;
    let (mt, my) = (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
    let stt: f64 = points.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let sty: f64 = points.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    let slope = if stt > 0.0 { sty / stt } else { 0.0 };
    points.iter().map(|p| p.1 - my - slope * (p.0 - mt)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spring_gives_its_stiffness() {
        let piston = PistonForce { area1_m2: 1e-3, area2_m2: 1e-3, rod_force_n: 0.0, mass_kg: 0.5 };
        let samples: Vec<IdentSample> = (0..5000)
            .map(|k| {
                let t = f64::from(k) * 1e-3;
                let w = std::f64::consts::TAU;
                let x_ref = 0.05 + 2e-4 * (w * t).sin();
                let x = x_ref + if k % 3 == 0 { 1e-5 } else { -5e-6 };
                // 12 000 N/m about a rest force of 3 N.
                let f = 3.0 + 12_000.0 * (x_ref - 0.05);
                IdentSample { t_s: t, x_m: x, p1_pa: 1e5 + f / 1e-3, p2_pa: 1e5, x_ref_m: x_ref, v_ref_m_s: 2e-4 * w * (w * t).cos(), a_ref_m_s2: 0.0 }
            })
            .collect();
        assert_eq!(presliding_runs(&samples), vec![(0, 5000)]);
        let s0 = bristle_stiffness(&samples, &piston).expect("found");
        assert!((s0.value / 12_000.0 - 1.0).abs() < 0.02, "{s0:?}");
        // A large motion is no presliding.
        let big: Vec<IdentSample> = samples.iter().map(|s| IdentSample { x_ref_m: 0.05 + (s.x_ref_m - 0.05) * 30.0, ..*s }).collect();
        assert!(bristle_stiffness(&big, &piston).is_none());
    }
}
