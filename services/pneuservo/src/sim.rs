//! `pneuservo sim`: the whole loop in one process.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use pneuservo_core::simulation::closed_loop::{simulate, Run};
use pneuservo_core::simulation::trace::to_csv;

use crate::model::Model;
use crate::sim_viewer::SimViewer;

/// The law's M in the run's last cycle (M̂ where adapted), kg.
pub fn final_mass_hat_kg(run: &Run) -> f64 {
    run.records.last().map_or(f64::NAN, |r| r.control.mass_hat_kg)
}

/// The supply the law's B used in the run's last cycle (p̂_s where adapted), Pa absolute.
pub fn final_supply_hat_pa(run: &Run) -> f64 {
    run.records.last().map_or(f64::NAN, |r| r.control.supply_hat_pa)
}

/// The scale of F_st and F_cl the LuGre models ran with in the run's last cycle (θ̂_F where adapted).
pub fn final_friction_scale_hat(run: &Run) -> f64 {
    run.records.last().map_or(f64::NAN, |r| r.estimate.friction_scale_hat)
}

/// Adds what the online estimates ended at (`supply_hat_final_pa`, `mass_hat_final_kg`,
/// `friction_scale_hat_final`) to a run's JSON summary.
pub fn add_final_estimates(summary: &mut serde_json::Value, run: &Run) {
    summary["supply_hat_final_pa"] = final_supply_hat_pa(run).into();
    summary["mass_hat_final_kg"] = final_mass_hat_kg(run).into();
    summary["friction_scale_hat_final"] = final_friction_scale_hat(run).into();
}

/// The trace as CSV text: header and one row per cycle.
pub fn trace_csv(run: &Run) -> String {
    let rows: Vec<_> = run.records.iter().map(|r| r.trace_row()).collect();
    to_csv(&rows)
}

/// The first line of the text output: which controller, gains, sensors and estimator ran.
pub fn write_header(model: &Model, out: &mut dyn Write) -> Result<()> {
    let p = &model.params;
    writeln!(
        out,
        "pneuservo sim: {:?} controller, {:?} gains, {:?} sensors, {} estimator",
        p.controller.kind, p.controller.profile, model.config.sensors.profile, p.estimator.kind
    )?;
    Ok(())
}

/// Simulates `model`, writes the CSV and shows the run in `viewer` if asked, then prints the
/// metrics (one JSON object with `json`).
pub fn run(model: &Model, csv: Option<&Path>, json: bool, viewer: Option<SimViewer<'_>>, out: &mut dyn Write) -> Result<()> {
    if let Some(w) = crate::design::warning(&model.params) {
        eprintln!("pneuservo sim: {w}");
    }
    let started = Instant::now();
    let run = simulate(&model.params, &model.trajectory, Some(model.duration_s))?;
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(path) = csv {
        std::fs::write(path, trace_csv(&run)).with_context(|| format!("cannot write {}", path.display()))?;
    }
    let shown = match viewer {
        Some(viewer) => crate::sim_viewer::show(&run, model, viewer)?,
        None => None,
    };
    let m = &run.metrics;
    if json {
        if let Some((destination, stats)) = &shown {
            eprintln!("pneuservo sim: viewer: {destination}: {} cycles", stats.kept);
        }
        let mut object = serde_json::to_value(m.summary(m.cycles as u64, wall_s))?;
        object["gains"] = serde_json::to_value(crate::design::GainsJson::new(&model.params, &run.gains))?;
        add_final_estimates(&mut object, &run);
        writeln!(out, "{object}")?;
        return Ok(());
    }
    let p = &model.params;
    let g = &run.gains;
    write_header(model, out)?;
    writeln!(out, "trajectory {} for {} s: {} cycles of {} µs", model.trajectory, model.duration_s, m.cycles, p.period.ns / 1000)?;
    match m.rise_time_s {
        Some(r) => writeln!(out, "  rise time        {r:.3} s")?,
        None => writeln!(out, "  rise time        -")?,
    }
    writeln!(out, "  ss peak error    {:.3} mm   (last {} s)", m.ss_peak_error_m * 1e3, m.window_s)?;
    writeln!(out, "  ss RMS error     {:.3} mm", m.ss_rms_error_m * 1e3)?;
    if let Some(short) = m.short_run {
        writeln!(out, "  warning          not a steady state: {short}")?;
    }
    writeln!(out, "  mean |du|        {:.4} V", m.mean_abs_du_v)?;
    writeln!(out, "  saturated        {:.1} %", m.saturated_fraction * 100.0)?;
    writeln!(out, "  supply for B     {:.3} bar abs at the end (controller.adapt_supply: {})", final_supply_hat_pa(&run) / 1e5, p.controller.options.supply_adaptation.is_some())?;
    writeln!(out, "  mass of the law  {:.3} kg at the end (controller.adapt_mass: {})", final_mass_hat_kg(&run), p.controller.options.mass_adaptation.is_some())?;
    writeln!(out, "  friction scale   {:.3} x F_st, F_cl at the end (controller.adapt_friction: {})", final_friction_scale_hat(&run), p.estimator.adapts_friction())?;
    writeln!(out, "  wall             {wall_s:.3} s ({:.0}x real time)", model.duration_s / wall_s.max(1e-9))?;
    writeln!(
        out,
        "  gains            tau1 {:.4} m/s, tau2 {:.2} N, tau3 {:.1} N/s (tau3/theta3 = {:.0}/s), B_hat {:.1} N/(s V)",
        g.tau1_m_s,
        g.tau2_n,
        g.tau3_n_per_s,
        g.tau3_n_per_s / g.theta3_n,
        g.b_hat_n_per_s_v
    )?;
    if let Some(path) = csv {
        writeln!(out, "  trace            {}", path.display())?;
    }
    if let Some((destination, stats)) = &shown {
        writeln!(out, "  viewer           {destination}: {} cycles", stats.kept)?;
    }
    Ok(())
}
