use pneuservo_core::control::compensator::Compensator;
use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::samples::{CycleHeader, OperatorTrajectory};
use pneuservo_interfaces::{EstimatorState, ObserverFriction};
use pneuservo_runtime::convert::{EstimatorStateExt, ObserverFrictionExt};
use pneuservo_runtime::stage::{Cycle, SeqEvent, SeqTracker, Skip, Stage, StepOutput};
use pneuservo_runtime::trajectory::TrajectorySchedule;

use super::ObserverStage;

fn params() -> Params {
    let config = Config::from_toml_str("[controller]\nkind = \"lugre\"\n").expect("config");
    Params::designed(&config).expect("params")
}

fn schedule(p: &Params, trajectories: &[(&str, u64, u64)]) -> TrajectorySchedule {
    let mut s = TrajectorySchedule::new(p.rig.stroke_m, p.period);
    for &(spec, generation, start_seq) in trajectories {
        let msg = OperatorTrajectory::new(spec, generation, start_seq, p.period.ns).expect("spec fits");
        assert!(s.accept(&msg), "{spec} accepted");
    }
    s
}

fn state(p: &Params, seq: u64, x1_m: f64, x2_m_s: f64) -> EstimatorState {
    EstimatorState {
        header: CycleHeader::new(seq, p.period.ns),
        x1_m,
        x2_m_s,
        x3_n: 10.0,
        p1_pa: 3.0e5,
        p2_pa: 2.9e5,
        disturbance_hat_n: 0.0,
        friction_scale_hat: 1.0,
        mass_hat_kg: 0.0,
        supply_pa: f64::NAN,
        filter_friction_hat_n: f64::NAN,
        filter_bristle_hat_m: f64::NAN,
        filter_bristle_rate_hat_m_s: f64::NAN,
        publish_count: seq + 1,
    }
}

fn step(stage: &mut ObserverStage, schedule: &TrajectorySchedule, s: &EstimatorState) -> StepOutput<ObserverFriction, pneuservo_runtime::stage::Never> {
    stage.step(&Cycle { header: s.header, trajectory: schedule, newest_measurement: None }, s, None)
}

fn published(out: StepOutput<ObserverFriction, pneuservo_runtime::stage::Never>) -> ObserverFriction {
    match out {
        StepOutput::Publish { output, trace: None } => output,
        other => panic!("expected a friction estimate, got {other:?}"),
    }
}

#[test]
fn without_a_trajectory_the_cycle_is_skipped() {
    let p = params();
    let mut stage = ObserverStage::new(&p);
    let out = step(&mut stage, &schedule(&p, &[]), &state(&p, 0, 0.0, 0.0));
    assert_eq!(out, StepOutput::Skip(Skip::NoReference));
}

#[test]
fn a_trajectory_that_starts_later_applies_from_its_start_cycle() {
    let p = params();
    let s = schedule(&p, &[("step:0.1", 1, 10)]);
    let mut stage = ObserverStage::new(&p);
    assert_eq!(step(&mut stage, &s, &state(&p, 9, 0.0, 0.0)), StepOutput::Skip(Skip::NoReference));
    assert_eq!(published(step(&mut stage, &s, &state(&p, 10, 0.0, 0.0))).header.seq, 10);
}

#[test]
fn the_estimate_is_core_s_compensator_on_the_reference_of_the_same_cycle() {
    let p = params();
    let s = schedule(&p, &[("sine:0.1,0.05,1", 1, 0)]);
    let trajectory = Trajectory::parse("sine:0.1,0.05,1").expect("spec");
    let mut stage = ObserverStage::new(&p);
    let mut core = Compensator::new(&p);
    for seq in 0..100 {
        let x = state(&p, seq, 0.1 + 1e-4 * seq as f64, 0.02);
        let out = published(step(&mut stage, &s, &x));
        let expected = core.step(&x.estimate(), &trajectory.sample(p.period.cycle_time_s(seq)), p.period.s);
        assert_eq!(out.header, x.header);
        assert_eq!(out.estimate(), expected, "seq {seq}");
    }
}

#[test]
fn reset_starts_the_observer_afresh() {
    let p = params();
    let s = schedule(&p, &[("step:0.1", 1, 0)]);
    let mut stage = ObserverStage::new(&p);
    for seq in 0..30 {
        step(&mut stage, &s, &state(&p, seq, 0.05, 0.1));
    }
    stage.reset();
    let mut fresh = ObserverStage::new(&p);
    for seq in 0..5 {
        let x = state(&p, seq, 0.05, 0.1);
        assert_eq!(step(&mut stage, &s, &x), step(&mut fresh, &s, &x));
    }
}

#[test]
fn non_finite_states_do_not_stop_the_observer_and_a_reset_recovers() {
    let p = params();
    let s = schedule(&p, &[("step:0.1", 1, 0)]);
    let mut stage = ObserverStage::new(&p);
    for (seq, v) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY].into_iter().enumerate() {
        assert_eq!(published(step(&mut stage, &s, &state(&p, seq as u64, v, v))).header.seq, seq as u64);
    }
    stage.reset();
    for seq in 0..10 {
        let f = published(step(&mut stage, &s, &state(&p, seq, 0.05, 0.01)));
        assert!(f.friction_hat_n.is_finite() && f.bristle_hat_m.is_finite(), "{f:?}");
    }
}

#[test]
fn lost_states_are_counted_as_a_gap_by_the_runtime() {
    // The observer used to log lost estimates without counting them; the runtime's tracker
    // counts them for every stage alike.
    let mut tracker = SeqTracker::new();
    let events: Vec<SeqEvent> = [3, 4, 8].into_iter().map(|seq| tracker.observe(seq)).collect();
    assert_eq!(events, [SeqEvent::InOrder, SeqEvent::InOrder, SeqEvent::Gap { missing: 3 }]);
    assert_eq!(tracker.gaps, 3);
}
