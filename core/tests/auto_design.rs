//! The claims of the delay-aware auto design (`controller.profile = "auto"`, the default).

mod common;

use common::{config, run};
use pneuservo_core::config::{Config, ControllerKind, GainProfile, SensorProfile};
use pneuservo_core::design::{check, loop_spec, operating_points};
use pneuservo_core::config::params::Params;
use pneuservo_core::design::sampled_loop::LoopRates;

fn mm(m: f64) -> f64 {
    m * 1e3
}

#[test]
fn ideal_sensors_track_no_worse_than_the_tuned_profile_and_the_small_step_is_no_relay() {
    // Today's tuned figures (docs/results.md): 0.1 Hz 0.257 mm, 0.5 Hz 0.555 mm, 1 Hz 4.708 mm.
    for (spec, tuned_mm) in [("sine:0.15,0.1,0.1", 0.257), ("sine:0.15,0.1,0.5", 0.555), ("sine:0.15,0.1,1", 4.708)] {
        let m = run(&config(ControllerKind::Lugre, GainProfile::Auto, SensorProfile::Paper), spec).metrics;
        assert!(mm(m.ss_peak_error_m) <= 1.1 * tuned_mm, "{spec}: {} mm vs tuned {tuned_mm} mm", mm(m.ss_peak_error_m));
    }
    let small = run(&config(ControllerKind::Lugre, GainProfile::Auto, SensorProfile::Paper), "step:0.01").metrics;
    assert!(small.saturated_fraction < 0.05 && small.mean_abs_du_v <= 0.05, "{small:?}");
    let tuned = run(&config(ControllerKind::Lugre, GainProfile::Tuned, SensorProfile::Paper), "step:0.01").metrics;
    assert!(tuned.saturated_fraction > 0.5, "the tuned profile's 0.01 m step ends in a relay: {tuned:?}");
}

#[test]
fn on_the_rig_stand_in_the_auto_design_ends_the_limit_cycle_of_the_tuned_one() {
    for spec in ["step:0.25", "sine:0.15,0.1,0.5"] {
        let auto = run(&config(ControllerKind::Lugre, GainProfile::Auto, SensorProfile::Rig), spec).metrics;
        let tuned = run(&config(ControllerKind::Lugre, GainProfile::Tuned, SensorProfile::Rig), spec).metrics;
        assert!(tuned.saturated_fraction > 0.9, "{spec}: tuned saturates {}", tuned.saturated_fraction);
        assert!(auto.saturated_fraction < 0.05, "{spec}: auto saturates {}", auto.saturated_fraction);
        assert!(auto.ss_peak_error_m < 0.2 * tuned.ss_peak_error_m, "{spec}: auto {} mm vs tuned {} mm", mm(auto.ss_peak_error_m), mm(tuned.ss_peak_error_m));
    }
    let half_hz = run(&config(ControllerKind::Lugre, GainProfile::Auto, SensorProfile::Rig), "sine:0.15,0.1,0.5").metrics;
    assert!(mm(half_hz.ss_peak_error_m) <= 2.0, "0.5 Hz: {} mm", mm(half_hz.ss_peak_error_m));
    let one_hz = run(&config(ControllerKind::Lugre, GainProfile::Auto, SensorProfile::Rig), "sine:0.15,0.1,1").metrics;
    assert!(mm(one_hz.ss_peak_error_m) <= 6.0, "1 Hz: {} mm", mm(one_hz.ss_peak_error_m));
}

#[test]
fn on_the_rig_stand_in_lugre_beats_mss_with_the_auto_design() {
    for spec in ["step:0.25", "step:0.05", "sine:0.15,0.1,0.1", "sine:0.15,0.1,0.5", "sine:0.15,0.1,1"] {
        let new = run(&config(ControllerKind::Lugre, GainProfile::Auto, SensorProfile::Rig), spec).metrics;
        let mss = run(&config(ControllerKind::Mss, GainProfile::Auto, SensorProfile::Rig), spec).metrics;
        assert!(new.ss_peak_error_m < mss.ss_peak_error_m, "{spec}: new {} mm, MSS {} mm", mm(new.ss_peak_error_m), mm(mss.ss_peak_error_m));
    }
}

fn rates_of(p: &Params) -> LoopRates {
    let c = &p.controller;
    let a = c.auto.expect("auto design");
    LoopRates { tau_z_per_s: p.tau_z_per_s, ..a.rates }
}

#[test]
fn the_design_check_says_yes_to_the_auto_design_and_no_to_tuned_on_the_rig() {
    let mut c = Config::default();
    c.sensors.profile = SensorProfile::Rig;
    let p = Params::designed(&c).expect("valid");
    let auto = p.controller.auto.expect("auto design");
    assert!(auto.stable, "{auto:?}");
    let checked = check(&loop_spec(&p), &rates_of(&p), &operating_points(&p), &p.controller.auto_shape);
    assert!(checked.stable && checked.max_pole_radius < 1.0, "{checked:?}");

    c.controller.profile = GainProfile::Tuned;
    let tuned = Params::designed(&c).expect("valid");
    let g = pneuservo_core::control::controller_for(&tuned, &pneuservo_core::trajectory::Trajectory::parse("step:0.25").expect("ok"));
    let rates = LoopRates::from_gains(g.gains(), tuned.tau_z_per_s);
    let checked = check(&loop_spec(&tuned), &rates, &operating_points(&tuned), &p.controller.auto_shape);
    assert!(!checked.stable && checked.max_pole_radius > 1.0, "{checked:?}");
    assert!(checked.max_loop_gain > 2.0, "tuned's per-sample gain {}", checked.max_loop_gain);
}

#[test]
fn the_design_slows_down_as_the_delays_grow() {
    let omega = |lag_s: f64, dead_s: f64| {
        let mut c = Config::default();
        c.sensors.profile = SensorProfile::Rig;
        c.sensors.valve_time_constant_s = Some(lag_s);
        c.sensors.valve_dead_time_s = Some(dead_s);
        Params::designed(&c).expect("valid").controller.auto.expect("auto").omega_per_s
    };
    let (none, lag, both) = (omega(0.0, 0.0), omega(0.003, 0.0), omega(0.003, 0.00232));
    assert!(none > lag && lag > both, "ω without delays {none}, with 3 ms lag {lag}, and 2 periods dead time {both}");
}

#[test]
fn a_dead_time_too_long_for_the_delay_margin_keeps_the_fastest_design_stable_for_it() {
    // Three periods of dead time: only a parked loop (ω = 1, below OMEGA_USEFUL) is stable with
    // a fourth (the margin), so the design gives the margin up rather than park the piston.
    let mut c = config(ControllerKind::Lugre, GainProfile::Auto, SensorProfile::Rig);
    c.sensors.valve_dead_time_s = Some(0.00348);
    let p = Params::designed(&c).expect("valid");
    let auto = p.controller.auto.expect("auto design");
    assert!(auto.stable && auto.delay_margin_cycles == 0, "{auto:?}");
    assert!(auto.omega_per_s > 5.0, "{auto:?}");
    let kept = pneuservo_core::design::AutoShape { delay_margin_cycles: 0, ..p.controller.auto_shape };
    let checked = check(&loop_spec(&p), &rates_of(&p), &operating_points(&p), &kept);
    assert!(checked.stable, "{checked:?}");
    let m = run(&c, "sine:0.15,0.1,0.1").metrics;
    assert!(mm(m.ss_peak_error_m) <= 1.5 && m.saturated_fraction < 0.05, "{m:?}");
    let step = run(&c, "step:0.25").metrics;
    assert!(mm(step.ss_peak_error_m) <= 0.5, "{step:?}");
}
