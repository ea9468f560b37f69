//! The claims of the reproduction, checked on the paper's scenarios (docs/design.md §8).

mod common;

use common::{config, paper_scenarios, run};
use pneuservo_core::config::{ControllerKind, GainProfile, SensorProfile};

#[test]
fn tuned_lugre_beats_mss_in_every_paper_scenario() {
    let mut failures = Vec::new();
    for spec in paper_scenarios() {
        let new = run(&config(ControllerKind::Lugre, GainProfile::Tuned, SensorProfile::Paper), &spec).metrics;
        let mss = run(&config(ControllerKind::Mss, GainProfile::Tuned, SensorProfile::Paper), &spec).metrics;
        if new.ss_peak_error_m >= mss.ss_peak_error_m {
            failures.push(format!("{spec}: new {:.4} mm >= MSS {:.4} mm", new.ss_peak_error_m * 1e3, mss.ss_peak_error_m * 1e3));
        }
    }
    assert!(failures.is_empty(), "MSS + LuGre not better in: {failures:#?}");
}

#[test]
fn tuned_step_rises_within_0_3_s_and_settles_below_half_a_millimetre() {
    let m = run(&config(ControllerKind::Lugre, GainProfile::Tuned, SensorProfile::Paper), "step:0.25").metrics;
    let rise = m.rise_time_s.expect("the step is reached");
    assert!(rise <= 0.3, "rise time {rise} s");
    assert!(m.ss_peak_error_m < 0.5e-3, "ss peak {} mm", m.ss_peak_error_m * 1e3);
}

#[test]
fn paper_gains_make_a_sampled_relay_and_a_runaway_friction_estimate() {
    for spec in ["step:0.25", "sine:0.15,0.1,0.1", "sine:0.15,0.1,1"] {
        for kind in [ControllerKind::Mss, ControllerKind::Lugre] {
            let r = run(&config(kind, GainProfile::Paper, SensorProfile::Paper), spec);
            assert!(r.metrics.saturated_fraction > 0.9, "{spec} {kind:?}: saturated {}", r.metrics.saturated_fraction);
            if kind == ControllerKind::Lugre {
                let max_f = r.records.iter().map(|c| c.friction.friction_hat_n.abs()).fold(0.0, f64::max);
                assert!(max_f > 100.0, "{spec}: max |F̂| = {max_f} N");
            }
        }
        // ... and with the literal τz the "new" controller is worse than plain MSS.
        let new = run(&config(ControllerKind::Lugre, GainProfile::Paper, SensorProfile::Paper), spec).metrics;
        let mss = run(&config(ControllerKind::Mss, GainProfile::Paper, SensorProfile::Paper), spec).metrics;
        assert!(new.ss_peak_error_m > mss.ss_peak_error_m, "{spec}");
    }
}

#[test]
fn the_friction_estimate_tracks_the_true_friction_with_tuned_gains() {
    let r = run(&config(ControllerKind::Lugre, GainProfile::Tuned, SensorProfile::Paper), "sine:0.15,0.1,0.5");
    let tail = &r.records[r.records.len() / 2..];
    let rms = (tail.iter().map(|c| (c.friction.friction_hat_n - c.truth.friction_n).powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
    let true_rms = (tail.iter().map(|c| c.truth.friction_n.powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
    assert!(rms < 0.5 * true_rms, "F̂ error RMS {rms} N vs true friction RMS {true_rms} N");
}

#[test]
fn runs_are_deterministic_to_the_bit_even_with_noise() {
    for sensors in [SensorProfile::Paper, SensorProfile::Rig] {
        let c = config(ControllerKind::Lugre, GainProfile::Tuned, sensors);
        let a = run(&c, "sine:0.15,0.1,1");
        let b = run(&c, "sine:0.15,0.1,1");
        assert_eq!(a.records.len(), b.records.len());
        for (x, y) in a.records.iter().zip(&b.records) {
            assert_eq!(x.truth.state.x_m.to_bits(), y.truth.state.x_m.to_bits());
            assert_eq!(x.control.u_v.to_bits(), y.control.u_v.to_bits());
        }
    }
}

#[test]
fn the_rig_stand_in_stays_finite_and_within_the_valve_range() {
    let r = run(&config(ControllerKind::Lugre, GainProfile::Tuned, SensorProfile::Rig), "sine:0.15,0.1,0.5");
    for c in &r.records {
        assert!(c.reading.velocity_m_s.is_nan(), "the rig profile measures no velocity");
        assert!(c.control.u1_v.is_finite() && (0.0..=5.0).contains(&c.control.u1_v));
        assert!(c.control.u2_v.is_finite() && (0.0..=5.0).contains(&c.control.u2_v));
        assert!((0.0..=0.3).contains(&c.truth.state.x_m));
    }
    assert!(r.metrics.ss_peak_error_m < 0.05);
}

#[test]
fn the_kalman_estimator_beats_the_differentiator_on_the_rig_stand_in() {
    use pneuservo_core::config::EstimatorChoice;
    for spec in ["step:0.25", "sine:0.15,0.1,0.1"] {
        for kind in [ControllerKind::Mss, ControllerKind::Lugre] {
            let mut c = config(kind, GainProfile::Tuned, SensorProfile::Rig);
            let differentiator = run(&c, spec).metrics;
            c.estimator.kind = EstimatorChoice::Kalman;
            let kalman = run(&c, spec).metrics;
            assert!(
                kalman.ss_peak_error_m < 0.6 * differentiator.ss_peak_error_m,
                "{spec} {kind:?}: Kalman {} mm vs differentiator {} mm",
                kalman.ss_peak_error_m * 1e3,
                differentiator.ss_peak_error_m * 1e3
            );
        }
    }
}
