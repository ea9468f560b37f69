//! Issue 18: the whole friction identification cycle on the rig stand-in (rig sensors) with a
//! plant whose friction differs from the model, offline (the process set runs the same steps):
//! stage 1 (fast passes under plain MSS, force-controlled break-away ramps), its fit, stage 2
//! (compensated passes under MSS + LuGre with stage 1's friction), the joint fit.

use pneuservo_core::config::params::Params;
use pneuservo_core::config::{Config, FrictionConfig, SensorProfile};
use pneuservo_core::identification::cycle::{run_cycle_offline, stage1_config, CycleLayout};
use pneuservo_core::identification::friction_experiment::{experiment_controller, ExperimentStage};
use pneuservo_core::identification::{identify_friction, Estimate, IdentSample, IdentifyError, PistonForce};
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::trajectory::Trajectory;

const TRUTH: &str = include_str!("../../deploy/friction-truth.toml");

fn truth_config() -> Config {
    let mut config = Config::from_toml_str(TRUTH).expect("truth config");
    config.sensors.profile = SensorProfile::Rig;
    config
}

fn within(name: &str, e: &Estimate, truth: f64, tolerance: f64, failures: &mut Vec<String>) {
    let error = e.value / truth - 1.0;
    println!("{name:<28} {:>10.4} ± {:<8.4} truth {truth:>10.4}  error {:+.1} %", e.value, e.std_error, error * 100.0);
    if !e.determined || error.abs() > tolerance {
        failures.push(format!("{name}: {e:?} vs truth {truth} (tolerance {} %)", tolerance * 100.0));
    }
}

/// The bounds on the parameters: F_st, F_cl, σ2 within 10 %, v_s and n within 20 %, σ0 within
/// 25 % (one truth, one seed). Tracking the 0.1 Hz sine with the identified set, mean over 6
/// noise seeds: RMS within 15 % and peak within 25 % of the true parameters' figures, and both
/// at most 30 % of the default parameters' (over 6 identification seeds and two truths the worst
/// is +5.5 % and +11 %, docs/identification.md).
#[test]
fn the_cycle_recovers_every_parameter_and_tracks_far_better_than_the_defaults() {
    let config = truth_config();
    let report = run_cycle_offline(&config).expect("identified");
    let id = &report.identification;
    let t = config.truth.friction(&config.friction);
    let mut failures = Vec::new();
    for (dir, fit, truth) in [("extend", &id.extend, &t.extend), ("retract", &id.retract, &t.retract)] {
        within(&format!("{dir} F_st N"), &fit.static_force_n, truth.static_force_n, 0.10, &mut failures);
        within(&format!("{dir} F_cl N"), &fit.coulomb_force_n, truth.coulomb_force_n, 0.10, &mut failures);
        within(&format!("{dir} v_s m/s"), &fit.stribeck_velocity_m_s, truth.stribeck_velocity_m_s, 0.20, &mut failures);
        within(&format!("{dir} n"), &fit.stribeck_exponent, truth.stribeck_exponent, 0.20, &mut failures);
        within(&format!("{dir} sigma2 N s/m"), &fit.viscous_n_s_per_m, truth.viscous_n_s_per_m, 0.10, &mut failures);
    }
    within("sigma0 N/m", &id.sigma0_n_per_m, t.sigma0_n_per_m, 0.25, &mut failures);
    assert!(id.rejected.is_empty(), "{:?}", id.rejected);
    const SEEDS: u64 = 6;
    let tracking = |friction: FrictionConfig| {
        let (mut rms, mut peak) = (0.0, 0.0);
        for seed in 1..=SEEDS {
            let mut c = config.clone();
            c.friction = friction.clone();
            c.sensors.seed = seed;
            // The identification's own worth, on the law without online estimates: the friction
            // scale, and the mass estimate's friction regressor, mend part of the defaults' error
            // (with all three on the defaults' peak is 3.1 mm and the identified 32 % of it).
            c.controller.adapt_friction = Some(false);
            c.controller.adapt_mass = Some(false);
            c.controller.adapt_supply = Some(false);
            let p = Params::designed(&c).expect("valid");
            let m = simulate(&p, &Trajectory::parse("sine:0.15,0.1,0.1").expect("spec"), None).expect("runs").metrics;
            rms += m.ss_rms_error_m / SEEDS as f64;
            peak += m.ss_peak_error_m / SEEDS as f64;
        }
        (rms, peak)
    };
    let (true_rms, true_peak) = tracking(t.clone());
    let (rms, peak) = tracking(id.to_config(&config.friction));
    let (default_rms, default_peak) = tracking(config.friction.clone());
    println!(
        "0.1 Hz sine RMS / peak error, mean of {SEEDS} seeds: true {:.3} / {:.3} mm, identified {:.3} / {:.3} mm ({:+.0} % / {:+.0} %), default {:.3} / {:.3} mm",
        true_rms * 1e3,
        true_peak * 1e3,
        rms * 1e3,
        peak * 1e3,
        (rms / true_rms - 1.0) * 100.0,
        (peak / true_peak - 1.0) * 100.0,
        default_rms * 1e3,
        default_peak * 1e3
    );
    if rms > 1.15 * true_rms || peak > 1.25 * true_peak {
        failures.push(format!("tracking: identified {rms} / {peak} m, true {true_rms} / {true_peak} m"));
    }
    if rms > 0.3 * default_rms || peak > 0.3 * default_peak {
        failures.push(format!("tracking: identified {rms} / {peak} m, default {default_rms} / {default_peak} m"));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Why the slow passes give no point of the static curve (README, "Identifying your cylinder's
/// friction"), on a 3 mm/s pass long enough to break away: (1) the loop is a soft spring, F =
/// K_eff |s1| with K_eff = r1 r2 r3 / (r3 + r1 + r2/M), not r1 r2: plain MSS takes the
/// friction-balancing force for acceleration (ẍ1 = x3/M in ẋ3d1) and s3 settles where that term
/// cancels r3 s3; (2) the creep's mean friction is below the static curve at its mean speed.
/// With the linear Kalman filter its velocity noise fed back keeps the piston dithering faster
/// than it creeps (26 mm/s RMS), which relaxes the bristles (25 % low); with the bristle-state
/// filter, whose ŵ stays in LuGre's invariant set, the creep is smooth but still reads 10 % low.
#[test]
fn a_slow_creep_is_a_soft_spring_and_reads_below_the_static_curve() {
    for bristle_state in [true, false] {
        let mut config = Config::from_toml_str(TRUTH).expect("truth config");
        config.sensors.profile = SensorProfile::Rig;
        config.estimator.kalman_bristle_state = Some(bristle_state);
        experiment_controller(&mut config, ExperimentStage::PassesAndRamps);
        let params = Params::designed(&config).expect("valid");
        let run = simulate(&params, &Trajectory::parse("trapezoid:0.05,0.15,0.003").expect("spec"), None).expect("within the stroke");
        let creep: Vec<_> = run.records.iter().filter(|r| (20.0..30.0).contains(&r.t_s)).collect();
        let n = creep.len() as f64;
        let mean = |f: &dyn Fn(&pneuservo_core::simulation::closed_loop::CycleRecord) -> f64| creep.iter().map(|r| f(r)).sum::<f64>() / n;
        let r = params.controller.auto.expect("auto design").rates;
        let k_eff = r.r1_per_s * r.r2_n_s_per_m * r.r3_per_s / (r.r3_per_s + r.r1_per_s + r.r2_n_s_per_m / params.rig.mass_kg);
        let k_measured = mean(&|r| r.estimate.x3_n) / -mean(&|r| r.control.s1_m);
        println!("bristle state {bristle_state}: stiffness r1 r2 {:.0} N/m, K_eff {k_eff:.0} N/m, measured {k_measured:.0} N/m", r.r1_per_s * r.r2_n_s_per_m);
        assert!((k_measured / k_eff - 1.0).abs() < 0.15, "{k_measured} vs {k_eff}");
        let v = mean(&|r| r.truth.state.v_m_s);
        let dither = mean(&|r| (r.truth.state.v_m_s - v).powi(2)).sqrt();
        let friction = mean(&|r| r.truth.friction_n);
        let curve = params.truth.friction.steady_force_n(v);
        println!("creep {:.2} mm/s, dither {:.1} mm/s RMS, mean friction {friction:.1} N, static curve {curve:.1} N", v * 1e3, dither * 1e3);
        assert!(v > 0.002, "v {v}");
        if bristle_state {
            assert!(friction < 0.95 * curve, "{friction} vs {curve}");
        } else {
            assert!(dither > v, "v {v}, dither {dither}");
            assert!(friction < 0.8 * curve, "{friction} vs {curve}");
        }
    }
}

fn stage1(spec: &str) -> (Params, Vec<IdentSample>) {
    let params = Params::designed(&stage1_config(&truth_config())).expect("valid");
    let run = simulate(&params, &Trajectory::parse(spec).expect("spec"), None).expect("within the stroke");
    (params, run.records.iter().map(IdentSample::from_record).collect())
}

#[test]
fn runs_without_tests_or_without_steady_passes_are_refused_with_what_is_missing() {
    let (params, samples) = stage1("sine:0.15,0.1,0.5");
    let piston = PistonForce::new(&params.rig);
    assert_eq!(identify_friction(&samples, &piston, &params.friction).expect_err("no tests"), IdentifyError::NoBreakaway);
    // The passes alone (cut before the ramps): no break-away tests.
    let spec = CycleLayout::default().stage1_spec(&params);
    let (params, samples) = stage1(&spec);
    let experiment = match Trajectory::parse(&spec).expect("spec") {
        Trajectory::Friction(e) => e,
        other => panic!("{other:?}"),
    };
    let cut = samples.iter().position(|s| s.t_s >= experiment.passes_end_s()).expect("passes end");
    assert_eq!(identify_friction(&samples[..cut], &piston, &params.friction).expect_err("no tests"), IdentifyError::NoBreakaway);
    // The ramps alone, without the passes: no steady segment.
    let err = identify_friction(&samples[cut..], &piston, &params.friction).expect_err("no passes");
    assert!(matches!(err, IdentifyError::Direction { direction: "extend", .. }), "{err}");
    assert!(err.to_string().contains("0 steady constant-velocity segments, at least 3 needed"), "{err}");
}
