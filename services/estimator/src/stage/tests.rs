use pneuservo_core::config::Config;
use pneuservo_core::estimation::estimator::Estimator;
use pneuservo_core::config::params::Params;
use pneuservo_interfaces::samples::CycleHeader;
use pneuservo_interfaces::{EstimatorState, Measurement};
use pneuservo_runtime::convert::{EstimatorStateExt, MeasurementExt};
use pneuservo_runtime::stage::{Cycle, SeqEvent, SeqTracker, Stage, StepOutput};
use pneuservo_runtime::trajectory::TrajectorySchedule;

use super::EstimatorStage;

/// The rig stand-in's sensors: the Kalman filter, whose state a seq restart must clear.
fn params() -> Params {
    let config = Config::from_toml_str("[sensors]\nprofile = \"rig\"\n").expect("config");
    Params::designed(&config).expect("params")
}

fn measurement(seq: u64, position_m: f64) -> Measurement {
    Measurement {
        header: CycleHeader::new(seq, 1_000_000),
        position_m,
        p1_pa: 3.0e5,
        p2_pa: 2.5e5,
        velocity_m_s: 0.0,
        supply_pa: 6.0e5,
        status: Default::default(),
        reserved: 0,
    }
}

fn step(stage: &mut EstimatorStage, schedule: &TrajectorySchedule, m: &Measurement) -> EstimatorState {
    let cycle = Cycle { header: m.header, trajectory: schedule, newest_measurement: None };
    match stage.step(&cycle, m, None) {
        StepOutput::Publish { output, trace: None } => output,
        other => panic!("the estimator publishes every cycle, got {other:?}"),
    }
}

#[test]
fn every_measurement_gives_the_core_estimate_of_the_same_cycle() {
    let p = params();
    let schedule = TrajectorySchedule::new(p.rig.stroke_m, p.period);
    let mut stage = EstimatorStage::new(&p);
    let mut core = Estimator::new(&p.estimator, &p.rig, p.period.s);
    for seq in 0..50 {
        let m = measurement(seq, 0.001 * seq as f64);
        let out = step(&mut stage, &schedule, &m);
        let expected = core.step(&m.reading(), 0.0);
        assert_eq!(out.header, m.header);
        assert_eq!(out.estimate(), expected, "seq {seq}: the stage must give the very bits of core");
        assert_eq!(out.publish_count, 0, "the runtime stamps the count, not the stage");
    }
}

#[test]
fn reset_starts_the_filter_afresh() {
    let p = params();
    let schedule = TrajectorySchedule::new(p.rig.stroke_m, p.period);
    let mut stage = EstimatorStage::new(&p);
    for seq in 0..20 {
        step(&mut stage, &schedule, &measurement(seq, 0.1));
    }
    stage.reset();
    let mut fresh = EstimatorStage::new(&p);
    for seq in 0..5 {
        let m = measurement(seq, 0.02);
        assert_eq!(step(&mut stage, &schedule, &m), step(&mut fresh, &schedule, &m));
    }
}

#[test]
fn non_finite_measurements_are_stepped_and_a_reset_recovers_from_them() {
    let p = params();
    let schedule = TrajectorySchedule::new(p.rig.stroke_m, p.period);
    let mut stage = EstimatorStage::new(&p);
    for (seq, x) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY].into_iter().enumerate() {
        let out = step(&mut stage, &schedule, &measurement(seq as u64, x));
        assert_eq!(out.header.seq, seq as u64);
    }
    stage.reset();
    for seq in 0..10 {
        let e = step(&mut stage, &schedule, &measurement(seq, 0.05)).estimate();
        assert!(e.x1_m.is_finite() && e.x2_m_s.is_finite() && e.x3_n.is_finite(), "{e:?}");
    }
}

#[test]
fn lost_measurements_are_a_gap_for_the_runtime_and_a_restart_resets() {
    // What run_stage does with the seq of each measurement before it steps on it.
    let p = params();
    let schedule = TrajectorySchedule::new(p.rig.stroke_m, p.period);
    let mut stage = EstimatorStage::new(&p);
    let mut tracker = SeqTracker::new();
    let mut resets = 0;
    for seq in [0, 1, 2, 5, 6, 0, 1] {
        if let SeqEvent::Restart { .. } = tracker.observe(seq) {
            stage.reset();
            resets += 1;
        }
        step(&mut stage, &schedule, &measurement(seq, 0.01));
    }
    assert_eq!((tracker.gaps, resets), (2, 1));
}
