//! Delay-aware gain design (`controller.profile = "auto"`) and the stability check behind
//! `pneuservo design`.
//!
//! The three rates of the MSS law keep fixed ratios, r1 = ω, r2/M = ρ2 ω, r3 = ρ3 ω, and the
//! observer's integral action is tied to the position loop, σ0 τz = κ r1² r2. The design takes the
//! largest ω for which the linearised sampled loop ([`crate::design::sampled_loop`]) stays stable at every
//! operating point of the stroke, also with the plant's B multiplied by the gain margin g (and
//! divided by it) and with the delay margin's extra periods of dead time. The default keeps one
//! period of delay margin and no gain margin: a B error over-compensates the law's cancellation
//! of the pneumatic spring (a negative spring that only a fast loop overcomes), so a gain margin
//! pushes ω up where a delay margin pulls it down; the delay margin is what keeps a rig with more
//! delay than its model out of a limit cycle, and the nonlinear runs show B errors (supply
//! pressure, mass) tolerated without it. The loop's delays (period, valve lag, dead time,
//! the estimator's own dynamics) are all in the matrix, so nothing is assumed about them.

pub mod robust;
pub mod sampled_loop;

/// The box is validated with the parameters; its path here is where the design reads it.
pub use crate::config::params::uncertainty;
pub use crate::config::params::design::{AutoDesign, AutoShape, ResolvedDesign};

use crate::config::params::Params;
use crate::design::sampled_loop::{LoopRates, LoopSpec, OperatingPoint};

/// Number of positions over the stroke at which the loop is checked.
pub const POSITIONS: usize = 10;

/// The operating points of the check: `POSITIONS` positions over [0, L], three pressure levels
/// holding the piston (p1 A1 = p2 A2), both valve directions, presliding and sliding.
pub fn operating_points(params: &Params) -> Vec<OperatingPoint> {
    operating_points_at(params, params.rig.supply_pressure_pa, POSITIONS)
}

/// The operating points at `positions` positions for a plant whose supply is `supply_pa` (the
/// model's friction: the bristle decay is the observer's, a plant's own friction scales it in the
/// loop).
pub fn operating_points_at(params: &Params, supply_pa: f64, positions: usize) -> Vec<OperatingPoint> {
    let rig = &params.rig;
    let (ps, patm) = (supply_pa, rig.atmosphere_pa);
    let f = &params.friction;
    // The bristle decay a = σ0 |v| / q(v), presliding at 1 mm/s (a small decay: exact presliding, a = 0, has a neutral mode in the
    // bristle that only the break-away ends) and sliding at a tenth of the velocity bound.
    let decay = |v: f64| f.sigma0_n_per_m * v / f.stribeck_n(v);
    let (decay_stick, decay_slide) = (decay(1e-3), decay(0.1 * params.controller.alpha1_m_s));
    let mut points = Vec::new();
    for i in 0..positions {
        let x_m = rig.stroke_m * i as f64 / (positions.max(2) - 1) as f64;
        for level in [0.15, 0.5, 0.85] {
            let p2_pa = patm + level * (ps - patm);
            let p1_pa = (p2_pa * rig.area2_m2 / rig.area1_m2).clamp(patm, ps);
            for extending in [true, false] {
                for bristle_decay_per_s in [decay_stick, decay_slide] {
                    points.push(OperatingPoint { x_m, p1_pa, p2_pa, extending, bristle_decay_per_s });
                }
            }
        }
    }
    points
}

/// The stability check of one design.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopCheck {
    /// Largest per-sample force-loop gain over the points.
    pub max_loop_gain: f64,
    /// Largest |z| over the points, nominal plant.
    pub max_pole_radius: f64,
    /// Largest |z| over the points with B × g and B / g.
    pub max_pole_radius_at_margin: f64,
    /// Largest |z| over the points with the delay margin's extra dead time (nominal B).
    pub max_pole_radius_at_delay_margin: f64,
    /// Largest |z| at each position (nominal), for the table.
    pub radius_by_position: Vec<(f64, f64)>,
    /// Every point's poles inside the unit circle with the margin asked for.
    pub stable: bool,
}

/// `spec` with `cycles` more periods of dead time.
pub fn delayed(spec: &LoopSpec, cycles: usize) -> LoopSpec {
    let mut d = spec.clone();
    d.dead_time_cycles += cycles;
    d
}

/// Checks `rates` for the loop `spec` at `points` with the margins of `shape`.
pub fn check(spec: &LoopSpec, rates: &LoopRates, points: &[OperatingPoint], shape: &AutoShape) -> LoopCheck {
    let gain_margin = shape.gain_margin;
    let late = delayed(spec, shape.delay_margin_cycles);
    let mut max_loop_gain = 0.0f64;
    let mut max_pole_radius = 0.0f64;
    let mut at_margin = 0.0f64;
    let mut at_delay = 0.0f64;
    let mut by_position: Vec<(f64, f64)> = Vec::new();
    for p in points {
        max_loop_gain = max_loop_gain.max(spec.loop_gain(rates, p));
        let r = spec.pole_radius(rates, p, 1.0);
        max_pole_radius = max_pole_radius.max(r);
        match by_position.iter_mut().find(|(x, _)| *x == p.x_m) {
            Some(entry) => entry.1 = entry.1.max(r),
            None => by_position.push((p.x_m, r)),
        }
        for scale in [gain_margin, 1.0 / gain_margin] {
            at_margin = at_margin.max(spec.pole_radius(rates, p, scale));
        }
        at_delay = at_delay.max(late.pole_radius(rates, p, 1.0));
    }
    let stable = max_pole_radius < 1.0 && at_margin < 1.0 && at_delay < 1.0;
    LoopCheck {
        max_loop_gain,
        max_pole_radius,
        max_pole_radius_at_margin: at_margin,
        max_pole_radius_at_delay_margin: at_delay,
        radius_by_position: by_position,
        stable,
    }
}

/// The rates for a scale ω.
pub fn rates_for(omega_per_s: f64, shape: &AutoShape, mass_kg: f64, sigma0_n_per_m: f64, lugre: bool) -> LoopRates {
    let r1 = omega_per_s;
    let r2 = shape.velocity_ratio * mass_kg * omega_per_s;
    LoopRates {
        r1_per_s: r1,
        r2_n_s_per_m: r2,
        r3_per_s: shape.force_ratio * omega_per_s,
        tau_z_per_s: if lugre { shape.integral_ratio * r1 * r1 * r2 / sigma0_n_per_m } else { 0.0 },
    }
}

/// The auto design: the largest ω whose loop is stable with the margin at every point, with τz
/// pinned to `fixed_tau_z_per_s` when the user set it. A delay margin no ω satisfies is given up
/// a period at a time (a rig whose known dead time is already long is better served by the
/// fastest design stable for the delays it has than by none), and the result says how many
/// periods it kept. If no ω is stable even without a margin, the caller gets the least-unstable
/// one, with `stable` false. With a `[design.uncertainty]` box, the ω is the largest stable over
/// the box too ([`robust`]).
pub fn auto_design(params: &Params, shape: &AutoShape, fixed_tau_z_per_s: Option<f64>) -> AutoDesign {
    // The loop and its operating points do not depend on the margin: built once for every trial.
    let spec = loop_spec(params);
    let nominal = nominal_design(params, &spec, shape, fixed_tau_z_per_s);
    if params.uncertainty.is_model_only() {
        return nominal;
    }
    robust::design(params, &spec, shape, nominal, |w| rates_at(params, shape, fixed_tau_z_per_s, w))
}

/// The design for the model alone (the box apart).
fn nominal_design(params: &Params, spec: &LoopSpec, shape: &AutoShape, fixed_tau_z_per_s: Option<f64>) -> AutoDesign {
    // The loop and its operating points do not depend on the margin: built once for every trial.
    let points = operating_points(params);
    // The most delay margin some useful ω holds at `points`: a margin held only by a loop slower
    // than OMEGA_USEFUL is not worth its price.
    let with_most_margin = |points: &[OperatingPoint]| {
        (0..=shape.delay_margin_cycles).rev().find_map(|kept| {
            let trial = AutoShape { delay_margin_cycles: kept, ..*shape };
            largest_stable(params, spec, points, &trial, fixed_tau_z_per_s).filter(|design| design.omega_per_s >= OMEGA_USEFUL)
        })
    };
    if let Some(design) = with_most_margin(&points) {
        return design;
    }
    // Nothing holds the whole stroke: the stroke ends (dead-volume chambers, the stiffest and
    // most delay-sensitive points) given up, the interior positions kept, as a trajectory that
    // stays a few centimetres from the stops sees it.
    let interior: Vec<OperatingPoint> = points.iter().filter(|p| p.x_m > 0.0 && p.x_m < params.rig.stroke_m).copied().collect();
    if let Some(design) = with_most_margin(&interior) {
        return AutoDesign { ends_given_up: true, ..design };
    }
    // No useful scale is stable: the least-unstable one of the grid from OMEGA_USEFUL up
    // (without a delay margin), never a parked loop.
    let worst = |omega: f64| {
        let rates = rates_at(params, shape, fixed_tau_z_per_s, omega);
        points.iter().map(|p| spec.pole_radius(&rates, p, 1.0)).fold(0.0, f64::max)
    };
    let omega = (0..=GRID)
        .map(|i| OMEGA_MIN * (OMEGA_MAX / OMEGA_MIN).powf(i as f64 / GRID as f64))
        .filter(|&w| w >= OMEGA_USEFUL)
        .map(|w| (w, worst(w)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(OMEGA_USEFUL, |(w, _)| w);
    let rates = rates_at(params, shape, fixed_tau_z_per_s, omega);
    AutoDesign { rates, omega_per_s: omega, stable: false, delay_margin_cycles: 0, box_held: None, ends_given_up: false }
}

fn rates_at(params: &Params, shape: &AutoShape, fixed_tau_z_per_s: Option<f64>, omega: f64) -> LoopRates {
    let lugre = params.controller.kind == crate::config::ControllerKind::Lugre;
    let mut r = rates_for(omega, shape, params.rig.mass_kg, params.friction.sigma0_n_per_m, lugre);
    if let (Some(tz), true) = (fixed_tau_z_per_s, lugre) {
        r.tau_z_per_s = tz;
    }
    r
}

/// The largest ω for which the loop `spec` is stable at `points` with `shape`'s margins, if any
/// ω of the searched range is.
fn largest_stable(
    params: &Params,
    spec: &LoopSpec,
    points: &[OperatingPoint],
    shape: &AutoShape,
    fixed_tau_z_per_s: Option<f64>,
) -> Option<AutoDesign> {
    let late = delayed(spec, shape.delay_margin_cycles);
    // The same criterion as `check(...).stable`, stopping at the first pole outside.
    let stable_at = |omega: f64| {
        let rates = rates_at(params, shape, fixed_tau_z_per_s, omega);
        points.iter().all(|p| {
            [1.0, shape.gain_margin, 1.0 / shape.gain_margin].iter().all(|&g| spec.pole_radius(&rates, p, g) < 1.0)
                && late.pole_radius(&rates, p, 1.0) < 1.0
        })
    };
    let design = |omega: f64| AutoDesign {
        rates: rates_at(params, shape, fixed_tau_z_per_s, omega),
        omega_per_s: omega,
        stable: true,
        delay_margin_cycles: shape.delay_margin_cycles,
        box_held: None,
        ends_given_up: false,
    };
    // The stable set need not start at 0 (too little feedback leaves the pneumatic spring and the
    // observer's slow modes undamped), so scan a geometric grid for the largest stable ω, then
    // refine between it and the next grid point.
    let grid: Vec<f64> = (0..=GRID).map(|i| OMEGA_MIN * (OMEGA_MAX / OMEGA_MIN).powf(i as f64 / GRID as f64)).collect();
    let best = grid.iter().rposition(|&w| stable_at(w))?;
    let mut lo = grid[best];
    let Some(&next) = grid.get(best + 1) else {
        return Some(design(lo));
    };
    let mut hi = next;
    while hi / lo > 1.005 {
        let mid = (lo * hi).sqrt();
        if stable_at(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(design(lo))
}

/// Grid intervals of the scan over ω.
const GRID: usize = 40;

/// Bounds of the scale searched, 1/s.
pub const OMEGA_MIN: f64 = 1.0;
/// The slowest scale a design keeps a delay margin or a box at, 1/s: a loop whose position
/// surface converges over more than 1/3 s is a parked piston for a step, not a design. Three
/// periods of dead time on the rig stand-in hold the delay margin only at ω = 1: the 0.25 m step
/// rose in 2.2 s and ended 34 mm short; without the margin, ω = 6.7 and 0.15 mm.
pub const OMEGA_USEFUL: f64 = 3.0;
pub const OMEGA_MAX: f64 = 1000.0;

/// B̂ = sqrt(B_min B_max) (Eq. 20), or the configured one.
pub fn b_hat_n_per_s_v(params: &Params) -> f64 {
    params.controller.b_hat_n_per_s_v.unwrap_or_else(|| crate::control::input_gain::InputGain::new(&params.rig).geometric_mean_n_per_s_v())
}

/// The loop as `params` run it, for checks.
pub fn loop_spec(params: &Params) -> LoopSpec {
    LoopSpec::new(params, b_hat_n_per_s_v(params))
}

/// The design step: what the stages run besides the validated parameters (profile `auto`: the
/// rates, and τz unless it was set explicitly; the other profiles: nothing designed). A pure
/// function of `params`, so a launcher can run it once and hand the result to every process.
pub fn resolve(params: &Params) -> ResolvedDesign {
    let undesigned = ResolvedDesign { auto: None, tau_z_per_s: params.tau_z_per_s };
    let c = &params.controller;
    if c.profile != crate::config::GainProfile::Auto {
        return undesigned;
    }
    // Every rate given explicitly (a pinned design): nothing is left to design.
    let explicit_tau_z_per_s = params.observer.explicit_tau_z_per_s;
    let lugre = c.kind == crate::config::ControllerKind::Lugre;
    if c.tau1_m_s.is_some() && c.tau2_n.is_some() && c.tau3_n_per_s.is_some() && (explicit_tau_z_per_s.is_some() || !lugre) {
        return undesigned;
    }
    let auto = auto_design(params, &c.auto_shape, explicit_tau_z_per_s);
    let tau_z_per_s = if explicit_tau_z_per_s.is_none() && lugre { auto.rates.tau_z_per_s } else { params.tau_z_per_s };
    ResolvedDesign { auto: Some(auto), tau_z_per_s }
}

impl Params {
    /// `config` validated ([`Params::new`]) and designed ([`resolve`]): the parameters a process
    /// runs when nobody resolved the design for it.
    pub fn designed(config: &crate::config::Config) -> Result<Params, crate::config::params::ParamError> {
        let params = Params::new(config)?;
        let design = resolve(&params);
        Ok(params.with_design(&design))
    }
}
