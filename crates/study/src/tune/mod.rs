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
//!
//! What is tuned and how one candidate is scored live here; the scenario set and the plant
//! family (`scenarios`), the search over the box (`search`) and the TOML it prints (`fragment`)
//! have a file each.

mod fragment;
mod scenarios;
mod search;

use anyhow::{Context, Result};
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;
use serde::Serialize;

use self::scenarios::flow_limited;
use crate::robustness::pinned;

pub use self::fragment::fragment;
pub use self::scenarios::{family, parse_scenarios, Plant, Scenario, DEFAULT_SCENARIOS, SATURATION_LIMIT};
pub use self::search::{progress_bar, search, Outcome};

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
    /// The scale the delay-aware design chose for this shape, 1/s (0: no design stable with the
    /// shape's delay margin).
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
    pub(super) fn cost(&self) -> f64 {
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
    let params = Params::designed(&config)?;
    // A shape whose design had to give up part of the delay margin counts as having none.
    let asked = params.controller.auto_shape.delay_margin_cycles;
    let omega_per_s = params.controller.auto.filter(|a| a.stable && a.delay_margin_cycles == asked).map_or(0.0, |a| a.omega_per_s);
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
            let run = simulate(&Params::designed(&run_config)?, trajectory, None)?;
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
