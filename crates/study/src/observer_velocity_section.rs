//! The report's comparison of what the friction compensation runs on (issue item 2b): the LuGre
//! observer on the Kalman velocity (the paper's), on the reference's velocity beyond the map's
//! Stribeck part (the default), on the reference's velocity (desired compensation, as in Yao's
//! DCARC), on a blend of the two, and the default with s3 on the force predicted over the dead
//! time. Rig stand-in, MSS + LuGre, the default design; means over
//! [`crate::seeds::SEEDS`] noise seeds.

use std::fmt::Write as _;

use anyhow::Result;
use pneuservo_core::config::params::Params;
use pneuservo_core::config::{Config, ControllerKind};
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

use crate::seeds::{SeedMean, SEEDS};

/// The scenarios: the step, both sines, and a slow move whose speed is under v_s.
pub const SCENARIOS: [&str; 4] = ["step:0.25", "sine:0.15,0.1,0.1", "sine:0.15,0.1,0.5", "trapezoid:0.1,0.2,0.005"];

/// The rows: a name and the `--set` overrides of the default that make it.
pub const VARIANTS: [(&str, &[&str]); 6] = [
    ("the Kalman velocity x̂2 (the paper's)", &["observer.velocity=estimate"]),
    ("ẋ1d beyond the map's Stribeck part, x̂2 within it (the default)", &[]),
    ("a blend, b = 1 mm/s", &["observer.velocity=blend", "observer.velocity_blend_m_s=0.001"]),
    ("a blend, b = 3 mm/s", &["observer.velocity=blend", "observer.velocity_blend_m_s=0.003"]),
    ("the reference's velocity ẋ1d", &["observer.velocity=desired"]),
    ("the default, and s3 on the force predicted over the dead time", &["controller.force_prediction=true"]),
];

#[derive(Debug, Clone)]
pub struct VelocityRow {
    pub name: &'static str,
    pub sets: &'static [&'static str],
    /// In the order of [`SCENARIOS`].
    pub results: Vec<SeedMean>,
}

/// Runs every variant on every scenario. Each variant is designed from its own config (the
/// velocity the observer runs on does not enter the design; the force prediction does).
pub fn run(base: &Config) -> Result<Vec<VelocityRow>> {
    let trajectories = SCENARIOS.iter().map(|s| Trajectory::parse(s)).collect::<Result<Vec<_>, _>>()?;
    let params = VARIANTS
        .iter()
        .map(|(_, sets)| -> Result<Params> {
            let config = crate::rig_study::rig(base, ControllerKind::Lugre).with_overrides(&sets.iter().map(|s| s.to_string()).collect::<Vec<_>>())?;
            Ok(Params::designed(&config)?)
        })
        .collect::<Result<Vec<_>>>()?;
    let jobs: Vec<(usize, usize)> = (0..VARIANTS.len()).flat_map(|v| (0..SCENARIOS.len()).map(move |s| (v, s))).collect();
    let means = jobs.par_iter().map(|&(v, s)| crate::seeds::mean(&params[v], &trajectories[s])).collect::<Result<Vec<_>>>()?;
    Ok(VARIANTS
        .iter()
        .enumerate()
        .map(|(v, (name, sets))| VelocityRow { name, sets, results: means[v * SCENARIOS.len()..(v + 1) * SCENARIOS.len()].to_vec() })
        .collect())
}

fn cell(m: &SeedMean) -> String {
    let sat = if m.saturated_fraction >= 0.05 { format!(" ({:.0} % sat.)", m.saturated_fraction * 100.0) } else { String::new() };
    format!("{:.2}{sat}", m.ss_peak_error_m * 1e3)
}

pub fn markdown(rows: &[VelocityRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## What the friction compensation runs on\n");
    let _ = writeln!(
        out,
        "Rig stand-in, MSS + LuGre, the default design. The observer's velocity (`observer.velocity`): the Kalman filter's x̂2, whose noise (about 3 mm/s RMS) is comparable to the Stribeck velocities v_s = 10-15 mm/s; the reference's ẋ1d, which has none; the blend ẋ1d + e e²/(e² + b²), e = x̂2 − ẋ1d, which takes ẋ1d where the two agree within b; or `beyond_stribeck`, x̂2 + λ (ẋ1d − x̂2) with λ = exp(−(S(ẋ1d) + S(x̂2))/0.05 N), S the Stribeck part of the map, (F_st − F_cl) exp(−(|v|/v_s)^n), and λ = 0 across a sign change: ẋ1d only where the map is flat at both. Steady-state peak error [mm], mean over {SEEDS} noise seeds; mean |Δu| of the 0.1 Hz sine.\n"
    );
    let _ = writeln!(out, "| the observer runs on | --set | {} | mean abs du, 0.1 Hz [V] |", SCENARIOS.join(" | "));
    let _ = writeln!(out, "|---|---|{}---|", "---|".repeat(SCENARIOS.len()));
    for r in rows {
        let cells: Vec<String> = r.results.iter().map(cell).collect();
        let _ = writeln!(out, "| {} | `{}` | {} | {:.3} |", r.name, r.sets.join(" "), cells.join(" | "), r.results[1].mean_abs_du_v);
    }
    let best = |s: usize| {
        rows.iter().min_by(|a, b| a.results[s].ss_peak_error_m.total_cmp(&b.results[s].ss_peak_error_m)).map_or("none", |r| r.name)
    };
    let _ = writeln!(out, "\nLowest error per scenario: {}.\n", SCENARIOS.iter().enumerate().map(|(s, name)| format!("{name}: {}", best(s))).collect::<Vec<_>>().join("; "));
    let _ = writeln!(
        out,
        "The reference's velocity is wrong exactly where the compensation matters: at a reversal, and in a slow move, the piston lags ẋ1d, and the LuGre map, steep below v_s (F_st 25-30 N against F_c 5.6-5.8 N), gives the force of the reference's speed, not the piston's. With the loop's stiffness (about 2.4 mm per N) a few newtons of that difference are millimetres. The blend keeps most of x̂2's figures only as long as b stays under the velocity noise, where it takes little of ẋ1d. Beyond the Stribeck part the map is flat (F_cl + σ2 v): there the velocity's error costs little and its noise is all that x̂2 adds, so `beyond_stribeck` takes ẋ1d there and x̂2 wherever the map is steep, at rest, in slow moves and across reversals. ẋ1d alone does best at 0.5 Hz only: there a reversal crosses the Stribeck range (0 to 15 mm/s) in about 15 ms, too fast for the map's steep part to build up, while at 0.1 Hz it takes about 0.4 s.\n"
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variant_is_a_valid_config_that_runs_the_observer_as_named() {
        use pneuservo_core::config::params::ObserverVelocity;
        let base = Config::default();
        let velocity_of = |sets: &[&str]| {
            let config = crate::rig_study::rig(&base, ControllerKind::Lugre).with_overrides(&sets.iter().map(|s| s.to_string()).collect::<Vec<_>>()).expect("overrides");
            Params::new(&config).expect("valid").observer.velocity
        };
        assert_eq!(velocity_of(VARIANTS[0].1), ObserverVelocity::Estimate);
        assert_eq!(velocity_of(VARIANTS[1].1), ObserverVelocity::BeyondStribeck { force_n: 0.05 });
        assert_eq!(velocity_of(VARIANTS[2].1), ObserverVelocity::Blend { band_m_s: 0.001 });
        assert_eq!(velocity_of(VARIANTS[4].1), ObserverVelocity::Desired);
    }
}
