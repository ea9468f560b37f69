//! Issue 11 through the process set: the friction experiment in lockstep (plain MSS, rig
//! sensors, a plant whose friction differs from the model), then the identification of its log.

use std::time::{Duration, Instant};

use pneuservo_core::config::{Config, SensorProfile};
use pneuservo_core::identification::friction_experiment::default_speeds_m_s;
use pneuservo_core::identification::{identify_friction, Estimate, PistonForce};
use pneuservo_core::trajectory::Trajectory;
use pneuservo_launcher::UpOptions;
use pneuservo_process_tests::{bin_dir, domain, temp_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(240);
const TRUTH: &str = include_str!("../../deploy/friction-truth.toml");

fn check(name: &str, e: &Estimate, truth: f64, tolerance: f64, failures: &mut Vec<String>) {
    let error = e.value / truth - 1.0;
    eprintln!("{name:<24} {:>10.4} ± {:<8.4} truth {truth:>10.4}  error {:+.1} %", e.value, e.std_error, error * 100.0);
    if !e.determined || error.abs() > tolerance {
        failures.push(format!("{name}: {e:?} vs {truth}"));
    }
}

#[test]
fn experiment_then_identify_recovers_the_plants_friction_in_lockstep() {
    with_watchdog(WATCHDOG, || {
        let test = "friction_experiment";
        let mut config = Config::from_toml_str(TRUTH).expect("truth config");
        config.sensors.profile = SensorProfile::Rig;
        pneuservo_core::identification::friction_experiment::experiment_controller(&mut config);
        let toml = config.to_toml_string();
        let speeds: Vec<String> = default_speeds_m_s().iter().map(|v| v.to_string()).collect();
        let trajectory = Trajectory::parse(&format!("friction:0.05,0.25,2@{}", speeds.join(","))).expect("spec");
        let dir = temp_dir(test);
        let mut opts = UpOptions::new(config, toml, trajectory);
        opts.lockstep = true;
        opts.log_dir = dir.clone();
        opts.domain = domain(test);
        opts.bin_dir = Some(bin_dir());
        let started = Instant::now();
        let report = pneuservo_launcher::up(&opts).expect("experiment in lockstep");
        let experiment_s = started.elapsed().as_secs_f64();
        let run = pneuservo_launcher::ident_run(&report.log_path).expect("the log reads");
        assert!(run.damaged.is_none(), "{:?}", run.damaged);
        assert!(run.trajectories.iter().any(|t| t.starts_with("friction:")), "{:?}", run.trajectories);
        let fit_start = Instant::now();
        let id = identify_friction(&run.samples, &PistonForce::new(&run.params.rig), &run.params.friction).expect("identified");
        eprintln!("experiment {experiment_s:.1} s ({} cycles) + fit {:.2} s wall time, lockstep", report.cycles, fit_start.elapsed().as_secs_f64());
        let truth = &run.params.truth.friction;
        let mut failures = Vec::new();
        for (dir, fit, t) in [("extend", &id.extend, &truth.extend), ("retract", &id.retract, &truth.retract)] {
            check(&format!("{dir} F_cl N"), &fit.coulomb_force_n, t.coulomb_force_n, 0.10, &mut failures);
            check(&format!("{dir} sigma2 N s/m"), &fit.viscous_n_s_per_m, t.viscous_n_s_per_m, 0.10, &mut failures);
            // Stick-slip below ≈ 0.1 m/s under plain MSS: flagged, not invented.
            for e in [fit.static_force_n, fit.stribeck_velocity_m_s, fit.stribeck_exponent] {
                if e.determined {
                    failures.push(format!("{dir}: {e:?} claims a Stribeck parameter from stick-slip data"));
                }
            }
        }
        check("sigma0 N/m", &id.sigma0_n_per_m, truth.sigma0_n_per_m, 0.25, &mut failures);
        assert!(failures.is_empty(), "{failures:#?}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}
