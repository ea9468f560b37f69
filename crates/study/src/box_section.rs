//! The report's robustness section over the declared uncertainty box (`[design.uncertainty]`):
//! the rig stand-in's default design, planned for the model, run on plants at the model, at each
//! vertex of the box one at a time, and at two pairs of vertices; both controllers, with the
//! online estimates (supply, mass, friction scale) and without; every scenario; means over
//! [`crate::seeds::SEEDS`] noise seeds.

use std::fmt::Write as _;

use anyhow::Result;
use pneuservo_core::config::params::uncertainty::UncertaintyBox;
use pneuservo_core::config::params::Params;
use pneuservo_core::config::{Config, ControllerKind};
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

use crate::seeds::{SeedMean, SEEDS};

/// The scenarios of the section.
pub const SCENARIOS: [&str; 3] = ["step:0.25", "sine:0.15,0.1,0.1", "sine:0.15,0.1,0.5"];

/// The keys that turn every online estimate off.
pub const FIXED: [&str; 3] = ["controller.adapt_supply=false", "controller.adapt_mass=false", "controller.adapt_friction=false"];

/// One plant: a name and the `--set` overrides that make it (truth keys only).
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    pub name: String,
    pub sets: Vec<String>,
}

fn friction_sets(config: &Config, scale: f64) -> Vec<String> {
    let f = &config.friction;
    [("extend", &f.extend), ("retract", &f.retract)]
        .iter()
        .flat_map(|(dir, set)| {
            [
                format!("truth.friction.{dir}.static_force_n={}", set.static_force_n * scale),
                format!("truth.friction.{dir}.coulomb_force_n={}", set.coulomb_force_n * scale),
            ]
        })
        .collect()
}

/// The model, every vertex of `params`' box one at a time, and two pairs of vertices (the
/// highest supply with the heaviest mass; the most friction with the slowest valves).
pub fn plants(config: &Config, params: &Params) -> Vec<Plant> {
    let b = &params.uncertainty;
    let plant = |name: String, sets: Vec<String>| Plant { name, sets };
    let supply = |pa: f64| vec![format!("truth.rig.supply_pressure_pa={pa}")];
    let mass = |s: f64| vec![format!("truth.rig.mass_kg={}", params.rig.mass_kg * s)];
    let lag = |s: f64| vec![format!("truth.sensors.valve_time_constant_s={}", params.sensors.valve_time_constant_s * s)];
    let dead_time_s = (params.sensors.valve_dead_time_cycles as usize + b.extra_dead_time_periods) as f64 * params.period.s;
    let mut plants = vec![plant("the model".into(), Vec::new())];
    for pa in b.supply_pa {
        plants.push(plant(format!("supply {:.1} bar", pa / 1e5), supply(pa)));
    }
    for s in b.mass_scale {
        plants.push(plant(format!("mass {} kg (×{s})", params.rig.mass_kg * s), mass(s)));
    }
    for s in b.friction_scale {
        plants.push(plant(format!("friction ×{s}"), friction_sets(config, s)));
    }
    for s in b.valve_lag_scale {
        plants.push(plant(format!("valve lag ×{s}"), lag(s)));
    }
    if b.extra_dead_time_periods > 0 {
        plants.push(plant(format!("{} more period(s) of dead time", b.extra_dead_time_periods), vec![format!("truth.sensors.valve_dead_time_s={dead_time_s}")]));
    }
    let [_, supply_max] = b.supply_pa;
    let [_, mass_max] = b.mass_scale;
    let [_, friction_max] = b.friction_scale;
    let [_, lag_max] = b.valve_lag_scale;
    plants.push(plant(format!("supply {:.1} bar + mass ×{mass_max}", supply_max / 1e5), [supply(supply_max), mass(mass_max)].concat()));
    plants.push(plant(format!("friction ×{friction_max} + valve lag ×{lag_max}"), [friction_sets(config, friction_max), lag(lag_max)].concat()));
    plants
}

/// The four controllers of a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    LugreAdaptive,
    LugreFixed,
    MssAdaptive,
    MssFixed,
}

impl Variant {
    pub const ALL: [Variant; 4] = [Variant::LugreAdaptive, Variant::LugreFixed, Variant::MssAdaptive, Variant::MssFixed];

    fn config(self, base: &Config) -> Result<Config> {
        let (kind, adaptive) = match self {
            Variant::LugreAdaptive => (ControllerKind::Lugre, true),
            Variant::LugreFixed => (ControllerKind::Lugre, false),
            Variant::MssAdaptive => (ControllerKind::Mss, true),
            Variant::MssFixed => (ControllerKind::Mss, false),
        };
        let config = crate::rig_study::rig(base, kind);
        Ok(if adaptive { config } else { config.with_overrides(&FIXED.map(String::from))? })
    }
}

#[derive(Debug, Clone)]
pub struct BoxRow {
    pub plant: Plant,
    /// [scenario][variant], in the order of [`SCENARIOS`] and [`Variant::ALL`].
    pub results: Vec<Vec<SeedMean>>,
}

#[derive(Debug, Clone)]
pub struct BoxSection {
    pub rows: Vec<BoxRow>,
    /// The part of the box each variant's design holds (None: the whole box), in the order of
    /// [`Variant::ALL`].
    pub box_held: Vec<Option<String>>,
}

/// Runs the section from `base` on the rig stand-in. Each controller is designed once (the
/// design sees the model and the box, never the plant); the plants change `[truth]` only.
pub fn run(base: &Config) -> Result<BoxSection> {
    let configs = Variant::ALL.iter().map(|v| v.config(base)).collect::<Result<Vec<_>>>()?;
    let designed = configs.par_iter().map(Params::designed).collect::<Result<Vec<_>, _>>()?;
    let plants = plants(&configs[0], &designed[0]);
    let trajectories = SCENARIOS.iter().map(|s| Trajectory::parse(s)).collect::<Result<Vec<_>, _>>()?;
    let jobs: Vec<(usize, usize, usize)> =
        (0..plants.len()).flat_map(|p| (0..SCENARIOS.len()).flat_map(move |s| (0..Variant::ALL.len()).map(move |v| (p, s, v)))).collect();
    let means = jobs
        .par_iter()
        .map(|&(p, s, v)| -> Result<SeedMean> {
            let params = Params::new(&configs[v].with_overrides(&plants[p].sets)?)?.with_design(&designed[v].design());
            crate::seeds::mean(&params, &trajectories[s])
        })
        .collect::<Result<Vec<_>>>()?;
    let at = |p: usize, s: usize, v: usize| means[(p * SCENARIOS.len() + s) * Variant::ALL.len() + v];
    let rows = plants
        .into_iter()
        .enumerate()
        .map(|(p, plant)| BoxRow { plant, results: (0..SCENARIOS.len()).map(|s| (0..Variant::ALL.len()).map(|v| at(p, s, v)).collect()).collect() })
        .collect();
    let box_held = designed.iter().map(|d| d.controller.auto.and_then(|a| a.box_held).filter(|held| *held != d.uncertainty).map(|b| describe(&b))).collect();
    Ok(BoxSection { rows, box_held })
}

fn describe(b: &UncertaintyBox) -> String {
    format!(
        "supply {:.2}-{:.2} bar, mass ×{:.3}-×{:.3}, friction ×{:.3}-×{:.3}, valve lag ×{:.3}-×{:.3}, {} extra period(s) of dead time",
        b.supply_pa[0] / 1e5,
        b.supply_pa[1] / 1e5,
        b.mass_scale[0],
        b.mass_scale[1],
        b.friction_scale[0],
        b.friction_scale[1],
        b.valve_lag_scale[0],
        b.valve_lag_scale[1],
        b.extra_dead_time_periods
    )
}

fn cell(m: &SeedMean) -> String {
    if m.saturated_fraction >= 0.05 {
        format!("{:.2} ({:.0} % sat.)", m.ss_peak_error_m * 1e3, m.saturated_fraction * 100.0)
    } else {
        format!("{:.2}", m.ss_peak_error_m * 1e3)
    }
}

pub fn markdown(s: &BoxSection) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## Robustness over the uncertainty box\n");
    let _ = writeln!(
        out,
        "Rig stand-in, the default design planned for the model and for the box of `[design.uncertainty]` (supply, mass, friction, valve lag, dead time); the simulated plant changed with `--set truth.*`, the controller keeping the model, as on a real rig. \"adaptive\" is the default (the online estimates of the supply, the mass and the friction scale on), \"fixed\" sets `{}`. Steady-state peak error [mm], mean over {SEEDS} noise seeds; the saturated fraction where it is 5 % or more.\n",
        FIXED.join(" ")
    );
    let _ = writeln!(out, "Where no rate holds the whole box with the rig stand-in's delays, the design holds a smaller box around the model (`pneuservo design --sensors rig` names what it gives up); the tables show what the loop does beyond it:\n");
    for (v, held) in Variant::ALL.iter().zip(&s.box_held) {
        let _ = writeln!(out, "- {}: {}", name(*v), held.as_deref().unwrap_or("the whole box"));
    }
    out.push('\n');
    for (i, scenario) in SCENARIOS.iter().enumerate() {
        let _ = writeln!(out, "#### {scenario}\n");
        let _ = writeln!(out, "| plant | --set | {} |", Variant::ALL.map(name).join(" | "));
        let _ = writeln!(out, "|---|---|{}", "---|".repeat(Variant::ALL.len()));
        for row in &s.rows {
            let cells: Vec<String> = row.results[i].iter().map(cell).collect();
            let _ = writeln!(out, "| {} | `{}` | {} |", row.plant.name, row.plant.sets.join(" "), cells.join(" | "));
        }
        let better = s.rows.iter().filter(|r| r.results[i][0].ss_peak_error_m < r.results[i][2].ss_peak_error_m).count();
        let helped = s.rows.iter().filter(|r| r.results[i][0].ss_peak_error_m <= r.results[i][1].ss_peak_error_m).count();
        let _ = writeln!(
            out,
            "\nMSS + LuGre better than plain MSS (both adaptive) in {better} of {} plants; the estimates as good or better than none in {helped} of {}.\n",
            s.rows.len(),
            s.rows.len()
        );
    }
    out
}

fn name(v: Variant) -> &'static str {
    match v {
        Variant::LugreAdaptive => "new, adaptive",
        Variant::LugreFixed => "new, fixed",
        Variant::MssAdaptive => "MSS, adaptive",
        Variant::MssFixed => "MSS, fixed",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plants_are_the_model_every_vertex_and_two_pairs_and_change_the_truth_only() {
        let config = crate::rig_study::rig(&Config::default(), ControllerKind::Lugre);
        let params = Params::new(&config).expect("valid");
        let plants = plants(&config, &params);
        // model + 2 supply + 2 mass + 2 friction + 2 lag + dead time + 2 pairs
        assert_eq!(plants.len(), 12, "{plants:?}");
        assert!(plants.iter().flat_map(|p| &p.sets).all(|s| s.starts_with("truth.")));
        for p in &plants {
            let changed = Params::new(&config.with_overrides(&p.sets).expect("keys")).expect("valid");
            assert_eq!(changed.rig, params.rig, "{}: the model changed", p.name);
            assert_eq!(changed.sensors.valve_time_constant_s, params.sensors.valve_time_constant_s);
        }
        let heavy = plants.iter().find(|p| p.name.starts_with("mass 5")).expect("the heaviest vertex");
        assert_eq!(heavy.sets, ["truth.rig.mass_kg=5"]);
    }
}
