//! The friction fit of logged experiment runs (`pneuservo identify friction`, the report's
//! identification section): the runs read and fitted, the `[friction]` section that `--config`
//! accepts, the table and the JSON.

use std::path::PathBuf;

use anyhow::{bail, Result};
use pneuservo_core::config::FrictionConfig;
use pneuservo_core::identification::{identify_friction, Estimate, FrictionIdentification, PistonForce, StribeckFit};
use pneuservo_core::config::params::Params;
use serde::Serialize;
use serde_json::json;

/// What a finished identification produced.
#[derive(Debug, Clone)]
pub struct Identified {
    pub identification: FrictionIdentification,
    /// The model's `[friction]` of the (first) run: the configured values.
    pub current: FrictionConfig,
    pub section: FrictionConfig,
    pub runs: Vec<PathBuf>,
}

/// Reads the runs and fits; an error names what is missing.
pub fn identify_runs(runs: &[PathBuf]) -> Result<Identified> {
    let mut samples = Vec::new();
    let mut params: Option<Params> = None;
    let mut notes = Vec::new();
    for path in runs {
        let run = pneuservo_launcher::ident_run(path)?;
        if let Some(d) = &run.damaged {
            notes.push(format!("{}: {d}; the cycles before it were used", path.display()));
        }
        samples.extend(run.samples);
        params.get_or_insert(run.params);
    }
    let Some(params) = params else { bail!("no run logs given") };
    let current = friction_config(&params);
    let identification = identify_friction(&samples, &PistonForce::new(&params.rig), &params.friction).map_err(|e| {
        let mut msg = format!("{e}");
        if !notes.is_empty() {
            msg.push_str(&format!(" ({})", notes.join("; ")));
        }
        anyhow::anyhow!("{msg}; record one with `pneuservo experiment friction`")
    })?;
    let section = identification.to_config(&current);
    Ok(Identified { identification, current, section, runs: runs.to_vec() })
}

/// The model's friction as its config section.
fn friction_config(params: &Params) -> FrictionConfig {
    let set = |s: &pneuservo_core::model::friction::LugreSet| pneuservo_core::config::LugreSetConfig {
        static_force_n: s.static_force_n,
        coulomb_force_n: s.coulomb_force_n,
        stribeck_velocity_m_s: s.stribeck_velocity_m_s,
        stribeck_exponent: s.stribeck_exponent,
        viscous_n_s_per_m: s.viscous_n_s_per_m,
    };
    let f = &params.friction;
    FrictionConfig { sigma0_n_per_m: f.sigma0_n_per_m, sigma1_n_s_per_m: f.sigma1_n_s_per_m, extend: set(&f.extend), retract: set(&f.retract) }
}

/// One row of the table: (key, estimate or None for "not identified", current value).
fn rows(id: &Identified) -> Vec<(String, Option<Estimate>, f64)> {
    let mut out = Vec::new();
    for (dir, fit, cur) in [("extend", &id.identification.extend, &id.current.extend), ("retract", &id.identification.retract, &id.current.retract)] {
        let f: &StribeckFit = fit;
        out.push((format!("{dir}.static_force_n"), Some(f.static_force_n), cur.static_force_n));
        out.push((format!("{dir}.coulomb_force_n"), Some(f.coulomb_force_n), cur.coulomb_force_n));
        out.push((format!("{dir}.stribeck_velocity_m_s"), Some(f.stribeck_velocity_m_s), cur.stribeck_velocity_m_s));
        out.push((format!("{dir}.stribeck_exponent"), Some(f.stribeck_exponent), cur.stribeck_exponent));
        out.push((format!("{dir}.viscous_n_s_per_m"), Some(f.viscous_n_s_per_m), cur.viscous_n_s_per_m));
    }
    out.push(("sigma0_n_per_m".into(), Some(id.identification.sigma0_n_per_m), id.current.sigma0_n_per_m));
    out.push(("sigma1_n_s_per_m".into(), None, id.current.sigma1_n_s_per_m));
    out
}

/// The table printed by the command.
pub fn table(id: &Identified) -> String {
    let mut s = format!("{:<32} {:>12} {:>12} {:>12}\n", "friction.", "identified", "± std error", "config");
    for (key, e, cur) in rows(id) {
        match e {
            Some(e) if e.determined => s.push_str(&format!("{key:<32} {:>12.5} {:>12.5} {cur:>12.5}\n", e.value, e.std_error)),
            _ => s.push_str(&format!("{key:<32} {:>12} {:>12} {cur:>12.5}   (not determined by the runs: kept)\n", "-", "-")),
        }
    }
    let p = &id.identification.points;
    let steady = p.iter().filter(|q| q.is_steady()).count();
    s.push_str(&format!("{} constant-velocity segments, {steady} steady slides used for the static map\n", p.len()));
    let tests = &id.identification.tests;
    s.push_str(&format!("{} break-away tests, {} used\n", tests.len(), tests.len() - id.identification.rejected.len()));
    for why in &id.identification.rejected {
        s.push_str(&format!("rejected: {why}\n"));
    }
    s
}

/// The `[friction]` section with its header comment.
pub fn section_toml(id: &Identified) -> String {
    #[derive(Serialize)]
    struct Section<'a> {
        friction: &'a FrictionConfig,
    }
    let runs: Vec<String> = id.runs.iter().map(|p| p.display().to_string()).collect();
    let kept: Vec<String> = rows(id).into_iter().filter(|(_, e, _)| !e.is_some_and(|e| e.determined)).map(|(k, _, _)| k).collect();
    let mut s = format!("# [friction] identified by `pneuservo identify friction` from {}.\n", runs.join(", "));
    s.push_str("# One Levenberg-Marquardt fit per direction of the steady constant-velocity segments' mean friction and the\n");
    s.push_str("# force-controlled break-away forces; sigma0 from the slow ramps' presliding creep; sigma1 kept.\n");
    s.push_str("# Use it with `--config FILE` (with the rest of your config).\n");
    if !kept.is_empty() {
        s.push_str(&format!("# Not determined by these runs, kept from the run's config: {}.\n", kept.join(", ")));
    }
    s.push_str(&toml::to_string(&Section { friction: &id.section }).unwrap_or_default());
    s
}

fn estimate_json(e: Option<Estimate>, current: f64) -> serde_json::Value {
    match e {
        Some(e) if e.determined => json!({ "value": e.value, "std_error": e.std_error, "determined": true, "config": current }),
        _ => json!({ "value": current, "std_error": null, "determined": false, "config": current }),
    }
}

pub fn to_json(id: &Identified) -> serde_json::Value {
    let params: serde_json::Map<String, serde_json::Value> = rows(id).into_iter().map(|(k, e, c)| (k, estimate_json(e, c))).collect();
    let points: Vec<serde_json::Value> = id
        .identification
        .points
        .iter()
        .map(|p| json!({ "velocity_m_s": p.velocity_m_s, "friction_n": p.friction_n, "std_error_n": p.friction_std_error_n, "steady": p.is_steady() }))
        .collect();
    let id_ = &id.identification;
    let tests: Vec<serde_json::Value> = id_
        .tests
        .iter()
        .zip(&id_.fitted_breakaways_n)
        .map(|(t, fitted)| {
            json!({ "direction": if t.sign > 0.0 { "extend" } else { "retract" }, "rate_n_s": t.rate_n_s, "t_start_s": t.t_start_s, "breakaway_n": t.breakaway_n, "fitted_n": fitted, "tracking_error_n": t.tracking_error_n, "rejected": t.rejection() })
        })
        .collect();
    json!({ "friction": params, "points": points, "breakaway_tests": tests })
}
