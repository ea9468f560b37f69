//! `pneuservo tune`'s command line: resolve the model, search, print and write the fragment.

use std::io::Write;

use anyhow::{bail, Context, Result};
use pneuservo_core::config::{Config, ControllerKind, GainProfile, SensorProfile};
use pneuservo_runtime::config_file::{self, LoadedConfig};

use crate::cli::{ControllerArg, SensorsArg, TuneArgs};
use pneuservo_study::tune::{family, fragment, parse_scenarios, progress_bar, search, Plant, Task};

pub fn run(args: &TuneArgs, out: &mut dyn Write) -> Result<()> {
    let flags = |config: &mut Config| {
        if let Some(c) = args.controller {
            config.controller.kind = match c {
                ControllerArg::Mss => ControllerKind::Mss,
                ControllerArg::Lugre => ControllerKind::Lugre,
            };
        }
        config.sensors.profile = match args.sensors {
            SensorsArg::Paper => SensorProfile::Paper,
            SensorsArg::Rig => SensorProfile::Rig,
        };
    };
    let LoadedConfig { config, params, .. } = config_file::load_layers(&args.config, flags, &args.set)?;
    if config.controller.profile != GainProfile::Auto {
        bail!("tune searches the shape of the auto design: controller.profile must be \"auto\", not {:?}", config.controller.profile);
    }
    if args.evaluations < 2 {
        bail!("invalid --evaluations {}: at least 2 (the default shape and one candidate)", args.evaluations);
    }
    let scenarios = parse_scenarios(&args.scenarios).context("invalid --scenarios")?;
    let plants = if args.model_only { vec![Plant { name: "model".into(), overrides: vec![] }] } else { family(&config, &params) };
    let task = Task { config, scenarios, plants, max_evaluations: args.evaluations };
    let outcome = search(&task, &progress_bar())?;
    let sensors = match args.sensors {
        SensorsArg::Paper => "paper",
        SensorsArg::Rig => "rig",
    };
    if let Some(path) = &args.out {
        std::fs::write(path, fragment(&outcome, sensors)).with_context(|| format!("cannot write {}", path.display()))?;
    }
    if args.json {
        serde_json::to_writer(&mut *out, &outcome)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "pneuservo tune: {} on {} sensors, {} plants x {} scenarios, {} candidates in {:.1} s", outcome.controller, sensors, outcome.plants.len(), outcome.scenarios.len(), outcome.evaluations, outcome.wall_s)?;
    writeln!(out, "  {:8} {:>7} {:>7} {:>7} {:>7} {:>8} {:>8} {:>8} {:>7}  worst at", "", "r2/Mr1", "r3/r1", "kappa", "margin", "Q_d", "omega/s", "worst", "mm")?;
    for (name, s) in [("default", &outcome.default), ("tuned", &outcome.tuned)] {
        let c = &s.candidate;
        writeln!(
            out,
            "  {name:8} {:>7.3} {:>7.3} {:>7.4} {:>7.3} {:>8.3} {:>8.1} {:>8.3} {:>7.3}  {} on {}{}",
            c.velocity_ratio,
            c.force_ratio,
            c.integral_ratio,
            c.gain_margin,
            c.kalman_disturbance_rate_n_per_s,
            s.omega_per_s,
            s.worst_ratio,
            s.worst_mm,
            s.worst_scenario,
            s.worst_plant,
            if s.feasible { "" } else { " (infeasible: saturated >= 5 % or no stable design)" }
        )?;
    }
    writeln!(out, "  (worst = largest peak / allowance over scenarios and plants; mm = largest peak)")?;
    writeln!(out, "  per scenario, worst over the plants: peak mm and saturated %, default -> tuned:")?;
    for scenario in &outcome.scenarios {
        let spec = &scenario.trajectory;
        let cells = |s: &'_ pneuservo_study::tune::Score| s.cells.iter().filter(|c| &c.scenario == spec).cloned().collect::<Vec<_>>();
        let worst = |s: &pneuservo_study::tune::Score| cells(s).iter().map(|c| c.peak_mm).fold(0.0, f64::max);
        let sat = |s: &pneuservo_study::tune::Score| cells(s).iter().map(|c| c.saturated_fraction).fold(0.0, f64::max);
        writeln!(
            out,
            "    {spec:20} (allow {:4.1} mm) {:7.3} -> {:7.3} mm   {:5.1} -> {:5.1} %",
            scenario.allowance_mm,
            worst(&outcome.default),
            worst(&outcome.tuned),
            100.0 * sat(&outcome.default),
            100.0 * sat(&outcome.tuned)
        )?;
    }
    if let Some(path) = &args.out {
        writeln!(out, "  wrote {} (use it with --config)", path.display())?;
    }
    Ok(())
}
