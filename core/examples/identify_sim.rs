//! Offline: the whole friction identification cycle on the rig stand-in (stage 1, its fit,
//! stage 2 with that friction in the model, the joint fit) for truth configs and noise seeds,
//! and MSS + LuGre tracking the 0.1 Hz sine with the identified `[friction]` against the true
//! and the default one.
//!
//! `cargo run --release -p pneuservo-core --example identify_sim -- [--markdown] [--no-tracking] [--seeds N] TRUTH.toml...`
//!
//! Per truth and seed it prints the errors of every parameter; with `--markdown` it prints the
//! two tables of docs/identification.md instead (what `scripts/update_docs.py` puts there).
use pneuservo_core::config::params::Params;
use pneuservo_core::config::{Config, ControllerKind, FrictionConfig, SensorProfile};
use pneuservo_core::identification::cycle::{run_cycle_offline, CycleReport};
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

const REFERENCE: &str = "sine:0.15,0.1,0.1";
/// Parameters in the tables' order, with the goal of each (relative error).
const PARAMETERS: [(&str, f64); 6] = [("F_st", 0.10), ("F_cl", 0.10), ("v_s", 0.20), ("n", 0.20), ("σ2", 0.10), ("σ0", 0.25)];

/// One identification: the relative error of each parameter of [`PARAMETERS`] per direction
/// (σ0 is one for both), and the tracking figures.
struct Outcome {
    seed: u64,
    errors: [[f64; 6]; 2],
    wall_s: f64,
    /// (RMS, peak) mean over the tracking seeds, mm: true, identified, default.
    tracking: [(f64, f64); 3],
}

/// MSS + LuGre on the sine with `friction` in the model, mean (RMS, peak) over `seeds`, mm.
fn tracking(config: &Config, friction: &FrictionConfig, seeds: u64) -> (f64, f64) {
    let sine = Trajectory::parse(REFERENCE).expect("spec");
    let (mut rms, mut peak) = (0.0, 0.0);
    for k in 0..seeds {
        let mut c = config.clone();
        c.controller.kind = ControllerKind::Lugre;
        c.friction = friction.clone();
        c.sensors.seed = 1 + k;
        let m = simulate(&Params::designed(&c).expect("valid"), &sine, None).expect("runs").metrics;
        rms += m.ss_rms_error_m * 1e3 / seeds as f64;
        peak += m.ss_peak_error_m * 1e3 / seeds as f64;
    }
    (rms, peak)
}

fn identify(toml: &str, seed: u64, seeds: u64, track: bool) -> Outcome {
    let mut config = Config::from_toml_str(toml).expect("config");
    config.sensors.profile = SensorProfile::Rig;
    config.sensors.seed = seed;
    let start = std::time::Instant::now();
    let CycleReport { identification: id, .. } = run_cycle_offline(&config).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    let wall_s = start.elapsed().as_secs_f64();
    let truth = config.truth.friction(&config.friction);
    let rel = |v: f64, t: f64| v / t - 1.0;
    let sigma0 = rel(id.sigma0_n_per_m.value, truth.sigma0_n_per_m);
    let mut errors = [[0.0; 6]; 2];
    for (row, f, t) in [(0, &id.extend, &truth.extend), (1, &id.retract, &truth.retract)] {
        errors[row] = [
            rel(f.static_force_n.value, t.static_force_n),
            rel(f.coulomb_force_n.value, t.coulomb_force_n),
            rel(f.stribeck_velocity_m_s.value, t.stribeck_velocity_m_s),
            rel(f.stribeck_exponent.value, t.stribeck_exponent),
            rel(f.viscous_n_s_per_m.value, t.viscous_n_s_per_m),
            sigma0,
        ];
    }
    if !id.rejected.is_empty() {
        eprintln!("seed {seed}: rejected {:?}", id.rejected);
    }
    let identified = id.to_config(&config.friction);
    let tracking = if track {
        [tracking(&config, &truth, seeds), tracking(&config, &identified, seeds), tracking(&config, &config.friction, seeds)]
    } else {
        [(f64::NAN, f64::NAN); 3]
    };
    Outcome { seed, errors, wall_s, tracking }
}

fn pct(v: f64) -> String {
    format!("{:+.1} %", v * 100.0)
}

fn main() {
    let mut markdown = false;
    let mut seeds = 6u64;
    let mut tracked = true;
    let mut truths = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--markdown" => markdown = true,
            "--no-tracking" => tracked = false,
            "--seeds" => seeds = args.next().and_then(|s| s.parse().ok()).expect("--seeds N"),
            _ => truths.push(a),
        }
    }
    assert!(!truths.is_empty(), "usage: identify_sim [--markdown] [--seeds N] TRUTH.toml...");
    let mut accuracy = String::from("| truth | direction | F_st | F_cl | v_s | n | σ2 | σ0 |\n|---|---|---|---|---|---|---|---|\n");
    let mut table = String::from("| truth | [friction] of the compensator | RMS [mm] | peak [mm] | RMS vs true | peak vs true | RMS vs default | peak vs default |\n|---|---|---|---|---|---|---|---|\n");
    let mut within = true;
    for path in &truths {
        let toml = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let outcomes: Vec<Outcome> = (1..=seeds).into_par_iter().map(|seed| identify(&toml, seed, seeds, tracked)).collect();
        for o in &outcomes {
            for (dir, e) in ["extend", "retract"].iter().zip(&o.errors) {
                let cells: Vec<String> = e.iter().map(|&v| pct(v)).collect();
                eprintln!("{path} seed {} {dir}: {} ({:.1} s wall)", o.seed, cells.join(" "), o.wall_s);
            }
            let [(tr, tp), (ir, ip), (dr, dp)] = o.tracking;
            eprintln!("{path} seed {}: sine RMS/peak mm true {tr:.3}/{tp:.3} identified {ir:.3}/{ip:.3} default {dr:.3}/{dp:.3}", o.seed);
        }
        for (row, dir) in ["extend", "retract"].iter().enumerate() {
            let mut cells = Vec::new();
            for (p, (_, goal)) in PARAMETERS.iter().enumerate() {
                let (lo, hi) = outcomes.iter().map(|o| o.errors[row][p]).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
                within &= lo.abs() <= *goal && hi.abs() <= *goal;
                cells.push(format!("{} … {}", pct(lo), pct(hi)));
            }
            accuracy.push_str(&format!("| `{path}` | {dir} | {} |\n", cells.join(" | ")));
        }
        // Tracking: the identification of each seed, its tracking averaged over the noise seeds;
        // the table gives the worst identification.
        let worst = |k: usize, pick: fn(&(f64, f64)) -> f64| outcomes.iter().map(|o| pick(&o.tracking[k])).fold(f64::NEG_INFINITY, f64::max);
        let mean = |k: usize, pick: fn(&(f64, f64)) -> f64| outcomes.iter().map(|o| pick(&o.tracking[k])).sum::<f64>() / outcomes.len() as f64;
        let (tr, tp, dr, dp) = (mean(0, |t| t.0), mean(0, |t| t.1), mean(2, |t| t.0), mean(2, |t| t.1));
        let (ir, ip) = (worst(1, |t| t.0), worst(1, |t| t.1));
        within &= ir <= 1.15 * tr && ip <= 1.25 * tp && ir <= 0.3 * dr && ip <= 0.3 * dp;
        table.push_str(&format!("| `{path}` | true | {tr:.3} | {tp:.3} | | | | |\n"));
        table.push_str(&format!("| `{path}` | identified (worst of {seeds}) | {ir:.3} | {ip:.3} | {} | {} | {:.0} % | {:.0} % |\n", pct(ir / tr - 1.0), pct(ip / tp - 1.0), ir / dr * 100.0, ip / dp * 100.0));
        table.push_str(&format!("| `{path}` | default (Table 1) | {dr:.3} | {dp:.3} | | | | |\n"));
    }
    if markdown {
        println!("Errors of the identified parameters against the truth, range over noise seeds 1-{seeds} (rig stand-in, the whole cycle offline):\n\n{accuracy}");
        println!("MSS + LuGre tracking `{REFERENCE}` on the same plant with the identified `[friction]`, mean over noise seeds 1-{seeds}, for the worst of the {seeds} identifications; true and default averaged likewise:\n\n{table}");
        println!("All within the goals (F_st, F_cl, σ2 10 %; v_s, n 20 %; σ0 25 %; RMS within 15 % and peak within 25 % of the true parameters', both at most 30 % of the default's): {}.", if within { "yes" } else { "**no**" });
    } else {
        println!("{accuracy}\n{table}\nwithin the goals: {within}");
    }
}
