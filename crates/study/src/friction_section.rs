//! The reproduction report's friction identification section (issue 11): the experiment on the
//! rig stand-in with a plant whose friction differs from the model, the fit, and MSS + LuGre
//! tracking the 0.1 Hz sine with the true, the identified and the default friction parameters.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::{Config, ControllerKind, FrictionConfig, SensorProfile};
use pneuservo_core::identification::friction_experiment::default_speeds_m_s;
use pneuservo_core::identification::{identify_friction, IdentSample, PistonForce};
use pneuservo_core::simulation::metrics::Metrics;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

use crate::identification::Identified;

/// The plant of the section (its `[truth]`).
pub const TRUTH_TOML: &str = include_str!("../../../deploy/friction-truth.toml");
/// The tracking reference.
pub const REFERENCE: &str = "sine:0.15,0.1,0.1";
/// The figure written beside the report.
pub const FIGURE: &str = "friction-identification.png";

#[derive(Debug, Clone)]
pub struct TrackingRow {
    pub name: &'static str,
    pub friction: FrictionConfig,
    pub metrics: Metrics,
}

#[derive(Debug, Clone)]
pub struct FrictionSection {
    pub identified: Identified,
    pub truth: FrictionConfig,
    pub rows: Vec<TrackingRow>,
    pub experiment_s: f64,
    pub wall_s: f64,
    /// The figure it wrote ([`FIGURE`] in the output folder).
    pub figure: std::path::PathBuf,
}

/// `base` with the section's plant, rig sensors and `kind`.
fn plant_config(base: &Config, kind: ControllerKind) -> Result<Config> {
    let truth = Config::from_toml_str(TRUTH_TOML)?;
    let mut config = base.clone();
    config.truth.friction = truth.truth.friction;
    config.sensors.profile = SensorProfile::Rig;
    config.controller.kind = kind;
    Ok(config)
}

/// Runs the experiment offline (the process set in lockstep gives the same bits), fits, and
/// tracks the sine with each parameter set; draws the identification figure into `out`.
pub fn run(base: &Config, out: &Path) -> Result<FrictionSection> {
    let started = Instant::now();
    let mut config = plant_config(base, ControllerKind::Mss)?;
    pneuservo_core::identification::friction_experiment::experiment_controller(&mut config);
    let params = Params::designed(&config)?;
    let speeds: Vec<String> = default_speeds_m_s().iter().map(|v| v.to_string()).collect();
    let experiment = Trajectory::parse(&format!("friction:0.05,0.25,2@{}", speeds.join(",")))?;
    let run = simulate(&params, &experiment, None)?;
    let samples: Vec<IdentSample> = run.records.iter().map(IdentSample::from_record).collect();
    let fit = identify_friction(&samples, &PistonForce::new(&params.rig), &params.friction)?;
    let current = config.friction.clone();
    let section = fit.to_config(&current);
    let identified = Identified { identification: fit, current: current.clone(), section: section.clone(), runs: vec!["(offline experiment)".into()] };
    let figure = out.join(FIGURE);
    crate::identify_plot::draw(&identified, &figure)?;
    let truth = config.truth.friction(&config.friction);
    let reference = Trajectory::parse(REFERENCE)?;
    let sets = [("true", truth.clone()), ("identified", section), ("default (Table 1)", current)];
    let rows = sets
        .into_par_iter()
        .map(|(name, friction)| {
            let mut c = plant_config(base, ControllerKind::Lugre)?;
            c.friction = friction.clone();
            let metrics = simulate(&Params::designed(&c)?, &reference, None)?.metrics;
            Ok(TrackingRow { name, friction, metrics })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(FrictionSection { identified, truth, rows, experiment_s: experiment.default_duration_s(), wall_s: started.elapsed().as_secs_f64(), figure })
}

fn mm(v: f64) -> String {
    format!("{:.2}", v * 1e3)
}

pub fn markdown(s: &FrictionSection) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## Friction identification (issue 11)\n");
    let _ = writeln!(
        out,
        "Rig stand-in (12-bit ADC/DAC, noise, 3 ms valve lag, one period of dead time), plain MSS, a plant whose friction differs from the model (`deploy/friction-truth.toml`). The experiment `friction:0.05,0.25,2@...` ({:.0} s: 20 speeds from 2 mm/s to 0.4 m/s, two back-and-forth passes each, then a presliding phase), then `identify friction`; {:.1} s wall for the whole section (offline; `experiment friction --lockstep` gives the same bits).\n",
        s.experiment_s, s.wall_s
    );
    let _ = writeln!(out, "| parameter | true | identified | ± std error | default (Table 1) |\n|---|---|---|---|---|");
    let id = &s.identified.identification;
    for (dir, fit, t, d) in [("extend", &id.extend, &s.truth.extend, &s.identified.current.extend), ("retract", &id.retract, &s.truth.retract, &s.identified.current.retract)] {
        for (name, e, tv, dv) in [
            ("F_st [N]", fit.static_force_n, t.static_force_n, d.static_force_n),
            ("F_cl [N]", fit.coulomb_force_n, t.coulomb_force_n, d.coulomb_force_n),
            ("v_s [m/s]", fit.stribeck_velocity_m_s, t.stribeck_velocity_m_s, d.stribeck_velocity_m_s),
            ("n", fit.stribeck_exponent, t.stribeck_exponent, d.stribeck_exponent),
            ("σ2 [N s/m]", fit.viscous_n_s_per_m, t.viscous_n_s_per_m, d.viscous_n_s_per_m),
        ] {
            let (value, se) = if e.determined { (format!("{:.4}", e.value), format!("{:.4}", e.std_error)) } else { ("not determined (kept)".into(), "-".into()) };
            let _ = writeln!(out, "| {dir} {name} | {tv} | {value} | {se} | {dv} |");
        }
    }
    let s0 = id.sigma0_n_per_m;
    let _ = writeln!(out, "| σ0 [N/m] | {} | {:.0} | {:.0} | {} |", s.truth.sigma0_n_per_m, s0.value, s0.std_error, s.identified.current.sigma0_n_per_m);
    let _ = writeln!(out, "| σ1 [N s/m] | {} | not identified (kept) | - | {} |\n", s.truth.sigma1_n_s_per_m, s.identified.current.sigma1_n_s_per_m);
    let _ = writeln!(out, "MSS + LuGre (auto design) tracking {REFERENCE} on the same plant, with each parameter set in `[friction]`:\n");
    let _ = writeln!(out, "| [friction] of the compensator | ss peak [mm] | ss RMS [mm] | peak vs true |\n|---|---|---|---|");
    let true_peak = s.rows.iter().find(|r| r.name == "true").map_or(f64::NAN, |r| r.metrics.ss_peak_error_m);
    for r in &s.rows {
        let _ = writeln!(out, "| {} | {} | {} | {:+.1} % |", r.name, mm(r.metrics.ss_peak_error_m), mm(r.metrics.ss_rms_error_m), (r.metrics.ss_peak_error_m / true_peak - 1.0) * 100.0);
    }
    let _ = writeln!(
        out,
        "\nUnder plain MSS the stand-in cannot slide steadily below ≈ 0.1 m/s, so the slow passes stick or stick-slip and their mean force is not the static curve. In a creep the loop is a spring of K_eff = r1 r2 r3 / (r3 + r1 + r2/M) ≈ 0.9 kN/m (the law takes the friction-balancing force for acceleration; no auto shape exceeds ≈ 1.4 kN/m), while steady sliding against the falling Stribeck curve needs K > (|F'(v)| - D) σ0 v / F(v): 4-12 kN/m from 10 to 30 mm/s. Below 5 mm/s, where the spring would do, the sensors' noise and 12-bit steps keep the piston dithering faster than it creeps, which relaxes the bristles: a 3 mm/s creep's mean friction is less than half the static curve's, by a motion below the position ADC's step. Those segments are discarded (hollow in the figure), and F_st, v_s and n are not determined by the steady ones: the fit keeps the configured values and says so. F_cl, σ2 and σ0 are identified. The goal of 10 % of the true parameters' tracking error is also tighter than the parameters' goals: with the true set, F_st alone ±5 % raises the peak error by 60-80 %.\n\n![Identified friction]({FIGURE})\n"
    );
    out
}
