//! The auto design over `[design.uncertainty]`: it holds what it says it holds, names what it gave
//! up, and never parks the loop.

use pneuservo_core::config::{Config, SensorProfile};
use pneuservo_core::design::robust::{cases, check_box, given_up};
use pneuservo_core::design::{loop_spec, OMEGA_MIN};
use pneuservo_core::config::params::Params;
use pneuservo_core::design::sampled_loop::LoopRates;

fn rig(sets: &[&str]) -> Params {
    let mut c = Config::default();
    c.sensors.profile = SensorProfile::Rig;
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Params::designed(&c.with_overrides(&sets).expect("valid")).expect("valid params")
}

fn rates_of(p: &Params) -> LoopRates {
    LoopRates { tau_z_per_s: p.tau_z_per_s, ..p.controller.auto.expect("auto design").rates }
}

#[test]
fn the_design_is_stable_over_the_part_of_the_box_it_says_it_holds_and_names_the_rest() {
    let p = rig(&[]);
    let auto = p.controller.auto.expect("auto design");
    assert!(auto.stable, "{auto:?}");
    let held = auto.box_held.expect("a box was asked for");
    let spec = loop_spec(&p);
    let on_held = check_box(&cases(&p, &spec, &held), &rates_of(&p));
    assert!(on_held.stable, "{on_held:?}");
    // What it gave up is unstable at these rates, and is what the design reports.
    let on_asked = check_box(&cases(&p, &spec, &p.uncertainty), &rates_of(&p));
    let lost = given_up(&p.uncertainty, &held);
    assert_eq!(on_asked.stable, lost.is_empty(), "{on_asked:?} {lost:?}");
    if !on_asked.stable {
        assert!(on_asked.fast_pole_radius >= 1.0 && on_asked.worst != p.uncertainty.model(), "{on_asked:?}");
    }
    // The rig stand-in's default holds the whole default box, every one of its 32 corners: with
    // the compression cancelled at x̂2 (`controller.pneumatic_estimate_weight = 1`) it gave up
    // nine ranges (a stroke end's air spring at 8 bar with a light payload, a fast valve and one
    // more period, 150 Hz; a light payload's presliding at 1 Hz).
    assert!(on_asked.stable && lost.is_empty(), "{on_asked:?} {lost:?}");
    let at_estimate = rig(&["controller.pneumatic_estimate_weight=1"]).controller.auto.expect("auto design");
    assert!(at_estimate.box_held != Some(p.uncertainty), "{at_estimate:?}");
}

#[test]
fn a_box_no_loop_of_this_kind_can_hold_is_given_up_by_name_with_its_worst_vertex() {
    // Without the mass estimate: with it, the filter and the law follow the mass and ×100 is held
    // (a 50 kg plant tracks the 0.1 Hz sine at 0.22 mm on the rig stand-in, 6 seeds).
    let p = rig(&["design.uncertainty.mass_scale_max=100", "controller.adapt_mass=false"]);
    let auto = p.controller.auto.expect("auto design");
    assert!(auto.stable, "the model still holds: {auto:?}");
    let held = auto.box_held.expect("a box");
    let lost = given_up(&p.uncertainty, &held);
    assert!(lost.iter().any(|l| l.starts_with("mass above") && l.contains("x100.000")), "{lost:?}");
    let on_asked = check_box(&cases(&p, &loop_spec(&p), &p.uncertainty), &rates_of(&p));
    assert!(!on_asked.stable, "{on_asked:?}");
    assert!(on_asked.worst.mass_scale > 10.0, "the worst plant is a heavy one: {}", on_asked.worst);
}

#[test]
fn a_box_that_is_the_model_alone_is_the_nominal_design() {
    let model_only = [
        "design.uncertainty.supply_pressure_min_pa=500000",
        "design.uncertainty.supply_pressure_max_pa=500000",
        "design.uncertainty.mass_scale_min=1",
        "design.uncertainty.mass_scale_max=1",
        "design.uncertainty.friction_scale_min=1",
        "design.uncertainty.friction_scale_max=1",
        "design.uncertainty.valve_lag_scale_min=1",
        "design.uncertainty.valve_lag_scale_max=1",
        "design.uncertainty.extra_dead_time_periods=0",
    ];
    let p = rig(&model_only);
    assert!(p.uncertainty.is_model_only());
    let auto = p.controller.auto.expect("auto design");
    assert!(auto.stable && auto.box_held.is_none(), "{auto:?}");
    // The box only ever lowers or keeps ω: the full box's design is no faster.
    let boxed = rig(&[]).controller.auto.expect("auto design");
    assert!(boxed.omega_per_s <= auto.omega_per_s * 1.0001, "box {} vs model {}", boxed.omega_per_s, auto.omega_per_s);
}

#[test]
fn with_nothing_stable_at_the_stroke_ends_the_design_keeps_the_interior_never_a_parked_loop() {
    // Four periods of dead time behind the rig stand-in's 3 ms valve: no useful ω holds the
    // dead-volume ends (only ω = 1, a parked piston, below OMEGA_USEFUL); the interior positions
    // hold a real loop, and it says what it gave up. (Ten periods behind a 20 ms valve, the case
    // this test had before the compression was cancelled mostly at x2d, now hold the ends.)
    let p = rig(&["sensors.valve_dead_time_s=0.00464"]);
    let auto = p.controller.auto.expect("auto design");
    assert!(auto.ends_given_up && auto.stable, "{auto:?}");
    assert!(auto.omega_per_s > 5.0 * OMEGA_MIN, "a loop, not a parked piston: {auto:?}");
    // The model's own default keeps the whole stroke.
    assert!(!rig(&[]).controller.auto.expect("auto design").ends_given_up);
}
