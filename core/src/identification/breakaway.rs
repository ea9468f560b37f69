//! The break-away tests of a run: each ramp of F_d found in the samples, its break-away force
//! (the measured force, a line through its last [`FORCE_FIT_WINDOW_S`], at the first sample
//! where the velocity, a position difference over [`VELOCITY_WINDOW_S`], crosses
//! [`BREAKAWAY_VELOCITY_M_S`]), and the same observable from a simulation of mass + LuGre from
//! rest driven by the force the piston felt (the logged F_d plus the force loop's error), for the
//! fit.
//!
//! The threshold is below the force loop's slip (30 mm/s), so the logged F_d still ramps when
//! it is crossed; the detection's lag is in the measurement and the simulation alike.

use crate::control::force_loop::VELOCITY_WINDOW_S;
use crate::identification::{IdentSample, PistonForce};
use crate::model::friction::{LugreModel, LugreSet};

/// The break-away observable's velocity threshold, m/s.
pub const BREAKAWAY_VELOCITY_M_S: f64 = 0.01;
/// A test whose mean |F - F_d| before the break-away exceeds this is rejected, N.
pub const MAX_FORCE_TRACKING_N: f64 = 1.0;
/// Fewest samples of a ramp.
const MIN_RAMP_SAMPLES: usize = 100;

/// One break-away test.
#[derive(Debug, Clone, PartialEq)]
pub struct BreakawayTest {
    /// +1 extend, -1 retract.
    pub sign: f64,
    /// |Ḟ_d|, N/s.
    pub rate_n_s: f64,
    /// Time of the ramp's first sample, s.
    pub t_start_s: f64,
    /// The |force| the piston felt in each cycle from the ramp's start, the simulation's input:
    /// the demand plus the force loop's smoothed error up to the break-away, then the ramp
    /// continued at its rate for [`EXTENSION_FRACTION`] more force (so a model that breaks away
    /// later than the plant still breaks away in the simulation), N.
    pub applied_n: Vec<f64>,
    pub period_s: f64,
    /// The measured |force| at the break-away, N (None: no break-away before the ramp ended).
    pub breakaway_n: Option<f64>,
    /// Mean |F - F_d| before the break-away, N.
    pub tracking_error_n: f64,
    /// Displacement in the test's direction and |force| of each cycle before the break-away
    /// (the presliding creep σ0 comes from), m and N.
    pub creep: Vec<(f64, f64)>,
}

impl BreakawayTest {
    /// Why the fit must not use it, if it must not.
    pub fn rejection(&self) -> Option<String> {
        let what = format!("break-away test at t = {:.1} s ({} N/s, {})", self.t_start_s, self.rate_n_s, if self.sign > 0.0 { "extend" } else { "retract" });
        match self.breakaway_n {
            None => Some(format!("{what}: no break-away before F_d returned to 0")),
            Some(_) if self.tracking_error_n > MAX_FORCE_TRACKING_N => {
                Some(format!("{what}: mean |F - F_d| {:.2} N before the slip, more than {MAX_FORCE_TRACKING_N} N", self.tracking_error_n))
            }
            Some(_) => None,
        }
    }
}

fn window_len(period_s: f64) -> usize {
    (VELOCITY_WINDOW_S / period_s).round().max(1.0) as usize
}

/// The ramps of the samples (runs of force-test cycles with F_d ≠ 0), each with its break-away.
pub fn breakaway_tests(samples: &[IdentSample], piston: &PistonForce) -> Vec<BreakawayTest> {
    let mut tests = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        if !(samples[i].force_test && samples[i].force_demand_n != 0.0) {
            i += 1;
            continue;
        }
        let start = i;
        let sign = samples[i].force_demand_n.signum();
        while i < samples.len() && samples[i].force_test && samples[i].force_demand_n * sign > 0.0 {
            i += 1;
        }
        if i - start < MIN_RAMP_SAMPLES {
            continue;
        }
        let ramp = &samples[start..i];
        let period_s = (ramp[ramp.len() - 1].t_s - ramp[0].t_s) / (ramp.len() - 1) as f64;
        let n = window_len(period_s);
        // The ramp's first sample is one period into it: the rate from the first sample alone.
        let rate = (ramp[ramp.len() - 1].force_demand_n - ramp[0].force_demand_n).abs() / (ramp[ramp.len() - 1].t_s - ramp[0].t_s);
        let x0 = ramp[0].x_m;
        let lookback = start.saturating_sub(n);
        let mut breakaway = None;
        let mut creep = Vec::new();
        let mut error_sum = 0.0;
        for k in start..i {
            let s = &samples[k];
            let force = piston.net_force_n(s) * sign;
            let back = &samples[k.saturating_sub(n).max(lookback)];
            let v = (s.x_m - back.x_m) / (s.t_s - back.t_s).max(period_s);
            if v * sign > BREAKAWAY_VELOCITY_M_S {
                breakaway = Some(smoothed_force_n(&samples[start..=k], piston, sign, period_s));
                break;
            }
            error_sum += (force - s.force_demand_n.abs()).abs();
            creep.push(((s.x_m - x0) * sign, force));
        }
        let tracking_error_n = if creep.is_empty() { 0.0 } else { error_sum / creep.len() as f64 };
        let demand: Vec<f64> = ramp.iter().map(|s| s.force_demand_n.abs()).collect();
        tests.push(BreakawayTest {
            sign,
            rate_n_s: rate,
            t_start_s: ramp[0].t_s,
            applied_n: applied_force_n(&demand, &creep, rate, period_s),
            period_s,
            breakaway_n: breakaway,
            tracking_error_n,
            creep,
        });
    }
    tests
}

/// The force at the break-away is read off a straight line fitted to the measured force over
/// this long before it: the force ramps smoothly there, and one sample carries the pressure
/// sensors' noise whole.
pub const FORCE_FIT_WINDOW_S: f64 = 0.04;

/// The line through the last [`FORCE_FIT_WINDOW_S`] of `ramp`'s measured |force|, at its last
/// sample, N.
fn smoothed_force_n(ramp: &[IdentSample], piston: &PistonForce, sign: f64, period_s: f64) -> f64 {
    let n = ((FORCE_FIT_WINDOW_S / period_s).round() as usize).clamp(1, ramp.len());
    let window = &ramp[ramp.len() - n..];
    let t_end = window[n - 1].t_s;
    let points: Vec<(f64, f64)> = window.iter().map(|s| (s.t_s - t_end, piston.net_force_n(s) * sign)).collect();
    let mean_t = points.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let mean_f = points.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let sxx: f64 = points.iter().map(|p| (p.0 - mean_t).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mean_t) * (p.1 - mean_f)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    mean_f - slope * mean_t
}

/// The force the piston felt in each cycle of a ramp: the demand plus the force loop's error,
/// a centred moving average over [`FORCE_FIT_WINDOW_S`] of measured minus demanded force up to
/// the break-away, its last value after it. The loop falls behind the demand as the piston
/// starts to move (a chamber growing faster than the valve fills it): driven by the demand
/// alone the simulation broke away later than the plant at slow rates and earlier at fast
/// ones, which biased v_s and n by +5 to +13 %.
fn applied_force_n(demand_n: &[f64], creep: &[(f64, f64)], rate_n_s: f64, period_s: f64) -> Vec<f64> {
    let half = ((0.5 * FORCE_FIT_WINDOW_S / period_s).round() as usize).max(1);
    let error: Vec<f64> = creep.iter().zip(demand_n).map(|((_, f), d)| f - d).collect();
    let mut last = 0.0;
    let mut applied: Vec<f64> = demand_n
        .iter()
        .enumerate()
        .map(|(k, d)| {
            if k < error.len() {
                let (a, b) = (k.saturating_sub(half), (k + half + 1).min(error.len()));
                last = error[a..b].iter().sum::<f64>() / (b - a) as f64;
            }
            d + last
        })
        .collect();
    let end = applied.last().copied().unwrap_or(0.0);
    let step = rate_n_s * period_s;
    if step > 0.0 {
        let extra = (EXTENSION_FRACTION * end / step).ceil() as usize;
        applied.extend((1..=extra).map(|k| end + k as f64 * step));
    }
    applied
}

/// The ramp is continued in the simulation for this fraction of its last force.
pub const EXTENSION_FRACTION: f64 = 0.2;

/// Integration steps per cycle of the simulation (RK4).
const SUBSTEPS: usize = 2;
/// The simulation starts quasi-statically where |F_d| reaches this fraction of F_st (below it
/// the piston creeps on the bristles' spring, which the closed form gives; the fit evaluates
/// the simulation hundreds of times, and the slow ramps spend most of their time there).
pub const QUASI_STATIC_FRACTION: f64 = 0.3;

/// The observable of `test` from mass + LuGre (one direction's set, σ0, σ1) from rest, driven
/// by its logged demand: the applied force at the first cycle whose position difference over the
/// window exceeds the threshold; None if the demand ends first.
pub fn simulated_breakaway_n(test: &BreakawayTest, set: &LugreSet, sigma0_n_per_m: f64, sigma1_n_s_per_m: f64, mass_kg: f64) -> Option<f64> {
    // One direction, positive: the model's extend set is `set`.
    let model = LugreModel::new(sigma0_n_per_m, sigma1_n_s_per_m, *set, *set);
    let n = window_len(test.period_s);
    let h = test.period_s / SUBSTEPS as f64;
    let fs = set.static_force_n;
    // The creep below the start: x = -(F_st/σ0) ln(1 - F/F_st), the bristles' static loading.
    let creep_x = |f: f64| -(fs / sigma0_n_per_m) * (1.0 - (f / fs).min(0.999)).ln();
    let k0 = test.applied_n.iter().position(|&f| f >= QUASI_STATIC_FRACTION * fs)?;
    let mut history: std::collections::VecDeque<f64> = test.applied_n[k0.saturating_sub(n)..k0].iter().map(|&f| creep_x(f)).collect();
    let f0 = test.applied_n[k0];
    let rate_n_s = if k0 > 0 { (f0 - test.applied_n[k0 - 1]) / test.period_s } else { test.rate_n_s };
    let mut v = rate_n_s / (sigma0_n_per_m * (1.0 - f0 / model.stribeck_n(0.0)));
    v = rate_n_s / (sigma0_n_per_m * (1.0 - f0 / model.stribeck_n(v)).max(1e-3));
    let damping = sigma1_n_s_per_m + set.viscous_n_s_per_m;
    let mut w = (f0 - damping * v) / (sigma0_n_per_m * (1.0 - sigma1_n_s_per_m * v / model.stribeck_n(v)));
    let mut x = creep_x(f0);
    let rate = |v: f64, w: f64, f: f64| {
        let w_rate = model.bristle_rate_m_s(v, w);
        let friction = model.force_n(v, w, w_rate);
        (v, (f - friction) / mass_kg, w_rate)
    };
    // The crossing is interpolated between cycles, so the observable is smooth in the
    // parameters (the fit differentiates it numerically).
    let (mut last_v, mut last_f) = match (history.front(), history.back()) {
        (Some(a), Some(b)) if history.len() > 1 => ((b - a) / ((history.len() - 1) as f64 * test.period_s), test.applied_n[k0 - 1]),
        _ => (0.0, 0.0),
    };
    for &f in &test.applied_n[k0..] {
        history.push_back(x);
        if history.len() > n + 1 {
            history.pop_front();
        }
        let back = history.front().copied().unwrap_or(0.0);
        let span = (history.len() - 1).max(1) as f64 * test.period_s;
        let v_hat = (x - back) / span;
        if v_hat > BREAKAWAY_VELOCITY_M_S {
            let frac = ((BREAKAWAY_VELOCITY_M_S - last_v) / (v_hat - last_v)).clamp(0.0, 1.0);
            return Some(last_f + frac * (f - last_f));
        }
        (last_v, last_f) = (v_hat, f);
        for _ in 0..SUBSTEPS {
            let k1 = rate(v, w, f);
            let k2 = rate(v + 0.5 * h * k1.1, w + 0.5 * h * k1.2, f);
            let k3 = rate(v + 0.5 * h * k2.1, w + 0.5 * h * k2.2, f);
            let k4 = rate(v + h * k3.1, w + h * k3.2, f);
            x += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            w += h / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2);
        }
        if !(x.is_finite() && v.is_finite() && w.is_finite()) {
            return None;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const SET: LugreSet = LugreSet { static_force_n: 40.0, coulomb_force_n: 8.0, stribeck_velocity_m_s: 0.02, stribeck_exponent: 1.8, viscous_n_s_per_m: 35.0 };

    fn ramp(rate: f64) -> BreakawayTest {
        let period_s = 1e-3;
        let applied_n = (0..(60.0 / rate / period_s) as usize).map(|k| rate * (k + 1) as f64 * period_s).collect();
        BreakawayTest { sign: 1.0, rate_n_s: rate, t_start_s: 0.0, applied_n, period_s, breakaway_n: None, tracking_error_n: 0.0, creep: Vec::new() }
    }

    #[test]
    fn the_breakaway_falls_with_the_rate_and_stays_near_the_static_force() {
        let slow = simulated_breakaway_n(&ramp(2.0), &SET, 12_000.0, 0.3, 0.5).expect("slips");
        let fast = simulated_breakaway_n(&ramp(32.0), &SET, 12_000.0, 0.3, 0.5).expect("slips");
        assert!(slow > 0.8 * SET.static_force_n && slow < 1.05 * SET.static_force_n, "{slow}");
        assert!(fast < slow, "{fast} vs {slow}");
        // A ramp that never reaches the break-away gives none.
        let mut short = ramp(2.0);
        short.applied_n.truncate(5000);
        assert_eq!(simulated_breakaway_n(&short, &SET, 12_000.0, 0.3, 0.5), None);
    }

    #[test]
    fn the_applied_force_is_the_demand_plus_the_loops_smoothed_error_then_the_ramp_goes_on() {
        let period_s = 1e-3;
        let demand: Vec<f64> = (1..=1000).map(|k| 0.01 * k as f64).collect();
        // The loop 0.2 N behind, ±0.1 N of noise, for the 800 cycles before the break-away.
        let creep: Vec<(f64, f64)> = demand.iter().take(800).enumerate().map(|(k, d)| (0.0, d - 0.2 + if k % 2 == 0 { 0.1 } else { -0.1 })).collect();
        let applied = applied_force_n(&demand, &creep, 10.0, period_s);
        for k in [100, 500, 799, 900, 999] {
            assert!((applied[k] - (demand[k] - 0.2)).abs() < 0.01, "cycle {k}: {} vs {}", applied[k], demand[k]);
        }
        // Continued at 10 N/s for 20 % of the last force (10 N - 0.2 N): 196 more cycles.
        assert_eq!(applied.len(), 1000 + 196);
        assert!((applied[applied.len() - 1] - (9.8 + 1.96)).abs() < 0.01);
    }

    #[test]
    fn the_breakaway_force_is_read_off_a_line_through_the_last_samples() {
        let piston = PistonForce { area1_m2: 1e-3, area2_m2: 1e-3, rod_force_n: 0.0, mass_kg: 0.5 };
        // F = 20 N/s · t with ±0.5 N alternating noise: the line gives the ramp's value at the end.
        let samples: Vec<IdentSample> = (0..200)
            .map(|k| {
                let t_s = k as f64 * 1e-3;
                let force = 20.0 * t_s + if k % 2 == 0 { 0.5 } else { -0.5 };
                IdentSample { t_s, x_m: 0.0, p1_pa: force / 1e-3, p2_pa: 0.0, x_ref_m: 0.0, v_ref_m_s: 0.0, a_ref_m_s2: 0.0, force_test: true, force_demand_n: 0.0 }
            })
            .collect();
        let f = smoothed_force_n(&samples, &piston, 1.0, 1e-3);
        assert!((f - 20.0 * 0.199).abs() < 0.05, "{f}");
    }
}
