//! `pneuservo tune`: searches the shape of the auto design (the ratios between its rates, the
//! observer's integral ratio, the gain margin) and the Kalman filter's disturbance rate on the
//! simulator, over a scenario set and a family of plants around the model, for the smallest
//! worst steady-state peak error. Each scenario's error counts relative to its allowance (the
//! 1 Hz sine is limited by the valves' flow to about 4 mm whatever the gains, so raw millimetres
//! would tune for it alone).
//!
//! The scale ω is still chosen by the delay-aware design for each shape, so every candidate is
//! stable with its margin on the model; the search only decides what the linear check cannot:
//! how the loop copes with friction, noise and a plant that is not the model. Each candidate's
//! gains are designed once for the model and pinned for the whole family (a real rig is run
//! with the gains designed for its model).

use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use pneuservo_core::closed_loop::simulate;
use pneuservo_core::config::{Config, ControllerKind};
use pneuservo_core::params::Params;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;
use serde::Serialize;

use crate::robustness::pinned;

/// The default scenario set, TRAJECTORY=ALLOWANCE_MM: the step and the three sines of the paper,
/// each with the steady-state peak error the rig stand-in is asked to stay within.
pub const DEFAULT_SCENARIOS: &str = "step:0.25=0.5;sine:0.15,0.1,0.1=1;sine:0.15,0.1,0.5=2;sine:0.15,0.1,1=6";

/// A scenario of the set.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    pub trajectory: String,
    /// Its error counts as peak / allowance, mm.
    pub allowance_mm: f64,
}

/// Parses `TRAJ[=ALLOWANCE_MM];...` (allowance 1 mm when absent).
pub fn parse_scenarios(text: &str) -> Result<Vec<Scenario>> {
    let mut out = Vec::new();
    for item in text.split(';').map(str::trim).filter(|s| !s.is_empty()) {
        let (trajectory, allowance_mm) = match item.split_once('=') {
            Some((t, a)) => {
                let a: f64 = a.trim().parse().map_err(|_| anyhow::anyhow!("invalid allowance `{a}` in scenario `{item}`: a number of mm > 0"))?;
                if !(a.is_finite() && a > 0.0) {
                    anyhow::bail!("invalid allowance `{a}` in scenario `{item}`: a number of mm > 0");
                }
                (t.trim(), a)
            }
            None => (item, 1.0),
        };
        Trajectory::parse(trajectory).with_context(|| format!("invalid trajectory `{trajectory}` in scenario `{item}`"))?;
        out.push(Scenario { trajectory: trajectory.to_string(), allowance_mm });
    }
    if out.is_empty() {
        anyhow::bail!("invalid scenarios `{text}`: give at least one TRAJECTORY[=ALLOWANCE_MM], separated by `;`");
    }
    Ok(out)
}

/// Saturated fraction allowed in a scenario's steady state.
pub const SATURATION_LIMIT: f64 = 0.05;

/// Scenarios whose valves saturate by flow whatever the gains (the 1 Hz sine: 19 % with ideal
/// sensors): the saturation limit does not apply to them.
fn flow_limited(spec: &str) -> bool {
    spec.starts_with("sine:") && spec.rsplit(',').next().and_then(|f| f.parse::<f64>().ok()).is_some_and(|f| f >= 1.0)
}

/// One plant of the family: a name and the overrides that make it from the model.
#[derive(Debug, Clone, Serialize)]
pub struct Plant {
    pub name: String,
    pub overrides: Vec<String>,
}

/// The family around the model of `config` (validated as `params`): mass ±50 %, valve lag ×0.5
/// and ×2, friction ±30 %.
pub fn family(config: &Config, params: &Params) -> Vec<Plant> {
    let mass_kg = config.rig.mass_kg;
    let lag_s = params.sensors.valve_time_constant_s;
    let plant = |name: &str, overrides: Vec<String>| Plant { name: name.to_string(), overrides };
    let friction = |scale: f64| -> Vec<String> {
        let mut o = Vec::new();
        for (dir, set) in [("extend", &config.friction.extend), ("retract", &config.friction.retract)] {
            o.push(format!("truth.friction.{dir}.static_force_n={}", set.static_force_n * scale));
            o.push(format!("truth.friction.{dir}.coulomb_force_n={}", set.coulomb_force_n * scale));
            o.push(format!("truth.friction.{dir}.viscous_n_s_per_m={}", set.viscous_n_s_per_m * scale));
        }
        o
    };
    let mut plants = vec![
        plant("model", vec![]),
        plant("mass -50 %", vec![format!("truth.rig.mass_kg={}", 0.5 * mass_kg)]),
        plant("mass +50 %", vec![format!("truth.rig.mass_kg={}", 1.5 * mass_kg)]),
    ];
    if lag_s > 0.0 {
        plants.push(plant("valve lag x0.5", vec![format!("sensors.valve_time_constant_s={}", 0.5 * lag_s)]));
        plants.push(plant("valve lag x2", vec![format!("sensors.valve_time_constant_s={}", 2.0 * lag_s)]));
    }
    plants.push(plant("friction -30 %", friction(0.7)));
    plants.push(plant("friction +30 %", friction(1.3)));
    plants
}

/// One scenario on one plant.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub scenario: String,
    pub plant: String,
    pub peak_mm: f64,
    /// peak / the scenario's allowance.
    pub ratio: f64,
    pub saturated_fraction: f64,
}

/// What the search varies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Candidate {
    pub velocity_ratio: f64,
    pub force_ratio: f64,
    pub integral_ratio: f64,
    pub gain_margin: f64,
    /// `estimator.kalman_disturbance_rate_n_per_s`, N/s per sqrt(Hz).
    pub kalman_disturbance_rate_n_per_s: f64,
}

/// A candidate's result.
#[derive(Debug, Clone, Serialize)]
pub struct Score {
    pub candidate: Candidate,
    /// The scale the delay-aware design chose for this shape, 1/s (0: no stable design).
    pub omega_per_s: f64,
    /// Largest steady-state peak error, mm.
    pub worst_mm: f64,
    /// Largest peak / allowance: what the search minimises.
    pub worst_ratio: f64,
    /// Where the worst ratio is.
    pub worst_scenario: String,
    pub worst_plant: String,
    /// Largest saturated fraction over the scenarios the limit applies to.
    pub max_saturated_fraction: f64,
    pub feasible: bool,
    pub cells: Vec<Cell>,
}

impl Score {
    /// What the search minimises: the worst error, with an infeasible candidate behind every
    /// feasible one.
    fn cost(&self) -> f64 {
        let penalty = if self.feasible { 0.0 } else { 1e3 * (1.0 + self.max_saturated_fraction) };
        self.worst_ratio + penalty
    }
}

/// What `tune` is asked to do.
#[derive(Debug, Clone)]
pub struct Task {
    /// The model (with the controller kind and sensors to tune for).
    pub config: Config,
    pub scenarios: Vec<Scenario>,
    pub plants: Vec<Plant>,
    /// Number of candidate shapes evaluated at most.
    pub max_evaluations: usize,
}

impl Candidate {
    /// The candidate that validated parameters run with.
    pub fn of(params: &Params) -> Candidate {
        let shape = params.controller.auto_shape;
        Candidate {
            velocity_ratio: shape.velocity_ratio,
            force_ratio: shape.force_ratio,
            integral_ratio: shape.integral_ratio,
            gain_margin: shape.gain_margin,
            kalman_disturbance_rate_n_per_s: params.estimator.kalman.disturbance_rate_n_per_s,
        }
    }
}

/// `config` with the candidate's keys set.
pub fn with_candidate(config: &Config, c: &Candidate) -> Config {
    let mut config = config.clone();
    config.controller.auto_velocity_ratio = c.velocity_ratio;
    config.controller.auto_force_ratio = c.force_ratio;
    config.controller.auto_gain_margin = c.gain_margin;
    config.observer.auto_integral_ratio = c.integral_ratio;
    config.estimator.kalman_disturbance_rate_n_per_s = Some(c.kalman_disturbance_rate_n_per_s);
    config
}

/// Runs every scenario on every plant with the design of `candidate`.
pub fn evaluate(task: &Task, candidate: &Candidate) -> Result<Score> {
    let config = with_candidate(&task.config, candidate);
    let params = Params::new(&config)?;
    let omega_per_s = params.controller.auto.filter(|a| a.stable).map_or(0.0, |a| a.omega_per_s);
    // One design per scenario (the gains depend on the reference's bounds), pinned for the family.
    let designs: Vec<(&Scenario, Trajectory, Config)> = task
        .scenarios
        .par_iter()
        .map(|scenario| -> Result<(&Scenario, Trajectory, Config)> {
            let trajectory = Trajectory::parse(&scenario.trajectory)?;
            let pinned_config = pinned(&config, &trajectory)?;
            Ok((scenario, trajectory, pinned_config))
        })
        .collect::<Result<_>>()?;
    let jobs: Vec<(&(&Scenario, Trajectory, Config), &Plant)> =
        designs.iter().flat_map(|d| task.plants.iter().map(move |p| (d, p))).collect();
    let cells: Vec<Cell> = jobs
        .par_iter()
        .map(|((scenario, trajectory, pinned_config), plant)| -> Result<Cell> {
            let run_config = pinned_config.with_overrides(&plant.overrides)?;
            let run = simulate(&Params::new(&run_config)?, trajectory, None)?;
            let peak_mm = run.metrics.ss_peak_error_m * 1e3;
            Ok(Cell {
                scenario: scenario.trajectory.clone(),
                plant: plant.name.clone(),
                peak_mm,
                ratio: peak_mm / scenario.allowance_mm,
                saturated_fraction: run.metrics.saturated_fraction,
            })
        })
        .collect::<Result<_>>()?;
    let worst = cells.iter().max_by(|a, b| a.ratio.total_cmp(&b.ratio)).context("an empty scenario set")?;
    let worst_mm = cells.iter().map(|c| c.peak_mm).fold(0.0, f64::max);
    let max_saturated_fraction =
        cells.iter().filter(|c| !flow_limited(&c.scenario)).map(|c| c.saturated_fraction).fold(0.0, f64::max);
    Ok(Score {
        candidate: *candidate,
        omega_per_s,
        worst_mm,
        worst_ratio: worst.ratio,
        worst_scenario: worst.scenario.clone(),
        worst_plant: worst.plant.clone(),
        max_saturated_fraction,
        feasible: omega_per_s > 0.0 && max_saturated_fraction < SATURATION_LIMIT && worst.ratio.is_finite(),
        cells,
    })
}

/// The searched box, in log coordinates: (low, high) of each parameter of a [`Candidate`].
const BOX: [(f64, f64); DIMS] = [(1.0, 16.0), (2.0, 20.0), (0.005, 0.5), (1.0, 2.0), (0.3, 300.0)];
const DIMS: usize = 5;
/// The integral ratio's place in [`BOX`] (plain MSS has no observer to tune).
const INTEGRAL: usize = 2;

/// A point of the unit cube → a candidate.
fn candidate_at(u: &[f64; DIMS], base: &Candidate, lugre: bool) -> Candidate {
    let at = |i: usize| {
        let (lo, hi) = BOX[i];
        lo * (hi / lo).powf(u[i].clamp(0.0, 1.0))
    };
    Candidate {
        velocity_ratio: at(0),
        force_ratio: at(1),
        integral_ratio: if lugre { at(INTEGRAL) } else { base.integral_ratio },
        gain_margin: at(3),
        kalman_disturbance_rate_n_per_s: at(4),
    }
}

fn unit_of(c: &Candidate) -> [f64; DIMS] {
    let v = [c.velocity_ratio, c.force_ratio, c.integral_ratio.max(BOX[INTEGRAL].0), c.gain_margin, c.kalman_disturbance_rate_n_per_s];
    std::array::from_fn(|i| ((v[i] / BOX[i].0).ln() / (BOX[i].1 / BOX[i].0).ln()).clamp(0.0, 1.0))
}

/// The i-th point of the Halton sequence in bases 2, 3, 5, 7: an even spread over the cube.
fn halton(i: usize) -> [f64; DIMS] {
    let radical = |mut n: usize, base: usize| {
        let (mut f, mut r) = (1.0, 0.0);
        while n > 0 {
            f /= base as f64;
            r += f * (n % base) as f64;
            n /= base;
        }
        r
    };
    [radical(i + 1, 2), radical(i + 1, 3), radical(i + 1, 5), radical(i + 1, 7), radical(i + 1, 11)]
}

/// The search's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub controller: String,
    pub scenarios: Vec<Scenario>,
    pub plants: Vec<Plant>,
    pub evaluations: usize,
    pub wall_s: f64,
    pub default_worst_mm: f64,
    pub tuned_worst_mm: f64,
    pub default: Score,
    pub tuned: Score,
}

/// Evaluates the default shape, an even spread of the box, then a pattern search around the best
/// with a halving step.
pub fn search(task: &Task, progress: &ProgressBar) -> Result<Outcome> {
    let started = Instant::now();
    let params = Params::new(&task.config)?;
    let base = Candidate::of(&params);
    let lugre = params.controller.kind == ControllerKind::Lugre;
    let dims: Vec<usize> = (0..DIMS).filter(|&d| lugre || d != INTEGRAL).collect();
    let spread = (task.max_evaluations / 3).clamp(1, 32);
    progress.set_length(task.max_evaluations as u64);
    let mut evaluations = 1usize;
    let run_batch = |points: Vec<[f64; DIMS]>| -> Result<Vec<([f64; DIMS], Score)>> {
        points
            .into_par_iter()
            .map(|u| {
                let score = evaluate(task, &candidate_at(&u, &base, lugre));
                progress.inc(1);
                score.map(|s| (u, s))
            })
            .collect::<Result<_>>()
    };
    let default = evaluate(task, &base)?;
    progress.inc(1);
    let mut best = (unit_of(&base), default.clone());
    evaluations += spread;
    for (u, s) in run_batch((0..spread).map(halton).collect())? {
        if s.cost() < best.1.cost() {
            best = (u, s);
        }
    }
    let mut step = 0.125;
    while step >= 1.0 / 64.0 && evaluations + 2 * dims.len() <= task.max_evaluations {
        let neighbours: Vec<[f64; DIMS]> = dims
            .iter()
            .flat_map(|&d| {
                [-step, step].map(|delta| {
                    let mut u = best.0;
                    u[d] = (u[d] + delta).clamp(0.0, 1.0);
                    u
                })
            })
            .collect();
        evaluations += neighbours.len();
        let mut moved = false;
        for (u, s) in run_batch(neighbours)? {
            if s.cost() < best.1.cost() {
                best = (u, s);
                moved = true;
            }
        }
        if !moved {
            step /= 2.0;
        }
    }
    progress.finish_and_clear();
    Ok(Outcome {
        controller: match params.controller.kind {
            ControllerKind::Mss => "mss".to_string(),
            ControllerKind::Lugre => "lugre".to_string(),
        },
        scenarios: task.scenarios.clone(),
        plants: task.plants.clone(),
        evaluations,
        wall_s: started.elapsed().as_secs_f64(),
        default_worst_mm: default.worst_mm,
        tuned_worst_mm: best.1.worst_mm,
        default,
        tuned: best.1,
    })
}

/// The TOML fragment `--config` accepts: the tuned keys, with where they came from.
pub fn fragment(outcome: &Outcome, sensors: &str) -> String {
    let t = &outcome.tuned;
    let c = &t.candidate;
    format!(
        "# pneuservo tune: controller {}, sensors {sensors}, {} evaluations in {:.0} s.\n\
         # Scenarios: {}. Plants: {}.\n\
         # Worst peak / allowance: default {:.3} ({} on {}), tuned {:.3} ({} on {}); worst peak default {:.3} mm, tuned {:.3} mm.\n\
         # The delay-aware design (controller.profile = \"auto\") picks the scale for this shape: {:.1} /s.\n\
         [controller]\n\
         auto_velocity_ratio = {}\n\
         auto_force_ratio = {}\n\
         auto_gain_margin = {}\n\n\
         [observer]\n\
         auto_integral_ratio = {}\n\n\
         [estimator]\n\
         kalman_disturbance_rate_n_per_s = {}\n",
        outcome.controller,
        outcome.evaluations,
        outcome.wall_s,
        outcome.scenarios.iter().map(|s| format!("{} ({} mm)", s.trajectory, s.allowance_mm)).collect::<Vec<_>>().join(", "),
        outcome.plants.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", "),
        outcome.default.worst_ratio,
        outcome.default.worst_scenario,
        outcome.default.worst_plant,
        t.worst_ratio,
        t.worst_scenario,
        t.worst_plant,
        outcome.default.worst_mm,
        t.worst_mm,
        t.omega_per_s,
        round4(c.velocity_ratio),
        round4(c.force_ratio),
        round4(c.gain_margin),
        round4(c.integral_ratio),
        round4(c.kalman_disturbance_rate_n_per_s),
    )
}

/// Four significant digits: what the search can resolve.
fn round4(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(3 - v.abs().log10().floor() as i32);
    (v * scale).round() / scale
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::new(0);
    if let Ok(style) = ProgressStyle::with_template("tune {bar:40} {pos}/{len} candidates, {elapsed} elapsed, ~{eta} left") {
        bar.set_style(style);
    }
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_cube_maps_onto_the_box_and_back() {
        let base = Candidate { velocity_ratio: 4.0, force_ratio: 7.0, integral_ratio: 0.05, gain_margin: 1.1, kalman_disturbance_rate_n_per_s: 3.0 };
        let back = candidate_at(&unit_of(&base), &base, true);
        for (a, b) in [(back.velocity_ratio, 4.0), (back.force_ratio, 7.0), (back.integral_ratio, 0.05), (back.gain_margin, 1.1), (back.kalman_disturbance_rate_n_per_s, 3.0)] {
            assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
        }
        // Plain MSS keeps its integral ratio (it has no observer to tune).
        assert_eq!(candidate_at(&[0.9; DIMS], &base, false).integral_ratio, 0.05);
    }

    #[test]
    fn scenarios_parse_with_and_without_allowance_and_bad_ones_are_named() {
        let s = parse_scenarios(DEFAULT_SCENARIOS).expect("default");
        assert_eq!(s.len(), 4);
        assert_eq!((s[0].trajectory.as_str(), s[0].allowance_mm), ("step:0.25", 0.5));
        assert_eq!(parse_scenarios("sine:0.15,0.1,0.1").expect("plain")[0].allowance_mm, 1.0);
        let e = format!("{:#}", parse_scenarios("step:0.25=-1").expect_err("negative"));
        assert!(e.contains("`-1`") && e.contains("> 0"), "{e}");
        let e = format!("{:#}", parse_scenarios("wave:1=2").expect_err("bad trajectory"));
        assert!(e.contains("wave:1"), "{e}");
        assert!(parse_scenarios(" ; ").is_err());
    }

    #[test]
    fn the_one_hertz_sine_is_exempt_from_the_saturation_limit() {
        assert!(flow_limited("sine:0.15,0.1,1"));
        assert!(!flow_limited("sine:0.15,0.1,0.5"));
        assert!(!flow_limited("step:0.25"));
    }

    #[test]
    fn the_fragment_is_a_config_that_loads_with_the_tuned_shape() {
        let score = |v: f64| Score {
            candidate: Candidate {
                velocity_ratio: v,
                force_ratio: 5.123456,
                integral_ratio: 0.02,
                gain_margin: 1.3,
                kalman_disturbance_rate_n_per_s: 12.0,
            },
            omega_per_s: 40.0,
            worst_mm: 1.0,
            worst_ratio: 1.0,
            worst_scenario: "step:0.25".into(),
            worst_plant: "model".into(),
            max_saturated_fraction: 0.0,
            feasible: true,
            cells: vec![],
        };
        let outcome = Outcome {
            controller: "lugre".into(),
            scenarios: vec![Scenario { trajectory: "step:0.25".into(), allowance_mm: 0.5 }],
            plants: vec![],
            evaluations: 3,
            wall_s: 1.0,
            default_worst_mm: 2.0,
            tuned_worst_mm: 1.0,
            default: score(4.0),
            tuned: score(2.5),
        };
        let config = Config::from_toml_str(&fragment(&outcome, "rig")).expect("loads");
        assert_eq!(config.controller.auto_velocity_ratio, 2.5);
        assert_eq!(config.controller.auto_force_ratio, 5.123);
        assert_eq!(config.observer.auto_integral_ratio, 0.02);
        assert_eq!(config.estimator.kalman_disturbance_rate_n_per_s, Some(12.0));
        Params::new(&config).expect("valid");
    }
}
