//! `pneuservo design`: the designed gains and the stability of the linearised sampled loop over
//! the stroke, so an engineer sees before a run whether a design will limit-cycle.

use std::io::Write;

use anyhow::Result;
use pneuservo_core::control::controller_for;
use pneuservo_core::design::robust::{self, BoxCheck};
use pneuservo_core::design::{check, loop_spec, operating_points, AutoShape, LoopCheck};
use pneuservo_core::design::uncertainty::PlantVariant;
use pneuservo_core::control::gains::MssGains;
use pneuservo_core::config::params::Params;
use pneuservo_core::design::sampled_loop::LoopRates;
use serde::Serialize;

use crate::model::Model;

/// The gains as `design --json` and `sim --json` print them.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct GainsJson {
    pub tau1_m_s: f64,
    pub tau2_n: f64,
    pub tau3_n_per_s: f64,
    pub tau_z_per_s: f64,
    pub b_hat_n_per_s_v: f64,
    pub theta1_m: f64,
    pub theta2_m_s: f64,
    pub theta3_n: f64,
    /// τ1/θ1, 1/s.
    pub rate1_per_s: f64,
    /// τ2/(θ2 M), 1/s.
    pub rate2_per_s: f64,
    /// τ3/θ3, 1/s.
    pub rate3_per_s: f64,
    /// "state" (B(x, p, sign u)) or "constant" (B̂).
    pub input_gain: &'static str,
    pub friction_feedforward: bool,
}

impl GainsJson {
    pub fn new(params: &Params, g: &MssGains) -> GainsJson {
        let options = params.controller.options;
        GainsJson {
            tau1_m_s: g.tau1_m_s,
            tau2_n: g.tau2_n,
            tau3_n_per_s: g.tau3_n_per_s,
            tau_z_per_s: if params.controller.kind == pneuservo_core::config::ControllerKind::Lugre { params.tau_z_per_s } else { 0.0 },
            b_hat_n_per_s_v: g.b_hat_n_per_s_v,
            theta1_m: g.theta1_m,
            theta2_m_s: g.theta2_m_s,
            theta3_n: g.theta3_n,
            rate1_per_s: g.tau1_m_s / g.theta1_m,
            rate2_per_s: g.tau2_n / g.theta2_m_s / params.rig.mass_kg,
            rate3_per_s: g.tau3_n_per_s / g.theta3_n,
            input_gain: if options.state_input_gain { "state" } else { "constant" },
            friction_feedforward: options.friction_feedforward,
        }
    }
}

#[derive(Debug, Serialize)]
struct PositionJson {
    x_m: f64,
    max_pole_radius: f64,
}

#[derive(Debug, Serialize)]
struct DesignJson {
    profile: String,
    controller: String,
    estimator: String,
    period_us: u64,
    valve_time_constant_s: f64,
    dead_time_cycles: u32,
    gains: GainsJson,
    max_loop_gain: f64,
    max_pole_radius: f64,
    max_pole_radius_at_margin: f64,
    max_pole_radius_at_delay_margin: f64,
    gain_margin: f64,
    delay_margin_cycles: usize,
    /// The delay margin the configuration asked for (`controller.auto_delay_margin_cycles`);
    /// more than `delay_margin_cycles` when no design was stable with it.
    delay_margin_cycles_asked: usize,
    stable: bool,
    /// Largest |z| of the fast poles (|ln z| / Ts >= ω/2) for the model: the margin figure that
    /// moves with the loop's speed (max_pole_radius is the slow integrator's, near 1 for any ω).
    fast_pole_radius: f64,
    /// Every plant of `[design.uncertainty]` (vertices and interior points) stable with these gains.
    box_stable: bool,
    box_max_pole_radius: f64,
    box_fast_pole_radius: f64,
    box_plants: usize,
    /// The plant of the box with the largest |z|.
    box_worst_vertex: VariantJson,
    /// What the auto design gave up of the box (empty: it holds the whole box).
    box_given_up: Vec<String>,
    positions: Vec<PositionJson>,
}

#[derive(Debug, Serialize)]
struct VariantJson {
    supply_pressure_pa: f64,
    mass_scale: f64,
    friction_scale: f64,
    valve_lag_scale: f64,
    extra_dead_time_periods: usize,
    description: String,
}

impl VariantJson {
    fn new(v: &PlantVariant) -> VariantJson {
        VariantJson {
            supply_pressure_pa: v.supply_pa,
            mass_scale: v.mass_scale,
            friction_scale: v.friction_scale,
            valve_lag_scale: v.valve_lag_scale,
            extra_dead_time_periods: v.extra_dead_time_periods,
            description: v.to_string(),
        }
    }
}

/// The designed gains checked over the box: (for the model alone, over the whole box asked).
pub fn box_checks(p: &Params, rates: &LoopRates) -> (BoxCheck, BoxCheck) {
    let spec = loop_spec(p);
    let model = robust::check_box(&robust::cases(p, &spec, &p.uncertainty.shrunk(0.0)), rates);
    let whole = robust::check_box(&robust::cases(p, &spec, &p.uncertainty), rates);
    (model, whole)
}

/// A warning for `sim` and `up` when the auto design is not stable for the model, or holds only
/// part of the box (None: nothing to say).
pub fn warning(p: &Params) -> Option<String> {
    let auto = p.controller.auto?;
    if !auto.stable {
        // The design's verdict says it (`Verdict`), once, where the command acts on it.
        return Some(format!("note: no auto design is stable for this model; this is the least-unstable one (tau1/theta1 = {:.1} /s)", auto.omega_per_s));
    }
    let gave_up = given_up(p);
    (!gave_up.is_empty()).then(|| {
        format!("note: the auto design does not hold the whole [design.uncertainty] box ({} range(s) given up; `pneuservo design` names them)", gave_up.len())
    })
}

/// What the auto design gave up of the box, one line per range.
pub fn given_up(p: &Params) -> Vec<String> {
    if p.controller.auto.is_some_and(|a| a.ends_given_up) {
        return vec!["the stroke ends (x = 0 and x = L: no scale is stable there; the design holds the interior positions) and the whole box".to_string()];
    }
    match p.controller.auto.and_then(|a| a.box_held) {
        Some(held) => robust::given_up(&p.uncertainty, &held),
        None if p.controller.auto.is_some_and(|a| !a.stable) => vec!["the whole box: not even the model is stable".to_string()],
        None => Vec::new(),
    }
}

/// The designed gains, their check, and the margins it was checked with, for a model.
pub fn evaluate(model: &Model) -> (GainsJson, LoopCheck, AutoShape) {
    let p = &model.params;
    let controller = controller_for(p, &model.trajectory);
    let gains = GainsJson::new(p, controller.gains());
    // An auto design that had to give up part of its delay margin is checked with what it kept.
    let shape = match p.controller.auto {
        Some(auto) => AutoShape { delay_margin_cycles: auto.delay_margin_cycles, ..p.controller.auto_shape },
        None => p.controller.auto_shape,
    };
    let rates = LoopRates::from_gains(controller.gains(), gains.tau_z_per_s);
    let checked = check(&loop_spec(p), &rates, &operating_points(p), &shape);
    (gains, checked, shape)
}

/// What `design` concludes about a design, for the commands that act on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Stable with the gain and delay margins it was checked with.
    Stable,
    /// Stable at the model, but not with the margins: it may limit-cycle on a plant a little off.
    NotWithMargin { max_pole_radius_at_margin: f64 },
    /// A pole of the linearised sampled loop outside the unit circle: it will limit-cycle.
    Unstable { max_pole_radius: f64 },
}

impl Verdict {
    pub fn of(c: &LoopCheck) -> Verdict {
        if c.stable {
            Verdict::Stable
        } else if c.max_pole_radius < 1.0 {
            Verdict::NotWithMargin { max_pole_radius_at_margin: c.max_pole_radius_at_margin.max(c.max_pole_radius_at_delay_margin) }
        } else {
            Verdict::Unstable { max_pole_radius: c.max_pole_radius }
        }
    }

    /// The verdict of the model's design.
    pub fn of_model(model: &Model) -> Verdict {
        Verdict::of(&evaluate(model).1)
    }

    pub fn is_unstable(self) -> bool {
        matches!(self, Verdict::Unstable { .. })
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Verdict::Stable => write!(f, "stable with margin"),
            Verdict::NotWithMargin { max_pole_radius_at_margin } => {
                write!(f, "stable at the model but not with margin (largest |z| with the margins {max_pole_radius_at_margin:.4})")
            }
            Verdict::Unstable { max_pole_radius } => {
                write!(f, "UNSTABLE (largest |z| of the linearised sampled loop {max_pole_radius:.4} >= 1: it will limit-cycle)")
            }
        }
    }
}

/// The error for an unstable design, for `design` (non-zero exit) and the commands that refuse one.
pub fn unstable_design(verdict: Verdict) -> anyhow::Error {
    anyhow::anyhow!("the design is {verdict}; see `pneuservo design` with the same flags")
}

/// Prints the design report; an unstable design is an error (after the report), so the exit
/// code says it to scripts.
pub fn run(model: &Model, json: bool, out: &mut dyn Write) -> Result<()> {
    report(model, json, out)?;
    match Verdict::of_model(model) {
        verdict @ Verdict::Unstable { .. } => Err(unstable_design(verdict)),
        _ => Ok(()),
    }
}

fn report(model: &Model, json: bool, out: &mut dyn Write) -> Result<()> {
    let p = &model.params;
    let (gains, c, checked_with) = evaluate(model);
    let (margin, delay_margin) = (checked_with.gain_margin, checked_with.delay_margin_cycles);
    let asked = p.controller.auto_shape.delay_margin_cycles;
    let rates = LoopRates::from_gains(controller_for(p, &model.trajectory).gains(), gains.tau_z_per_s);
    let (nominal, whole) = box_checks(p, &rates);
    let gave_up = given_up(p);
    if json {
        let j = DesignJson {
            profile: format!("{:?}", p.controller.profile).to_lowercase(),
            controller: format!("{:?}", p.controller.kind).to_lowercase(),
            estimator: p.estimator.kind.to_string(),
            period_us: p.period.ns / 1000,
            valve_time_constant_s: p.sensors.valve_time_constant_s,
            dead_time_cycles: p.sensors.valve_dead_time_cycles,
            gains,
            max_loop_gain: c.max_loop_gain,
            max_pole_radius: c.max_pole_radius,
            max_pole_radius_at_margin: c.max_pole_radius_at_margin,
            max_pole_radius_at_delay_margin: c.max_pole_radius_at_delay_margin,
            gain_margin: margin,
            delay_margin_cycles: delay_margin,
            delay_margin_cycles_asked: asked,
            stable: c.stable,
            fast_pole_radius: nominal.fast_pole_radius,
            box_stable: whole.stable,
            box_max_pole_radius: whole.max_pole_radius,
            box_fast_pole_radius: whole.fast_pole_radius,
            box_plants: whole.plants,
            box_worst_vertex: VariantJson::new(&whole.worst),
            box_given_up: gave_up,
            positions: c.radius_by_position.iter().map(|&(x_m, r)| PositionJson { x_m, max_pole_radius: r }).collect(),
        };
        writeln!(out, "{}", serde_json::to_string(&j)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "pneuservo design: {:?} controller, {:?} gains, {} estimator, Ts {} µs, valve lag {} ms, dead time {} cycle(s)",
        p.controller.kind,
        p.controller.profile,
        p.estimator.kind,
        p.period.ns / 1000,
        p.sensors.valve_time_constant_s * 1e3,
        p.sensors.valve_dead_time_cycles
    )?;
    writeln!(
        out,
        "  gains        tau1 {:.4} m/s, tau2 {:.3} N, tau3 {:.2} N/s, tau_z {:.4} /s, input gain {}{}",
        gains.tau1_m_s,
        gains.tau2_n,
        gains.tau3_n_per_s,
        gains.tau_z_per_s,
        gains.input_gain,
        if gains.input_gain == "constant" { format!(" (B_hat {:.1} N/(s V))", gains.b_hat_n_per_s_v) } else { String::new() }
    )?;
    writeln!(
        out,
        "  rates        tau1/theta1 {:.1} /s, tau2/(theta2 M) {:.1} /s, tau3/theta3 {:.1} /s",
        gains.rate1_per_s, gains.rate2_per_s, gains.rate3_per_s
    )?;
    writeln!(out, "  per-sample force-loop gain, worst over the stroke: {:.3}", c.max_loop_gain)?;
    writeln!(out, "  largest |z| of the linearised sampled loop's poles (nominal, every pressure level, both directions, stick and slide):")?;
    for (x, r) in &c.radius_by_position {
        writeln!(out, "    x = {:.3} m   |z| = {:.5}{}", x, r, if *r >= 1.0 { "   UNSTABLE" } else { "" })?;
    }
    writeln!(
        out,
        "  max |z| nominal {:.5}, with B x/÷ {margin}: {:.5}, with {delay_margin} more period(s) of dead time: {:.5}",
        c.max_pole_radius, c.max_pole_radius_at_margin, c.max_pole_radius_at_delay_margin
    )?;
    writeln!(out, "  fast modes   largest |z| of the poles faster than tau1/theta1 / 2: {:.5} (the model)", nominal.fast_pole_radius)?;
    writeln!(
        out,
        "  box          {} plants of [design.uncertainty]: max |z| {:.5}, fast modes {:.5}, {}",
        whole.plants,
        whole.max_pole_radius,
        whole.fast_pole_radius,
        if whole.stable { "stable at every one".to_string() } else { format!("UNSTABLE, worst: {}", whole.worst) }
    )?;
    for line in &gave_up {
        writeln!(out, "  gave up      {line}")?;
    }
    if delay_margin < asked {
        writeln!(
            out,
            "  note         no design is stable with {asked} more period(s) of dead time than the model's: this one keeps {delay_margin}"
        )?;
    }
    if c.stable {
        writeln!(out, "  verdict      stable with gain margin {margin} and delay margin {delay_margin} period(s) at every operating point")?;
    } else if c.max_pole_radius < 1.0 {
        writeln!(
            out,
            "  verdict      NOT STABLE WITH MARGIN: stable nominally, but B x/÷ {margin} or {delay_margin} more period(s) of dead time put poles outside the unit circle"
        )?;
    } else {
        writeln!(out, "  verdict      UNSTABLE: this design will limit-cycle (a pole outside the unit circle)")?;
    }
    Ok(())
}
