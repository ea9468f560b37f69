//! Slow moves through the Stribeck part of the map on the rig stand-in: the Kalman filter that
//! carries the bristle state (`estimator.kalman_bristle_state`, auto's default) against the
//! friction model run open-loop on the filter's velocity, which lets the piston stick and slip.

mod common;

use common::{config, run};
use pneuservo_core::config::{ControllerKind, GainProfile, SensorProfile};

/// The mean over noise seeds 1-6 of the steady-state peak error, mm (one seed's varies by ±25 %).
fn mean_peak_mm(spec: &str, sets: &[&str]) -> f64 {
    let seeds = 1..=6;
    let total: f64 = seeds
        .clone()
        .map(|seed| {
            let mut overrides: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            overrides.push(format!("sensors.seed={seed}"));
            let c = config(ControllerKind::Lugre, GainProfile::Auto, SensorProfile::Rig).with_overrides(&overrides).expect("valid overrides");
            run(&c, spec).metrics.ss_peak_error_m * 1e3
        })
        .sum();
    total / seeds.count() as f64
}

#[test]
fn the_bristle_state_filter_holds_a_2_mm_per_s_trapezoid_that_the_open_loop_model_lets_slip() {
    let spec = "trapezoid:0.1,0.2,0.002";
    let with_state = mean_peak_mm(spec, &[]);
    let open_loop = mean_peak_mm(spec, &["estimator.kalman_bristle_state=false"]);
    // Measured: 0.99 mm against 3.39 mm (means of seeds 1-6).
    assert!(with_state <= 1.5, "with the bristle state {with_state} mm");
    assert!(open_loop >= 2.0 * with_state, "open-loop model {open_loop} mm, with the bristle state {with_state} mm");
}
