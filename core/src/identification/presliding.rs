//! σ0 from the presliding creep of the slow break-away ramps. Loaded monotonically from rest,
//! LuGre's bristles give F = F_st (1 - exp(-σ0 x / F_st)) (ẇ = v (1 - σ0 w / F_st) at a creep
//! far below v_s), so the displacement is x = (F_st / σ0) L with L = -ln(1 - F / F_st): a line
//! through each test's rest point whose slope gives σ0 = F_st / slope. Only the part below
//! [`MAX_CREEP_FRACTION`] of F_st is used, where L barely depends on F_st (the caller iterates
//! with the fitted F_st) and the creep is far from the break-away; the position is regressed on
//! L (the force's noise is small against its span, the position's quantization is not).

use crate::identification::breakaway::BreakawayTest;
use crate::identification::stribeck_fit::Estimate;

/// Only forces up to this fraction of F_st enter the creep line.
pub const MAX_CREEP_FRACTION: f64 = 0.3;
/// Only ramps up to this rate are slow enough for a quasi-static creep, N/s.
pub const MAX_CREEP_RATE_N_S: f64 = 4.5;
/// Fewest samples over all tests.
const MIN_CREEP_SAMPLES: usize = 200;

/// σ0 with its standard error from the slow tests, each with its direction's F_st
/// (`static_force_n(sign)`), or None if too few samples qualify.
pub fn bristle_stiffness(tests: &[&BreakawayTest], static_force_n: impl Fn(f64) -> f64) -> Option<Estimate> {
    // Per test, centred: the rest point's offset (the quantized position) drops out.
    let mut pairs: Vec<(f64, f64, f64)> = Vec::new();
    for t in tests.iter().filter(|t| t.rate_n_s <= MAX_CREEP_RATE_N_S) {
        let fs = static_force_n(t.sign);
        let mine: Vec<(f64, f64)> = t.creep.iter().filter(|(_, f)| *f > 0.0 && *f < MAX_CREEP_FRACTION * fs).map(|(x, f)| (-(1.0 - f / fs).ln(), *x)).collect();
        if mine.len() < 20 {
            continue;
        }
        let n = mine.len() as f64;
        let (ml, mx) = (mine.iter().map(|p| p.0).sum::<f64>() / n, mine.iter().map(|p| p.1).sum::<f64>() / n);
        pairs.extend(mine.iter().map(|(l, x)| (l - ml, x - mx, fs)));
    }
    if pairs.len() < MIN_CREEP_SAMPLES {
        return None;
    }
    // x = (F_st / σ0) L: regress x on F_st L, slope 1/σ0.
    let sll: f64 = pairs.iter().map(|p| (p.0 * p.2).powi(2)).sum();
    let slx: f64 = pairs.iter().map(|p| p.0 * p.2 * p.1).sum();
    let slope = slx / sll;
    let n = pairs.len() as f64;
    let resid: f64 = pairs.iter().map(|p| (p.1 - slope * p.0 * p.2).powi(2)).sum::<f64>() / (n - 2.0);
    let slope_se = (resid / sll).sqrt();
    (slope > 0.0 && slope.is_finite()).then(|| Estimate::fitted(1.0 / slope, slope_se / (slope * slope)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn creep_test(rate: f64, sigma0: f64, fs: f64, sign: f64) -> BreakawayTest {
        // The exact creep, quantized like a 12-bit position over 0.3 m, with the rest at 1/3 of a step.
        let step = 0.3 / 4096.0;
        let creep = (1..4000)
            .map(|k| {
                let f = rate * f64::from(k) * 1e-3;
                let x = -(fs / sigma0) * (1.0 - (f / fs).min(0.999)).ln() + step / 3.0;
                ((x / step).round() * step, f)
            })
            .collect();
        BreakawayTest { sign, rate_n_s: rate, t_start_s: 0.0, applied_n: Vec::new(), period_s: 1e-3, breakaway_n: Some(fs), tracking_error_n: 0.0, creep }
    }

    #[test]
    fn the_creep_gives_the_bristle_stiffness() {
        let (a, b) = (creep_test(2.0, 12_000.0, 40.0, 1.0), creep_test(4.0, 12_000.0, 33.0, -1.0));
        let s0 = bristle_stiffness(&[&a, &b], |sign| if sign > 0.0 { 40.0 } else { 33.0 }).expect("enough");
        assert!((s0.value / 12_000.0 - 1.0).abs() < 0.03, "{s0:?}");
        // Fast ramps only: not a creep.
        let fast = creep_test(16.0, 12_000.0, 40.0, 1.0);
        assert!(bristle_stiffness(&[&fast], |_| 40.0).is_none());
    }
}
