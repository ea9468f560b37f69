//! Property checks of core's inputs and steps, run with many generated cases:
//!
//! ```sh
//! cargo run --release -p pneuservo-core --example properties            # 100 000 cases per target
//! cargo run --release -p pneuservo-core --example properties -- 1000    # fewer
//! ```
//!
//! Prints, per target, the cases run and the failures (a panic is a failure). The same targets
//! run with proptest's default count in `cargo test` (`core/tests/properties.rs` includes this file).

use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use pneuservo_proptest_harness::report;

use pneuservo_core::control::compensator::Compensator;
use pneuservo_core::control::controller_for;
use pneuservo_core::config::Config;
use pneuservo_core::estimation::estimator::{Estimator, StateEstimate};
use pneuservo_core::model::friction::FrictionEstimate;
use pneuservo_core::config::params::Params;
use pneuservo_core::model::sensor::SensorReading;
use pneuservo_core::trajectory::{ReferenceSample, Trajectory};

/// Any f64 a broken sensor or a bug could produce: ordinary values, huge ones, and non-finite.
pub fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -1e6f64..1e6,
        1 => proptest::num::f64::ANY,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

/// The rig stand-in's default parameters, designed once.
fn params() -> Params {
    let config = Config::default().with_overrides(&["sensors.profile=rig".to_string()]).unwrap_or_else(|e| panic!("built-in overrides: {e}"));
    Params::designed(&config).unwrap_or_else(|e| panic!("built-in config: {e}"))
}

/// The default config with its design pinned (explicit rates), so validating a generated config
/// does not rerun the design's stability search for every case.
fn pinned(config: &Config, designed: &Params) -> Config {
    let trajectory = Trajectory::parse("step:0.25").unwrap_or_else(|e| panic!("built-in trajectory: {e}"));
    let g = *controller_for(designed, &trajectory).gains();
    let mut c = config.clone();
    c.controller.tau1_m_s.get_or_insert(g.tau1_m_s);
    c.controller.tau2_n.get_or_insert(g.tau2_n);
    c.controller.tau3_n_per_s.get_or_insert(g.tau3_n_per_s);
    c.observer.tau_z_per_s.get_or_insert(designed.tau_z_per_s);
    c
}

/// The controller on arbitrary estimates, references and friction estimates: the valve commands
/// are always finite, u within ±u_limit and u1, u2 within 0-5 V.
fn controller_commands_are_always_finite_and_within_limits(runner: &mut TestRunner) -> Result<(), String> {
    let p = params();
    let trajectory = Trajectory::parse("sine:0.15,0.1,0.5").map_err(|e| e.to_string())?;
    let limit = p.controller.u_limit_v;
    let law0 = controller_for(&p, &trajectory);
    let strategy = (proptest::array::uniform5(any_number()), proptest::array::uniform4(any_number()), proptest::array::uniform4(any_number()));
    report(runner.run(&strategy, |(x, r, f)| {
        let mut law = law0.clone();
        let estimate = StateEstimate { x1_m: x[0], x2_m_s: x[1], x3_n: x[2], p1_pa: x[3], p2_pa: x[4], disturbance_hat_n: r[3], friction_scale_hat: 1.0, mass_hat_kg: 0.0, supply_pa: f[3], filter_friction: None };
        let reference = ReferenceSample { x_m: r[0], v_m_s: r[1], a_m_s2: r[2], j_m_s3: 0.0 };
        let friction = FrictionEstimate { friction_hat_n: f[0], bristle_hat_m: f[1], bristle_rate_hat_m_s: f[2], stribeck_n: 30.0 };
        let out = law.step(&reference, &estimate, &friction);
        prop_assert!(out.u_v.is_finite() && out.u_v.abs() <= limit, "u {}", out.u_v);
        prop_assert!((0.0..=5.0).contains(&out.u1_v) && (0.0..=5.0).contains(&out.u2_v), "u1 {} u2 {}", out.u1_v, out.u2_v);
        Ok(())
    }))
}

/// The estimator on arbitrary readings, then a sane one: never a panic, and a finite reading
/// after any garbage gives a finite estimate (no state poisoned for good).
fn estimator_recovers_from_any_reading(runner: &mut TestRunner) -> Result<(), String> {
    let p = params();
    let fresh = Estimator::new(&p.estimator, &p.rig, p.period.s);
    let strategy = proptest::collection::vec(proptest::array::uniform5(any_number()), 1..20);
    report(runner.run(&strategy, |readings| {
        let mut e = fresh.clone();
        for r in &readings {
            let _ = e.step(&SensorReading { position_m: r[0], p1_pa: r[1], p2_pa: r[2], velocity_m_s: r[3], supply_pa: r[4] }, 0.0);
        }
        let sane = SensorReading { position_m: 0.1, p1_pa: 2e5, p2_pa: 2e5, velocity_m_s: f64::NAN, supply_pa: 6e5 };
        let mut last = e.step(&sane, 0.0);
        for _ in 0..3 {
            last = e.step(&sane, 0.0);
        }
        prop_assert!(last.x1_m.is_finite() && last.x2_m_s.is_finite() && last.x3_n.is_finite() && last.disturbance_hat_n.is_finite(), "{last:?}");
        Ok(())
    }))
}

/// The friction observer on arbitrary velocities and surfaces: F̂ never beyond its bound, and a
/// finite input after garbage gives a finite F̂.
fn observer_stays_bounded(runner: &mut TestRunner) -> Result<(), String> {
    let p = params();
    let bound = p.observer.friction_bound_n;
    let fresh = Compensator::new(&p);
    let strategy = proptest::collection::vec((any_number(), any_number()), 1..20);
    report(runner.run(&strategy, |inputs| {
        let mut observer = fresh.clone();
        let reference = ReferenceSample::default();
        for (x2, x1) in &inputs {
            let estimate = StateEstimate { x1_m: *x1, x2_m_s: *x2, ..StateEstimate::default() };
            let f = observer.step(&estimate, &reference, p.period.s);
            prop_assert!(!(f.friction_hat_n.abs() > bound), "F̂ {} beyond {bound}", f.friction_hat_n);
        }
        let f = observer.step(&StateEstimate { x1_m: 0.1, x2_m_s: 0.01, ..StateEstimate::default() }, &reference, p.period.s);
        prop_assert!(f.friction_hat_n.is_finite(), "{f:?}");
        Ok(())
    }))
}

/// Trajectory specs: any text parses or is refused without a panic; one that parses samples to
/// finite values at any finite time.
fn trajectory_specs_parse_or_are_refused(runner: &mut TestRunner) -> Result<(), String> {
    let spec = prop_oneof![
        ".{0,40}",
        ("(step|steps|sine|trapezoid):", proptest::collection::vec(any_number(), 0..5)).prop_map(|(kind, v)| {
            format!("{kind}{}", v.iter().map(f64::to_string).collect::<Vec<_>>().join(","))
        }),
    ];
    report(runner.run(&(spec, -1e3f64..1e3), |(spec, t)| {
        if let Ok(trajectory) = Trajectory::parse(&spec) {
            let s = trajectory.sample(t);
            prop_assert!(s.x_m.is_finite() && s.v_m_s.is_finite() && s.a_m_s2.is_finite(), "{spec} at {t}: {s:?}");
        }
        Ok(())
    }))
}

/// Config text and `--set` values: parse or are refused without a panic; a refused `--set`
/// names its key.
fn config_text_and_overrides_never_panic(runner: &mut TestRunner) -> Result<(), String> {
    const KEYS: [&str; 8] = [
        "rig.mass_kg",
        "friction.extend.static_force_n",
        "sensors.adc_bits",
        "timing.period_us",
        "controller.profile",
        "controller.auto_delay_margin_cycles",
        "estimator.kalman_disturbance_rate_n_per_s",
        "truth.rig.supply_pressure_pa",
    ];
    let value = prop_oneof![any_number().prop_map(|v| v.to_string()), "[a-z\"]{0,8}", Just("true".to_string()), Just("-1".to_string())];
    let designed = params();
    let base = pinned(&Config::default(), &designed);
    let strategy = (".{0,200}", proptest::sample::select(&KEYS[..]), value);
    report(runner.run(&strategy, |(text, key, value)| {
        if let Ok(config) = Config::from_toml_str(&text) {
            let _ = Params::designed(&pinned(&config, &designed));
        }
        match base.with_overrides(&[format!("{key}={value}")]) {
            Ok(config) => {
                if let Err(e) = Params::designed(&config) {
                    prop_assert!(!e.to_string().is_empty());
                }
            }
            Err(e) => prop_assert!(e.to_string().contains(key), "`{key}={value}`: {e}"),
        }
        Ok(())
    }))
}

pneuservo_proptest_harness::property_targets! {
    "controller commands" => controller_commands_are_always_finite_and_within_limits,
    "estimator steps" => estimator_recovers_from_any_reading,
    "observer steps" => observer_stays_bounded,
    "trajectory specs" => trajectory_specs_parse_or_are_refused,
    "config text and --set" => config_text_and_overrides_never_panic,
}
