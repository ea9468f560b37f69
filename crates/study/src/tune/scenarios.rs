//! The scenario set (each trajectory with the error it is allowed) and the family of plants
//! around the model that every candidate is run on.

use anyhow::{Context, Result};
use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use serde::Serialize;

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
pub(super) fn flow_limited(spec: &str) -> bool {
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
        plants.push(plant("valve lag x0.5", vec![format!("truth.sensors.valve_time_constant_s={}", 0.5 * lag_s)]));
        plants.push(plant("valve lag x2", vec![format!("truth.sensors.valve_time_constant_s={}", 2.0 * lag_s)]));
    }
    plants.push(plant("friction -30 %", friction(0.7)));
    plants.push(plant("friction +30 %", friction(1.3)));
    plants
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
