//! Means over noise seeds for the report: one seed's steady-state peak error on the rig stand-in
//! varies by about ±25 %, so the report quotes means, as `pneuservo sim --seeds` does.

use anyhow::{Context, Result};
use pneuservo_core::config::params::Params;
use pneuservo_core::simulation::closed_loop::{simulate, Run};
use pneuservo_core::simulation::metrics::Metrics;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

/// Noise seeds of every mean in the report.
pub const SEEDS: u64 = 6;

/// The mean of each metric over the seeds (the rise time only where every seed has one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedMean {
    pub ss_peak_error_m: f64,
    pub ss_rms_error_m: f64,
    pub saturated_fraction: f64,
    pub mean_abs_du_v: f64,
    pub rise_time_s: Option<f64>,
}

impl SeedMean {
    pub fn of(runs: &[Metrics]) -> SeedMean {
        let n = runs.len().max(1) as f64;
        let mean = |f: fn(&Metrics) -> f64| runs.iter().map(f).sum::<f64>() / n;
        let rises: Option<Vec<f64>> = runs.iter().map(|m| m.rise_time_s).collect();
        SeedMean {
            ss_peak_error_m: mean(|m| m.ss_peak_error_m),
            ss_rms_error_m: mean(|m| m.ss_rms_error_m),
            saturated_fraction: mean(|m| m.saturated_fraction),
            mean_abs_du_v: mean(|m| m.mean_abs_du_v),
            rise_time_s: rises.filter(|r| !r.is_empty()).map(|r| r.iter().sum::<f64>() / r.len() as f64),
        }
    }
}

/// `params` with noise seed `sensors.seed + k`, for the model's sensors and the plant's alike
/// (the design does not depend on the seed).
pub fn with_seed(params: &Params, k: u64) -> Params {
    let mut p = params.clone();
    p.sensors.seed = params.sensors.seed.wrapping_add(k);
    p.truth.sensors.seed = p.sensors.seed;
    p
}

/// Runs `trajectory` over [`SEEDS`] seeds in parallel; `keep` picks what of each run to keep
/// (its first argument is the seed's index, 0 for the config's own seed).
pub fn runs<T: Send>(params: &Params, trajectory: &Trajectory, duration_s: Option<f64>, keep: impl Fn(u64, Run) -> T + Sync) -> Result<Vec<T>> {
    (0..SEEDS)
        .into_par_iter()
        .map(|k| {
            let p = with_seed(params, k);
            let run = simulate(&p, trajectory, duration_s).with_context(|| format!("{trajectory}, seed {}", p.sensors.seed))?;
            Ok(keep(k, run))
        })
        .collect()
}

/// The mean metrics of `trajectory` over [`SEEDS`] seeds.
pub fn mean(params: &Params, trajectory: &Trajectory) -> Result<SeedMean> {
    Ok(SeedMean::of(&runs(params, trajectory, None, |_, r| r.metrics)?))
}
