//! The reproduction report's friction identification section: the cycle on the
//! rig stand-in with a plant whose friction differs from the model, the fit, and MSS + LuGre
//! tracking the 0.1 Hz sine with the true, the identified and the default friction parameters.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use pneuservo_core::config::{Config, ControllerKind, FrictionConfig, SensorProfile};
use pneuservo_core::identification::cycle::run_cycle_offline;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

use crate::identification::Identified;
use crate::seeds::{SeedMean, SEEDS};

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
    pub metrics: SeedMean,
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


/// Runs the identification cycle offline (the process set in lockstep runs the same steps),
/// and tracks the sine with each parameter set, mean over [`SEEDS`] noise seeds; draws the
/// identification figure into `out`.
pub fn run(base: &Config, out: &Path) -> Result<FrictionSection> {
    let started = Instant::now();
    let config = plant_config(base, ControllerKind::Mss)?;
    let report = run_cycle_offline(&config)?;
    let fit = report.identification;
    let current = config.friction.clone();
    let section = fit.to_config(&current);
    let identified = Identified { identification: fit, current: current.clone(), section: section.clone(), runs: vec!["(offline cycle)".into()] };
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
            let metrics = crate::seeds::mean(&Params::designed(&c)?, &reference)?;
            Ok(TrackingRow { name, friction, metrics })
        })
        .collect::<Result<Vec<_>>>()?;
    let experiment_s = report.durations_s.iter().sum();
    Ok(FrictionSection { identified, truth, rows, experiment_s, wall_s: started.elapsed().as_secs_f64(), figure })
}

fn mm(v: f64) -> String {
    format!("{:.2}", v * 1e3)
}

pub fn markdown(s: &FrictionSection) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## Friction identification\n");
    let _ = writeln!(
        out,
        "Rig stand-in (12-bit ADC/DAC, noise, 3 ms valve lag, one period of dead time), a plant whose friction differs from the model (`deploy/friction-truth.toml`). The cycle of `experiment friction` ({:.0} s of experiment): stage 1, fast passes (0.1-0.4 m/s) under plain MSS and force-controlled break-away ramps (2-32 N/s, both directions); its fit goes into the model of stage 2, passes from 18 to 300 mm/s under MSS + LuGre; then `identify friction` on both (σ0 from the slow ramps' presliding creep, one Levenberg-Marquardt fit per direction of the steady points and the break-away forces); {:.1} s wall for the whole section (offline; `experiment friction --lockstep` runs the same steps).\n",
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
    let _ = writeln!(out, "MSS + LuGre (auto design) tracking {REFERENCE} on the same plant, with each parameter set in `[friction]` (mean over {SEEDS} noise seeds):\n");
    let _ = writeln!(out, "| [friction] of the compensator | ss peak [mm] | ss RMS [mm] | peak vs true | RMS vs true |\n|---|---|---|---|---|");
    let truth_row = s.rows.iter().find(|r| r.name == "true");
    let (true_peak, true_rms) = truth_row.map_or((f64::NAN, f64::NAN), |r| (r.metrics.ss_peak_error_m, r.metrics.ss_rms_error_m));
    for r in &s.rows {
        let (peak, rms) = (r.metrics.ss_peak_error_m, r.metrics.ss_rms_error_m);
        let _ = writeln!(out, "| {} | {} | {} | {:+.1} % | {:+.1} % |", r.name, mm(peak), mm(rms), (peak / true_peak - 1.0) * 100.0, (rms / true_rms - 1.0) * 100.0);
    }
    let _ = writeln!(
        out,
        "\nWhy two stages: under plain MSS the delay-limited loop is a soft spring (≈ 0.7 kN/m) whose slow passes read below the static curve (at 3 mm/s 10 % low; with the linear Kalman filter its velocity noise dithers the piston at 26 mm/s RMS and the pass reads 25 % low), so F_st, v_s, n stay undetermined from passes alone. In LuGre the break-away force falls with the rate at which force is applied, and that dependence carries v_s and n; a slow force loop on the measured force (no position feedback) leaves the piston almost still until it slips. With a roughly right model in the compensator, MSS + LuGre then slides steadily down to ≈ 20 mm/s, where plain MSS cannot. The figure shows the static map (steady points filled, rejected hollow) and the break-away forces against the ramp rate, measured and fitted.\n\n![Identified friction]({FIGURE})\n"
    );
    out
}
