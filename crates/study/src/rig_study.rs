//! Two studies of the report on the rig stand-in: what each part of the estimator buys (the
//! Kalman filter's friction model, its d̂ in the law, the force prediction), and the two controllers each with the
//! shape `pneuservo tune` found best for it, so the comparison of the paper's claim is fair to
//! plain MSS (the delay-aware rates cost it more: it has no friction feedforward).

use anyhow::{Context, Result};
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::{Config, ControllerKind, SensorProfile};
use pneuservo_core::simulation::metrics::Metrics;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

/// The scenarios of both studies (the default set of `pneuservo tune`).
pub const SCENARIOS: [&str; 4] = ["step:0.25", "sine:0.15,0.1,0.1", "sine:0.15,0.1,0.5", "sine:0.15,0.1,1"];

/// The estimator steps, each on top of the previous one's absence: `--set` overrides of the
/// default auto design on the rig stand-in (the design is redone for each: it models the estimator).
pub const ESTIMATOR_STEPS: [(&str, &[&str]); 5] = [
    (
        "Kalman without a friction model (d is all the friction; Q_d 300, a 1.0)",
        &["estimator.kalman_friction_model=false", "controller.disturbance_compensation=false"],
    ),
    (
        "Kalman with the LuGre model as a known force (Q_d 3, a 0.03)",
        &["estimator.kalman_bristle_state=false", "controller.disturbance_compensation=false"],
    ),
    ("... and its d̂ (the model's error) added to F̂", &["estimator.kalman_bristle_state=false"]),
    ("... and the model's bristle state in the filter, its friction in F̂ (Q_d 1, a 0.003): the default", &[]),
    ("... and s3 on the force predicted over the dead time from the commands in flight", &["controller.force_prediction=true"]),
];

/// The shapes `pneuservo tune` found for each controller on the rig stand-in (the files are
/// its `--out`, committed; their header comments say how they were made).
pub const TUNED_LUGRE_TOML: &str = include_str!("../../../deploy/tuned/rig-lugre.toml");
pub const TUNED_MSS_TOML: &str = include_str!("../../../deploy/tuned/rig-mss.toml");

/// One row: a name, its overrides, and the metrics of each scenario of [`SCENARIOS`].
#[derive(Debug, Clone)]
pub struct StudyRow {
    pub name: &'static str,
    pub overrides: String,
    /// The scale the design found, 1/s, or None when no scale is stable even without a delay
    /// margin.
    pub omega_per_s: Option<f64>,
    /// The design is stable only with less delay margin than the shape asks for.
    pub margin_given_up: bool,
    pub metrics: Vec<Metrics>,
}

/// `base` on the rig stand-in with controller `kind`.
pub fn rig(base: &Config, kind: ControllerKind) -> Config {
    let mut config = base.clone();
    config.sensors.profile = SensorProfile::Rig;
    config.controller.kind = kind;
    config
}

fn run_scenarios(config: &Config) -> Result<Vec<Metrics>> {
    let params = Params::designed(config)?;
    SCENARIOS
        .par_iter()
        .map(|spec| -> Result<Metrics> { Ok(simulate(&params, &Trajectory::parse(spec)?, None)?.metrics) })
        .collect()
}

/// MSS + LuGre on the rig stand-in for each step of [`ESTIMATOR_STEPS`].
pub fn estimator_steps(base: &Config) -> Result<Vec<StudyRow>> {
    ESTIMATOR_STEPS
        .par_iter()
        .map(|(name, sets)| {
            let overrides: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            let config = rig(base, ControllerKind::Lugre).with_overrides(&overrides)?;
            let params = Params::designed(&config)?;
            let asked = params.controller.auto_shape.delay_margin_cycles;
            let design = params.controller.auto.filter(|a| a.stable);
            Ok(StudyRow {
                name,
                overrides: overrides.join(" "),
                omega_per_s: design.map(|a| a.omega_per_s),
                margin_given_up: design.is_some_and(|a| a.delay_margin_cycles < asked),
                metrics: run_scenarios(&config)?,
            })
        })
        .collect()
}

/// The keys of a tuned fragment on top of `base` (every key it sets wins).
pub fn with_fragment(base: &Config, fragment: &str) -> Result<Config> {
    let tuned = Config::from_toml_str(fragment).context("a tuned fragment does not parse")?;
    Ok(crate::tune::with_candidate(base, &crate::tune::Candidate::of(&Params::designed(&tuned)?)))
}

/// The fair comparison: each controller with the default shape and with its own tuned shape.
#[derive(Debug, Clone)]
pub struct FairComparison {
    pub mss_default: Vec<Metrics>,
    pub mss_tuned: Vec<Metrics>,
    pub lugre_default: Vec<Metrics>,
    pub lugre_tuned: Vec<Metrics>,
}

pub fn fair_comparison(base: &Config) -> Result<FairComparison> {
    let runs = [
        rig(base, ControllerKind::Mss),
        with_fragment(&rig(base, ControllerKind::Mss), TUNED_MSS_TOML)?,
        rig(base, ControllerKind::Lugre),
        with_fragment(&rig(base, ControllerKind::Lugre), TUNED_LUGRE_TOML)?,
    ];
    let mut results = runs.par_iter().map(run_scenarios).collect::<Result<Vec<_>>>()?.into_iter();
    let mut next = || results.next().context("a run of the fair comparison is missing");
    Ok(FairComparison { mss_default: next()?, mss_tuned: next()?, lugre_default: next()?, lugre_tuned: next()? })
}

fn mm(m: &Metrics) -> String {
    format!("{:.3}", m.ss_peak_error_m * 1e3)
}

/// The paper's experiment, new / MSS, per scenario of [`SCENARIOS`] (it ran only these two).
const PAPER_EXPERIMENT: [&str; 4] = ["0.5 / 1", "4.8 / 8.4", "-", "-"];

/// Both studies as report sections.
pub fn markdown(steps: &[StudyRow], fair: &FairComparison) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(out, "## Rig stand-in: what each part of the estimator, and the prediction, buys\n");
    let _ = writeln!(
        out,
        "MSS + LuGre, the auto design redone for each estimator (it models the estimator's dynamics), rig stand-in. Steady-state peak error [mm], saturated fraction and mean |Δu| of the 0.1 Hz sine.\n"
    );
    let _ = writeln!(out, "| estimator | --set | τ1/θ1 [1/s] | {} | saturated, 0.1 Hz | mean abs du, 0.1 Hz [V] |", SCENARIOS.join(" | "));
    let _ = writeln!(out, "|---|---|---|{}---|---|", "---|".repeat(SCENARIOS.len()));
    for row in steps {
        let cells: Vec<String> = row.metrics.iter().map(mm).collect();
        let sine = &row.metrics[1];
        let _ = writeln!(
            out,
            "| {} | `{}` | {} | {} | {:.1} % | {:.3} |",
            row.name,
            row.overrides,
            match (row.omega_per_s, row.margin_given_up) {
                (None, _) => "no stable design".to_string(),
                (Some(w), false) => format!("{w:.1}"),
                (Some(w), true) => format!("{w:.1}, without the delay margin"),
            },
            cells.join(" | "),
            sine.saturated_fraction * 100.0,
            sine.mean_abs_du_v
        );
    }
    let _ = writeln!(out, "\n## Rig stand-in: each controller with its own tuned shape\n");
    let _ = writeln!(
        out,
        "The delay-aware rates are slow, and a slow loop costs plain MSS much more than MSS + LuGre (MSS has no friction feedforward). So each controller also runs with the shape `pneuservo tune --controller mss|lugre` found best for it on the rig stand-in and its family of plants (`deploy/tuned/rig-mss.toml`, `deploy/tuned/rig-lugre.toml`). Steady-state peak error [mm] (saturated fraction).\n"
    );
    let _ = writeln!(out, "| scenario | MSS, default | MSS, tuned for MSS | MSS + LuGre, default | MSS + LuGre, tuned for it | paper experiment new / MSS |\n|---|---|---|---|---|---|");
    for (i, spec) in SCENARIOS.iter().enumerate() {
        let cell = |m: &[Metrics]| format!("{} ({:.1} %)", mm(&m[i]), m[i].saturated_fraction * 100.0);
        let _ = writeln!(
            out,
            "| {spec} | {} | {} | {} | {} | {} |",
            cell(&fair.mss_default),
            cell(&fair.mss_tuned),
            cell(&fair.lugre_default),
            cell(&fair.lugre_tuned),
            PAPER_EXPERIMENT[i]
        );
    }
    let better = (0..SCENARIOS.len()).filter(|&i| fair.lugre_tuned[i].ss_peak_error_m < fair.mss_tuned[i].ss_peak_error_m).count();
    let _ = writeln!(out, "\nEach tuned for itself, MSS + LuGre has the lower steady-state peak error in {better} of {} scenarios.\n", SCENARIOS.len());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_tuned_fragments_load_and_differ_from_the_defaults() {
        for fragment in [TUNED_LUGRE_TOML, TUNED_MSS_TOML] {
            let config = with_fragment(&Config::default(), fragment).expect("loads");
            Params::designed(&config).expect("valid");
            assert_ne!(config, Config::default(), "the fragment changes nothing");
        }
    }
}
