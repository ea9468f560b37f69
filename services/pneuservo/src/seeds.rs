//! `pneuservo sim --seeds N`: the same run over N noise seeds (`sensors.seed`, +1, ...), in
//! parallel, and the mean / min / max of every metric. One seed's steady-state peak error varies
//! by about ±25 % on the rig stand-in, so figures are quoted as means over seeds.

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result};
use pneuservo_core::simulation::closed_loop::simulate;
use rayon::prelude::*;
use serde_json::{Map, Value};

use crate::model::Model;

/// The metric keys of `sim --json`, in the order the table prints them, with the text row's label,
/// scale and unit.
const ROWS: [(&str, &str, f64, &str, usize); 9] = [
    ("rise_time_s", "rise time", 1.0, "s", 3),
    ("ss_peak_error_mm", "ss peak error", 1.0, "mm", 3),
    ("ss_rms_error_mm", "ss RMS error", 1.0, "mm", 3),
    ("mean_abs_du_v", "mean |du|", 1.0, "V", 4),
    ("saturated_fraction", "saturated", 100.0, "%", 1),
    ("supply_hat_final_pa", "p_s for B at end", 1e-5, "bar", 3),
    ("mass_hat_final_kg", "M of law at end", 1.0, "kg", 3),
    ("friction_scale_hat_final", "friction scale", 1.0, "x", 3),
    ("wall_s", "wall per seed", 1.0, "s", 3),
];

/// Mean, min and max of `values`; `None` if any is missing (a sine's rise time).
fn stats(values: &[Option<f64>]) -> Option<[f64; 3]> {
    let v: Option<Vec<f64>> = values.iter().copied().collect();
    let v = v.filter(|v| !v.is_empty())?;
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some([mean, min, max])
}

/// The JSON object of the runs' summaries: every numeric key `K` of `sim --json` as `K_mean`,
/// `K_min`, `K_max` (null where a run has none), plus `seeds` and `first_seed`.
pub fn aggregate(summaries: &[Value], first_seed: u64) -> Value {
    let mut out = Map::new();
    out.insert("seeds".into(), Value::from(summaries.len()));
    out.insert("first_seed".into(), Value::from(first_seed));
    let keys: Vec<String> = summaries.first().and_then(Value::as_object).map(|o| o.keys().cloned().collect()).unwrap_or_default();
    for key in keys {
        let values: Vec<Option<f64>> = summaries.iter().map(|s| s.get(&key).and_then(Value::as_f64)).collect();
        if summaries.iter().any(|s| s.get(&key).is_some_and(|v| !v.is_number() && !v.is_null())) {
            continue; // not a metric (none today)
        }
        let s = stats(&values);
        for (i, suffix) in ["mean", "min", "max"].iter().enumerate() {
            out.insert(format!("{key}_{suffix}"), s.map_or(Value::Null, |s| Value::from(s[i])));
        }
    }
    Value::Object(out)
}

/// Runs `model` for `seeds` seeds from its `sensors.seed` on, in parallel, and prints the
/// statistics (one JSON object with `json`).
pub fn run(model: &Model, seeds: u32, json: bool, out: &mut dyn Write) -> Result<()> {
    if let Some(w) = crate::design::warning(&model.params) {
        eprintln!("pneuservo sim: {w}");
    }
    let first_seed = model.params.sensors.seed;
    let started = Instant::now();
    let summaries: Vec<Value> = (0..u64::from(seeds))
        .into_par_iter()
        .map(|i| -> Result<Value> {
            let mut params = model.params.clone();
            // The seed drives the simulated sensors only, so the design is the same for every seed.
            let seed = first_seed.wrapping_add(i);
            params.sensors.seed = seed;
            params.truth.sensors.seed = seed;
            let t = Instant::now();
            let run = simulate(&params, &model.trajectory, Some(model.duration_s)).with_context(|| format!("seed {seed}"))?;
            let wall_s = t.elapsed().as_secs_f64();
            let mut summary = serde_json::to_value(run.metrics.summary(run.metrics.cycles as u64, wall_s))?;
            crate::sim::add_final_estimates(&mut summary, &run);
            Ok(summary)
        })
        .collect::<Result<_>>()?;
    let total_s = started.elapsed().as_secs_f64();
    let object = aggregate(&summaries, first_seed);
    if json {
        writeln!(out, "{object}")?;
        return Ok(());
    }
    crate::sim::write_header(model, out)?;
    let last = first_seed.wrapping_add(u64::from(seeds) - 1);
    writeln!(out, "trajectory {} for {} s, noise seeds {first_seed} to {last} ({seeds} runs, {total_s:.2} s wall)", model.trajectory, model.duration_s)?;
    writeln!(out, "  {:<16} {:>10} {:>10} {:>10}", "", "mean", "min", "max")?;
    for (key, label, scale, unit, digits) in ROWS {
        let cell = |suffix: &str| match object.get(format!("{key}_{suffix}")).and_then(Value::as_f64) {
            Some(v) => format!("{:.*}", digits, v * scale),
            None => "-".to_string(),
        };
        writeln!(out, "  {:<16} {:>10} {:>10} {:>10}  {unit}", label, cell("mean"), cell("min"), cell("max"))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_aggregate_has_mean_min_max_of_every_metric_and_null_where_one_is_missing() {
        let runs = [
            serde_json::json!({"ss_peak_error_mm": 1.0, "rise_time_s": null, "cycles": 10}),
            serde_json::json!({"ss_peak_error_mm": 3.0, "rise_time_s": 0.2, "cycles": 10}),
        ];
        let a = aggregate(&runs, 4);
        assert_eq!(a["seeds"], 2);
        assert_eq!(a["first_seed"], 4);
        assert_eq!((a["ss_peak_error_mm_mean"].as_f64(), a["ss_peak_error_mm_min"].as_f64(), a["ss_peak_error_mm_max"].as_f64()), (Some(2.0), Some(1.0), Some(3.0)));
        assert!(a["rise_time_s_mean"].is_null() && a["rise_time_s_max"].is_null());
        assert_eq!(a["cycles_mean"].as_f64(), Some(10.0));
    }
}
