//! The rig stand-in's targets of the default design (auto profile, Kalman filter with the
//! friction model, d̂ in the law): tracking, no limit cycle, robustness to a plant that is not
//! the model, and what the estimator's parts each buy.

mod common;

use common::{config, run};
use pneuservo_core::control::controller_for;
use pneuservo_core::config::{Config, ControllerKind, GainProfile, SensorProfile};
use pneuservo_core::simulation::metrics::Metrics;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;

fn mm(m: f64) -> f64 {
    m * 1e3
}

fn rig(kind: ControllerKind) -> Config {
    config(kind, GainProfile::Auto, SensorProfile::Rig)
}

#[test]
fn the_default_design_meets_the_rig_targets_without_a_limit_cycle() {
    let step = run(&rig(ControllerKind::Lugre), "step:0.25").metrics;
    assert!(mm(step.ss_peak_error_m) <= 0.5, "step: {} mm", mm(step.ss_peak_error_m));
    assert!(step.rise_time_s.is_some_and(|t| t <= 0.3), "rise {:?}", step.rise_time_s);
    for (spec, limit_mm) in [("step:0.25", 0.5), ("sine:0.15,0.1,0.1", 1.0), ("sine:0.15,0.1,0.5", 2.0)] {
        let m = run(&rig(ControllerKind::Lugre), spec).metrics;
        assert!(mm(m.ss_peak_error_m) <= limit_mm, "{spec}: {} mm > {limit_mm} mm", mm(m.ss_peak_error_m));
        assert!(m.saturated_fraction < 0.05, "{spec}: saturated {}", m.saturated_fraction);
    }
    let one_hz = run(&rig(ControllerKind::Lugre), "sine:0.15,0.1,1").metrics;
    assert!(mm(one_hz.ss_peak_error_m) <= 6.0, "1 Hz: {} mm", mm(one_hz.ss_peak_error_m));
}

/// The default design made for the model, then run on a plant changed by `overrides` (the
/// rates pinned, so a sensor key changes the plant, not the controller).
fn on_changed_plant(kind: ControllerKind, spec: &str, overrides: &[&str]) -> Metrics {
    let model = rig(kind);
    let trajectory = Trajectory::parse(spec).expect("valid");
    let designed = Params::designed(&model).expect("valid");
    let g = *controller_for(&designed, &trajectory).gains();
    let mut pinned = model;
    pinned.controller.tau1_m_s = Some(g.tau1_m_s);
    pinned.controller.tau2_n = Some(g.tau2_n);
    pinned.controller.tau3_n_per_s = Some(g.tau3_n_per_s);
    pinned.observer.tau_z_per_s = Some(designed.tau_z_per_s);
    let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    run(&pinned.with_overrides(&sets).expect("valid overrides"), spec).metrics
}

#[test]
fn the_default_design_is_robust_to_mass_valve_lag_friction_and_supply() {
    for overrides in [
        &["truth.rig.mass_kg=1.0"][..],
        &["sensors.valve_time_constant_s=0.005"],
        &["sensors.valve_dead_time_s=0.00232"],
        &["truth.friction.extend.static_force_n=39.0", "truth.friction.retract.static_force_n=32.5"],
        &["truth.rig.supply_pressure_pa=400000.0"],
    ] {
        let m = on_changed_plant(ControllerKind::Lugre, "sine:0.15,0.1,0.1", overrides);
        assert!(mm(m.ss_peak_error_m) <= 3.0, "{overrides:?}: {} mm", mm(m.ss_peak_error_m));
        assert!(m.saturated_fraction < 0.05, "{overrides:?}: saturated {}", m.saturated_fraction);
    }
}

#[test]
fn the_kalman_friction_model_and_its_disturbance_each_lower_the_slow_sine_error() {
    let spec = "sine:0.15,0.1,0.1";
    let with = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        run(&rig(ControllerKind::Lugre).with_overrides(&sets).expect("valid"), spec).metrics.ss_peak_error_m
    };
    let no_model = ["estimator.kalman_friction_model=false", "controller.disturbance_compensation=false"];
    let plain = with(&no_model);
    let model = with(&["controller.disturbance_compensation=false"]);
    let default = with(&[]);
    assert!(default < model && default < plain, "no model {} mm, model {} mm, model + d̂ {} mm", mm(plain), mm(model), mm(default));
    // With the compression cancelled mostly at x2d (`controller.pneumatic_estimate_weight`) both
    // keep the delay margin; at x̂2, the filter without the friction model was too slow for it.
    let margin_kept = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let p = Params::designed(&rig(ControllerKind::Lugre).with_overrides(&sets).expect("valid")).expect("params");
        p.controller.auto.expect("auto design").delay_margin_cycles
    };
    assert_eq!((margin_kept(&no_model), margin_kept(&[])), (1, 1));
    let at_estimate = ["controller.pneumatic_estimate_weight=1"];
    assert_eq!(margin_kept(&[&no_model[..], &at_estimate[..]].concat()), 0);
    // The force prediction, as the mean over seeds 1-6 (one seed's peak varies by ±25 %): with
    // the box-limited design (ω 14.50 /s) the default came down to 0.56 mm and the prediction is
    // 0.66 mm (before, at ω 14.58: 0.72 and 0.63), so it is no longer a gain here; with the
    // observer on ẋ1d beyond the Stribeck part the default is 0.49 mm and the prediction 0.74
    // (0.69 with the observer on x̂2). It must stay within 1 mm and not far from the default.
    let mean_over_seeds = |sets: &[&str]| {
        let runs: Vec<f64> = (1..=6)
            .map(|seed| {
                let seed = format!("sensors.seed={seed}");
                with(&[sets, &[seed.as_str()]].concat())
            })
            .collect();
        runs.iter().sum::<f64>() / runs.len() as f64
    };
    let (predicted, default) = (mean_over_seeds(&["controller.force_prediction=true"]), mean_over_seeds(&[]));
    assert!(
        predicted < 1.0e-3 && predicted < 1.6 * default,
        "with the force prediction {} mm, without {} mm (means over 6 seeds)",
        mm(predicted),
        mm(default)
    );
}

#[test]
fn the_disturbance_estimate_corrects_a_wrong_friction_model() {
    // The model's friction 30 % below the plant's: d̂ carries the difference.
    let sets = [
        "truth.friction.extend.static_force_n=39.0",
        "truth.friction.extend.coulomb_force_n=7.28",
        "truth.friction.extend.viscous_n_s_per_m=32.5",
        "truth.friction.retract.static_force_n=32.5",
        "truth.friction.retract.coulomb_force_n=7.54",
        "truth.friction.retract.viscous_n_s_per_m=32.5",
    ];
    let with = |extra: &[&str]| {
        let all: Vec<String> = sets.iter().chain(extra).map(|s| s.to_string()).collect();
        run(&rig(ControllerKind::Lugre).with_overrides(&all).expect("valid"), "sine:0.15,0.1,0.1").metrics.ss_peak_error_m
    };
    let without = with(&["controller.disturbance_compensation=false"]);
    let default = with(&[]);
    assert!(default < 0.5 * without, "with d̂ {} mm, without {} mm", mm(default), mm(without));
}
