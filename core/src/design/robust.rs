//! The auto design over the uncertainty box (`[design.uncertainty]`): the loop of every plant of
//! the box (its vertices and a few interior points, [`UncertaintyBox::plants`]) linearised at the
//! operating points of the stroke at that plant's supply pressure, with the model's law.
//!
//! The design takes the largest ω whose fast modes are stable at every one of them, and that is
//! stable for the model with the shape's margins. Only the fast modes (|ln z| / Ts >= ω/2) count
//! for the box's plants: the slow ones (the observer's integral action, the bristles in
//! presliding, |z| ≈ 0.9998 for the model at any ω) move just outside the unit circle for any
//! mismatch of friction or mass, which the nonlinear, bounded friction and the bounded F̂ stop,
//! while a fast mode outside is a limit cycle at the loop's speed.
//!
//! Where no ω holds the whole box, each end of a range that cannot be held even alone (the rest
//! at the model) is moved towards the model (in log scale) to the most some ω holds, then, if the
//! ranges kept cannot be held together, all of them alike; the design says what it gave up.
//! Where not even the model holds, the nominal design's least-unstable ω.

use super::{operating_points_at, AutoDesign, AutoShape, OMEGA_MAX, OMEGA_MIN, OMEGA_USEFUL};
use crate::config::params::Params;
use crate::design::sampled_loop::{LoopRates, LoopSpec, OperatingPoint};
use crate::design::uncertainty::{PlantVariant, Range, UncertaintyBox};

/// Positions over the stroke at which each plant of the box is checked (both ends and between).
pub const BOX_POSITIONS: usize = 5;

/// One plant of the box: its loop and operating points.
#[derive(Debug, Clone)]
pub struct BoxCase {
    pub variant: PlantVariant,
    pub spec: LoopSpec,
    pub points: Vec<OperatingPoint>,
}

/// The plants of `b` as loops of `spec` (the model's loop of `params`).
pub fn cases(params: &Params, spec: &LoopSpec, b: &UncertaintyBox) -> Vec<BoxCase> {
    b.plants()
        .into_iter()
        .map(|variant| BoxCase {
            variant,
            spec: spec.with_plant(&params.rig, &variant),
            points: operating_points_at(params, variant.supply_pa, BOX_POSITIONS),
        })
        .collect()
}

/// The check of one design over the box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxCheck {
    /// Every plant's fast poles inside the unit circle (the design's criterion for the box).
    pub stable: bool,
    /// Largest |z| over every plant and point.
    pub max_pole_radius: f64,
    /// Largest |z| of the fast poles (|ln z| / Ts >= ω / 2) over every plant and point: the
    /// margin figure that moves with the loop's speed, the slow integrator apart.
    pub fast_pole_radius: f64,
    /// The plant with the largest |z|.
    pub worst: PlantVariant,
    /// Plants checked.
    pub plants: usize,
}

/// The rate of the modes counted as fast for a loop of scale ω, 1/s.
pub fn fast_rate_per_s(rates: &LoopRates) -> f64 {
    0.5 * rates.r1_per_s
}

/// Checks `rates` at every plant of `cases`.
pub fn check_box(cases: &[BoxCase], rates: &LoopRates) -> BoxCheck {
    let fast_per_s = fast_rate_per_s(rates);
    let mut out = BoxCheck { stable: true, max_pole_radius: 0.0, fast_pole_radius: 0.0, worst: cases[0].variant, plants: cases.len() };
    for c in cases {
        for p in &c.points {
            let [all, fast] = c.spec.pole_radii(rates, p, 1.0, fast_per_s);
            if all > out.max_pole_radius {
                out.max_pole_radius = all;
                out.worst = c.variant;
            }
            out.fast_pole_radius = out.fast_pole_radius.max(fast);
        }
    }
    out.stable = out.fast_pole_radius < 1.0;
    out
}

/// Whether `rates` are stable at every plant of `cases`, trying first the plant that failed last
/// (`order`, moved to the front when it fails), so that an unstable ω is found out quickly.
fn stable_over(cases: &[BoxCase], rates: &LoopRates, order: &mut Vec<usize>) -> bool {
    let fast_per_s = fast_rate_per_s(rates);
    for at in 0..order.len() {
        let i = order[at];
        let c = &cases[i];
        if c.points.iter().any(|p| c.spec.pole_radii(rates, p, 1.0, fast_per_s)[1] >= 1.0) {
            order.remove(at);
            order.insert(0, i);
            return false;
        }
    }
    true
}

/// The searched scales, high to low.
fn grid() -> Vec<f64> {
    (0..=super::GRID).rev().map(|i| OMEGA_MIN * (OMEGA_MAX / OMEGA_MIN).powf(i as f64 / super::GRID as f64)).collect()
}

/// The largest ω, at most `below`, for which `stable(ω)` holds, refined to 1 %.
fn largest(below: f64, mut stable: impl FnMut(f64) -> bool) -> Option<f64> {
    let g = grid();
    let i = g.iter().position(|&w| w <= below * (1.0 + 1e-12) && stable(w))?;
    let mut lo = g[i];
    let mut hi = if i == 0 { return Some(lo) } else { g[i - 1].min(below) };
    if hi <= lo {
        return Some(lo);
    }
    while hi / lo > 1.01 {
        let mid = (lo * hi).sqrt();
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// The robust design: `nominal` is the design for the model alone (with the shape's margins),
/// `rates_at` the rates of a scale.
pub fn design(params: &Params, spec: &LoopSpec, shape: &AutoShape, nominal: AutoDesign, rates_at: impl Fn(f64) -> LoopRates) -> AutoDesign {
    let asked = params.uncertainty;
    if !nominal.stable || nominal.ends_given_up {
        // Not even the model holds (over the whole stroke): the nominal design, the box apart.
        return nominal;
    }
    // The model's criteria (its margins) and every plant of the box.
    let model_points = super::operating_points(params);
    let late = super::delayed(spec, shape.delay_margin_cycles.min(nominal.delay_margin_cycles));
    let nominal_ok = |w: f64| {
        let r = rates_at(w);
        model_points.iter().all(|p| {
            [1.0, shape.gain_margin, 1.0 / shape.gain_margin].iter().all(|&g| spec.pole_radius(&r, p, g) < 1.0) && late.pole_radius(&r, p, 1.0) < 1.0
        })
    };
    let try_box = |b: &UncertaintyBox| -> Option<f64> {
        let cases = cases(params, spec, b);
        let mut order: Vec<usize> = (0..cases.len()).collect();
        // No faster than the model's own design: the model is one of the box's plants (a stable
        // nominal design is at least OMEGA_USEFUL); and no box is held by a parked loop.
        largest(nominal.omega_per_s, |w| stable_over(&cases, &rates_at(w), &mut order) && nominal_ok(w)).filter(|&w| w >= OMEGA_USEFUL)
    };
    let held = |omega: f64, b: UncertaintyBox| AutoDesign { rates: rates_at(omega), omega_per_s: omega, box_held: Some(b), ..nominal };
    if let Some(w) = try_box(&asked) {
        return held(w, asked);
    }
    // Each range alone: shrink those that cannot be held even with the others at the model.
    let model_box = asked.shrunk(0.0);
    let mut kept = asked;
    for r in Range::ALL {
        // Each end of the range on its own (a low supply may hold where a high one cannot).
        for end in [0, 1] {
            let centre = model_box.range(r);
            let alone = |t: f64| {
                let mut range = centre;
                range[end] = asked.shrunk(t).range(r)[end];
                model_box.with_range(r, range)
            };
            if asked.range(r)[end] == centre[end] || try_box(&alone(1.0)).is_some() {
                continue;
            }
            let t = largest_fraction(|t| try_box(&alone(t)).is_some());
            let mut range = kept.range(r);
            range[end] = asked.shrunk(t).range(r)[end];
            kept = kept.with_range(r, range);
        }
    }
    if let Some(w) = try_box(&kept) {
        return held(w, kept);
    }
    // Then all the ranges kept alike.
    let t = largest_fraction(|t| try_box(&kept.shrunk(t)).is_some());
    match try_box(&kept.shrunk(t)) {
        Some(w) if t > 0.0 => held(w, kept.shrunk(t)),
        // Only the model itself: the nominal design.
        _ => AutoDesign { box_held: Some(model_box), ..nominal },
    }
}

/// The largest t in [0, 1] (to 1/16) for which `holds(t)`, assuming it holds at 0; 0 if none.
fn largest_fraction(mut holds: impl FnMut(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..4 {
        let t = 0.5 * (lo + hi);
        if holds(t) {
            lo = t;
        } else {
            hi = t;
        }
    }
    lo
}

/// What the design gave up of the box asked for, one line per range, empty if it held it all.
pub fn given_up(asked: &UncertaintyBox, held: &UncertaintyBox) -> Vec<String> {
    let mut out = Vec::new();
    for r in Range::ALL {
        let ([a_lo, a_hi], [h_lo, h_hi]) = (asked.range(r), held.range(r));
        let unit = |v: f64| match r {
            Range::Supply => format!("{:.2} bar abs", v / 1e5),
            Range::DeadTime => format!("{v:.0} period(s)"),
            _ => format!("x{v:.3}"),
        };
        if h_lo > a_lo * (1.0 + 1e-9) + 1e-12 {
            out.push(format!("{} below {} (asked down to {})", r.name(), unit(h_lo), unit(a_lo)));
        }
        if h_hi < a_hi * (1.0 - 1e-9) {
            out.push(format!("{} above {} (asked up to {})", r.name(), unit(h_hi), unit(a_hi)));
        }
    }
    out
}
