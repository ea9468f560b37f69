//! The search's result as the TOML fragment `--config` accepts.

use super::Outcome;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tune::{Candidate, Scenario, Score};
    use pneuservo_core::config::Config;
    use pneuservo_core::config::params::Params;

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
        Params::designed(&config).expect("valid");
    }
}
