//! The search: the default shape, an even (Halton) spread of the box in log coordinates, then a
//! pattern search around the best with a halving step.

use std::time::Instant;

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use pneuservo_core::config::ControllerKind;
use pneuservo_core::config::params::Params;
use rayon::prelude::*;
use serde::Serialize;

use super::{evaluate, Candidate, Plant, Scenario, Score, Task};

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
    let params = Params::designed(&task.config)?;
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
    // What the pattern search could not use (fewer than 2 per dimension left) goes to more of the
    // spread, so `--evaluations N` evaluates N shapes.
    let rest = task.max_evaluations.saturating_sub(evaluations);
    for (u, s) in run_batch((spread..spread + rest).map(halton).collect())? {
        if s.cost() < best.1.cost() {
            best = (u, s);
        }
    }
    evaluations += rest;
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
}
