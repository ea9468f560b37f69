//! Issue 18 through the process set: the identification cycle in lockstep (rig sensors, a plant
//! whose friction differs from the model): stage 1 (fast passes under plain MSS, break-away
//! ramps by the controller's force loop), its fit, stage 2 (compensated passes under MSS +
//! LuGre), the joint fit of both logs. The process set runs the offline loop's steps, so the
//! result is the offline cycle's.

use std::time::{Duration, Instant};

use pneuservo_core::config::params::Params;
use pneuservo_core::config::{Config, SensorProfile};
use pneuservo_core::identification::cycle::{run_cycle_offline, stage1_config, stage2_config, CycleLayout};
use pneuservo_core::identification::{identify_friction, Estimate, IdentSample, PistonForce};
use pneuservo_core::trajectory::Trajectory;
use pneuservo_launcher::UpOptions;
use pneuservo_process_tests::{bin_dir, domain, temp_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(300);
const TRUTH: &str = include_str!("../../deploy/friction-truth.toml");

fn check(name: &str, e: &Estimate, truth: f64, tolerance: f64, failures: &mut Vec<String>) {
    let error = e.value / truth - 1.0;
    eprintln!("{name:<24} {:>10.4} ± {:<8.4} truth {truth:>10.4}  error {:+.1} %", e.value, e.std_error, error * 100.0);
    if !e.determined || error.abs() > tolerance {
        failures.push(format!("{name}: {e:?} vs {truth}"));
    }
}

fn stage(config: &Config, spec: &str, test: &str, dir: &std::path::Path) -> (Vec<IdentSample>, Params) {
    let trajectory = Trajectory::parse(spec).expect("spec");
    let mut opts = UpOptions::new(config.clone(), config.to_toml_string(), trajectory);
    opts.lockstep = true;
    opts.log_dir = dir.to_path_buf();
    opts.domain = domain(test);
    opts.bin_dir = Some(bin_dir());
    let report = pneuservo_launcher::up(&opts).expect("a stage in lockstep");
    let run = pneuservo_launcher::ident_run(&report.log_path).expect("the log reads");
    assert!(run.damaged.is_none(), "{:?}", run.damaged);
    assert!(run.samples.iter().any(|s| s.force_test) == spec.contains('/'), "force-test cycles logged only with ramps");
    (run.samples, run.params)
}

#[test]
fn the_cycle_in_lockstep_recovers_every_parameter_as_offline() {
    with_watchdog(WATCHDOG, || {
        let mut config = Config::from_toml_str(TRUTH).expect("truth config");
        config.sensors.profile = SensorProfile::Rig;
        let layout = CycleLayout::default();
        let dir = temp_dir("friction_cycle");
        let started = Instant::now();
        let c1 = stage1_config(&config);
        let (mut samples, params) = stage(&c1, &layout.stage1_spec(&Params::new(&c1).expect("valid")), "friction_cycle1", &dir);
        let piston = PistonForce::new(&params.rig);
        let first = identify_friction(&samples, &piston, &params.friction).expect("stage 1 identified");
        let (second, _) = stage(&stage2_config(&config, &first), &layout.stage2_spec(), "friction_cycle2", &dir);
        samples.extend(second);
        let id = identify_friction(&samples, &piston, &params.friction).expect("identified");
        eprintln!("the whole cycle in lockstep: {:.1} s wall time", started.elapsed().as_secs_f64());
        let truth = config.truth.friction(&config.friction);
        let mut failures = Vec::new();
        for (dir, fit, t) in [("extend", &id.extend, &truth.extend), ("retract", &id.retract, &truth.retract)] {
            check(&format!("{dir} F_st N"), &fit.static_force_n, t.static_force_n, 0.10, &mut failures);
            check(&format!("{dir} F_cl N"), &fit.coulomb_force_n, t.coulomb_force_n, 0.10, &mut failures);
            check(&format!("{dir} v_s m/s"), &fit.stribeck_velocity_m_s, t.stribeck_velocity_m_s, 0.20, &mut failures);
            check(&format!("{dir} n"), &fit.stribeck_exponent, t.stribeck_exponent, 0.20, &mut failures);
            check(&format!("{dir} sigma2 N s/m"), &fit.viscous_n_s_per_m, t.viscous_n_s_per_m, 0.10, &mut failures);
        }
        check("sigma0 N/m", &id.sigma0_n_per_m, truth.sigma0_n_per_m, 0.25, &mut failures);
        assert!(failures.is_empty(), "{failures:#?}");
        // The same steps as the offline loop: the same parameters.
        let offline = run_cycle_offline(&config).expect("offline");
        assert_eq!(offline.identification.extend, id.extend);
        assert_eq!(offline.identification.retract, id.retract);
        assert_eq!(offline.identification.sigma0_n_per_m, id.sigma0_n_per_m);
        let _ = std::fs::remove_dir_all(&dir);
    });
}
