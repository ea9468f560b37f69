//! The report's drift runs: a supply that sags and a friction that grows during a 120 s 0.1 Hz
//! sine (`[[truth.drift]]`), MSS + LuGre on the rig stand-in with the online estimates and
//! without, the estimates' convergence drawn against the truth.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;
use pneuservo_core::config::params::Params;
use pneuservo_core::config::{Config, ControllerKind};
use pneuservo_core::simulation::closed_loop::{CycleRecord, Run};
use pneuservo_core::simulation::metrics::Metrics;
use pneuservo_core::trajectory::Trajectory;

use crate::plot::{draw, Panel, Series, LUGRE, LUGRE_RIG, REFERENCE as GREY};
use crate::seeds::{SeedMean, SEEDS};

pub const REFERENCE: &str = "sine:0.15,0.1,0.1";
pub const DURATION_S: f64 = 120.0;
/// The figure written beside the report.
pub const FIGURE: &str = "adaptation-drift.png";
/// Cycles per point of the drawn traces (the error is the largest |e| of each bin).
const BIN: usize = 100;

/// What a drift changes, and so which estimate follows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drifted {
    Supply,
    Friction,
}

/// The two drift runs: (name, what drifts, `--set` overrides).
pub fn cases() -> [(&'static str, Drifted, Vec<String>); 2] {
    [
        (
            "supply 6 → 4 bar over 30 s (from 30 s)",
            Drifted::Supply,
            vec!["truth.rig.supply_pressure_pa=600000.0".into(), r#"truth.drift=[{key="rig.supply_pressure_pa",to=400000.0,start_s=30.0,over_s=30.0}]"#.into()],
        ),
        ("friction ×1 → ×1.6 over 60 s (from 30 s)", Drifted::Friction, vec![r#"truth.drift=[{key="friction.scale",to=1.6,start_s=30.0,over_s=60.0}]"#.into()]),
    ]
}

/// One point of a drawn trace: the drifted truth, its estimate and the largest |error| of the bin.
#[derive(Debug, Clone, Copy)]
pub struct DriftPoint {
    pub t_s: f64,
    pub truth: f64,
    pub estimate: f64,
    pub abs_error_max_m: f64,
}

#[derive(Debug, Clone)]
pub struct DriftRow {
    pub name: &'static str,
    pub drifted: Drifted,
    pub sets: Vec<String>,
    pub adaptive: SeedMean,
    pub fixed: SeedMean,
    /// The estimate at the end of each adaptive seed, and the truth's value then (Pa or scale).
    pub final_estimates: Vec<f64>,
    pub final_truth: f64,
    /// Seed 1 (the config's seed), adaptive and fixed.
    pub trace_adaptive: Vec<DriftPoint>,
    pub trace_fixed: Vec<DriftPoint>,
}

#[derive(Debug, Clone)]
pub struct DriftSection {
    pub rows: Vec<DriftRow>,
    pub figure: PathBuf,
}

fn truth_at(params: &Params, drifted: Drifted, t_s: f64) -> f64 {
    let of = |key| params.truth.drift.iter().filter(move |d| d.key == key).map(move |d| d.value_at(t_s));
    match drifted {
        Drifted::Supply => of(pneuservo_core::config::drift::DriftKey::SupplyPressurePa).last().unwrap_or(params.truth.rig.supply_pressure_pa),
        Drifted::Friction => of(pneuservo_core::config::drift::DriftKey::FrictionScale).product(),
    }
}

/// The estimate of the drifted parameter in `record`.
fn estimate_in(drifted: Drifted, record: &CycleRecord) -> f64 {
    match drifted {
        Drifted::Supply => record.control.supply_hat_pa,
        Drifted::Friction => record.estimate.friction_scale_hat,
    }
}

fn trace(params: &Params, drifted: Drifted, run: &Run) -> Vec<DriftPoint> {
    run.records
        .chunks(BIN)
        .filter_map(|bin| {
            let last = bin.last()?;
            let estimate = estimate_in(drifted, last);
            let abs_error_max_m = bin.iter().map(|r| (r.truth.state.x_m - r.reference.x_m).abs()).fold(0.0, f64::max);
            Some(DriftPoint { t_s: last.t_s, truth: truth_at(params, drifted, last.t_s), estimate, abs_error_max_m })
        })
        .collect()
}

/// What a seed's run keeps: its metrics, its final estimate and (seed 1 only) its trace.
type Kept = (Metrics, f64, Option<Vec<DriftPoint>>);

fn run_seeds(params: &Params, drifted: Drifted, trajectory: &Trajectory) -> Result<Vec<Kept>> {
    crate::seeds::runs(params, trajectory, Some(DURATION_S), |k, run| {
        let estimate = run.records.last().map_or(f64::NAN, |r| estimate_in(drifted, r));
        let points = (k == 0).then(|| trace(params, drifted, &run));
        (run.metrics, estimate, points)
    })
}

pub fn run(base: &Config, out: &Path) -> Result<DriftSection> {
    let trajectory = Trajectory::parse(REFERENCE)?;
    let rig = crate::rig_study::rig(base, ControllerKind::Lugre);
    let fixed_sets: Vec<String> = crate::box_section::FIXED.map(String::from).to_vec();
    let mut rows = Vec::new();
    for (name, drifted, sets) in cases() {
        let adaptive_params = Params::designed(&rig.with_overrides(&sets)?)?;
        let fixed_params = Params::designed(&rig.with_overrides(&[sets.clone(), fixed_sets.clone()].concat())?)?;
        let (adaptive, fixed) = rayon::join(|| run_seeds(&adaptive_params, drifted, &trajectory), || run_seeds(&fixed_params, drifted, &trajectory));
        let (adaptive, fixed) = (adaptive?, fixed?);
        let metrics = |runs: &[Kept]| SeedMean::of(&runs.iter().map(|k| k.0.clone()).collect::<Vec<_>>());
        let first_trace = |runs: &[Kept]| runs.iter().find_map(|k| k.2.clone()).unwrap_or_default();
        rows.push(DriftRow {
            name,
            drifted,
            sets,
            adaptive: metrics(&adaptive),
            fixed: metrics(&fixed),
            final_estimates: adaptive.iter().map(|k| k.1).collect(),
            final_truth: truth_at(&adaptive_params, drifted, DURATION_S),
            trace_adaptive: first_trace(&adaptive),
            trace_fixed: first_trace(&fixed),
        });
    }
    let figure = out.join(FIGURE);
    draw_figure(&rows, &figure)?;
    Ok(DriftSection { rows, figure })
}

/// The figure's font has no arrow.
fn plain(name: &str) -> String {
    name.replace('→', "->")
}

/// Where the error panels start, s.
const SETTLED_S: f64 = 5.0;

fn draw_figure(rows: &[DriftRow], path: &Path) -> Result<()> {
    let mut panels = Vec::new();
    for row in rows {
        let (unit, scale, label) = match row.drifted {
            Drifted::Supply => ("p_s [bar abs]", 1e-5, "estimate"),
            Drifted::Friction => ("friction scale", 1.0, "estimate"),
        };
        let pts = |f: &dyn Fn(&DriftPoint) -> f64| row.trace_adaptive.iter().map(|p| (p.t_s, f(p))).collect::<Vec<_>>();
        panels.push(Panel {
            title: format!("{}: estimate", plain(row.name)),
            x_label: "t [s]".into(),
            y_label: unit.into(),
            series: vec![
                Series { name: "truth".into(), color: GREY, points: pts(&|p| p.truth * scale) },
                Series { name: label.into(), color: LUGRE, points: pts(&|p| p.estimate * scale) },
            ],
        });
    }
    for row in rows {
        // The approach from rest at the start (tens of mm) would hide the rest.
        let err = |t: &[DriftPoint]| t.iter().filter(|p| p.t_s >= SETTLED_S).map(|p| (p.t_s, p.abs_error_max_m * 1e3)).collect::<Vec<_>>();
        panels.push(Panel {
            title: format!("{}: tracking error", plain(row.name)),
            x_label: "t [s]".into(),
            y_label: "max |e| per 0.1 s [mm]".into(),
            series: vec![
                Series { name: "fixed".into(), color: LUGRE_RIG, points: err(&row.trace_fixed) },
                Series { name: "adaptive".into(), color: LUGRE, points: err(&row.trace_adaptive) },
            ],
        });
    }
    draw(path, 1400, 900, 2, &panels)
}

pub fn markdown(s: &DriftSection) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## Drift: a supply that sags, a friction that grows\n");
    let _ = writeln!(
        out,
        "Rig stand-in, MSS + LuGre, the default design; {REFERENCE} for {DURATION_S:.0} s while `[[truth.drift]]` ramps the plant (the controller never sees it). Steady state: the last 20 s. Means over {SEEDS} noise seeds; the estimate at the end, min-max over the seeds, against the truth then.\n"
    );
    let _ = writeln!(out, "| drift | --set | ss peak adaptive [mm] | ss peak fixed [mm] | saturated adaptive / fixed | estimate at the end | truth at the end |\n|---|---|---|---|---|---|---|");
    for r in &s.rows {
        let lo = r.final_estimates.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = r.final_estimates.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (estimate, truth) = match r.drifted {
            Drifted::Supply => (format!("p̂_s {:.3}-{:.3} bar", lo / 1e5, hi / 1e5), format!("{:.3} bar", r.final_truth / 1e5)),
            Drifted::Friction => (format!("θ̂_F {lo:.4}-{hi:.4}"), format!("{:.3}", r.final_truth)),
        };
        let _ = writeln!(
            out,
            "| {} | `{}` | {:.2} | {:.2} | {:.1} % / {:.1} % | {estimate} | {truth} |",
            r.name,
            r.sets.join(" "),
            r.adaptive.ss_peak_error_m * 1e3,
            r.fixed.ss_peak_error_m * 1e3,
            r.adaptive.saturated_fraction * 100.0,
            r.fixed.saturated_fraction * 100.0
        );
    }
    let _ = writeln!(out, "\nThe figure is seed 1: the estimates against the drifted truth (top), and the largest tracking error of each 0.1 s with the estimates and without, from 5 s on (bottom).\n\n![Drift runs]({FIGURE})\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drifted_truth_follows_the_ramps_of_both_cases() {
        let rig = crate::rig_study::rig(&Config::default(), ControllerKind::Lugre);
        let [(_, supply, supply_sets), (_, friction, friction_sets)] = cases();
        let p = Params::new(&rig.with_overrides(&supply_sets).expect("keys")).expect("valid");
        assert_eq!([0.0, 45.0, DURATION_S].map(|t| truth_at(&p, supply, t)), [6e5, 5e5, 4e5]);
        let p = Params::new(&rig.with_overrides(&friction_sets).expect("keys")).expect("valid");
        let scale = [0.0, 60.0, DURATION_S].map(|t| truth_at(&p, friction, t));
        assert!((scale[0] - 1.0).abs() < 1e-12 && (scale[1] - 1.3).abs() < 1e-12 && (scale[2] - 1.6).abs() < 1e-12, "{scale:?}");
    }
}
