use std::time::Duration;

use pneuservo_core::control::controller_for;
use pneuservo_core::config::Config;
use pneuservo_core::model::friction::FrictionEstimate;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::samples::{CommandFlags, CommandMode, CycleHeader, OperatorTrajectory};
use pneuservo_interfaces::{ControllerTrace, EstimatorState, ObserverFriction, ValveCommand};
use pneuservo_runtime::convert::{EstimatorStateExt, ValveCommandExt};
use pneuservo_runtime::stage::{Cycle, SideWait, Skip, Stage, StepOutput};
use pneuservo_runtime::trajectory::TrajectorySchedule;

use super::{ControlCounters, ControllerStage};
use crate::ControllerOptions;

fn params(kind: &str) -> Params {
    let config = Config::from_toml_str(&format!("[controller]\nkind = \"{kind}\"\n")).expect("config");
    Params::designed(&config).expect("params")
}

fn real_time(p: &Params) -> ControllerOptions {
    ControllerOptions::new(p, false)
}

fn schedule(p: &Params, trajectories: &[(&str, u64, u64)]) -> TrajectorySchedule {
    let mut s = TrajectorySchedule::new(p.rig.stroke_m, p.period);
    for &(spec, generation, start_seq) in trajectories {
        assert!(s.accept(&OperatorTrajectory::new(spec, generation, start_seq, p.period.ns).expect("spec fits")), "{spec}");
    }
    s
}

fn state(p: &Params, seq: u64, x1_m: f64, x2_m_s: f64) -> EstimatorState {
    EstimatorState {
        header: CycleHeader::new(seq, p.period.ns),
        x1_m,
        x2_m_s,
        x3_n: 20.0,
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

fn friction(p: &Params, seq: u64, friction_hat_n: f64) -> ObserverFriction {
    ObserverFriction { header: CycleHeader::new(seq, p.period.ns), friction_hat_n, bristle_hat_m: 0.0, bristle_rate_hat_m_s: 0.0, stribeck_n: 0.0, publish_count: seq + 1 }
}

fn cycle<'a>(s: &EstimatorState, schedule: &'a TrajectorySchedule, newest_measurement: Option<u64>) -> Cycle<'a> {
    Cycle { header: s.header, trajectory: schedule, newest_measurement }
}

fn published(out: StepOutput<ValveCommand, ControllerTrace>) -> (ValveCommand, ControllerTrace) {
    match out {
        StepOutput::Publish { output, trace: Some(trace) } => (output, trace),
        other => panic!("expected a command and its trace, got {other:?}"),
    }
}

fn assert_within_limits(p: &Params, c: &ValveCommand) {
    assert!(c.u_v.is_finite() && c.u_v.abs() <= p.controller.u_limit_v, "{c:?}");
    assert_eq!(c.valve_pair_v(), [2.5 + c.u_v, 2.5 - c.u_v], "{c:?}");
}

#[test]
fn mss_commands_are_core_s_law_on_the_reference_of_the_same_cycle() {
    let p = params("mss");
    let s = schedule(&p, &[("step:0.1,0.2", 1, 0)]);
    let trajectory = Trajectory::parse("step:0.1,0.2").expect("spec");
    let mut law = controller_for(&p, &trajectory);
    let mut stage = ControllerStage::new(&p, &real_time(&p));
    for seq in 0..200 {
        let x = state(&p, seq, 0.0005 * seq as f64, 0.05);
        assert_eq!(stage.side_wait(&cycle(&x, &s, Some(seq)), &x), None, "mss in real time never waits for the observer");
        let (command, trace) = published(stage.step(&cycle(&x, &s, Some(seq)), &x, None));
        let control = law.step(&trajectory.sample(p.period.cycle_time_s(seq)), &x.estimate(), &FrictionEstimate::default());
        assert_eq!(command, ValveCommand::from_control(x.header, &control, CommandMode::Mss), "seq {seq}");
        assert_eq!((trace.header, trace.mode(), trace.trajectory_generation), (x.header, Ok(CommandMode::Mss), 1));
    }
}

#[test]
fn a_state_older_than_the_newest_measurement_is_stale() {
    let p = params("lugre");
    let s = schedule(&p, &[("step:0.1", 1, 0)]);
    let mut stage = ControllerStage::new(&p, &real_time(&p));
    let x = state(&p, 7, 0.0, 0.0);
    let late = cycle(&x, &s, Some(8));
    assert_eq!(stage.side_wait(&late, &x), None, "no wait for the friction of a stale cycle");
    assert_eq!(stage.step(&late, &x, None), StepOutput::Skip(Skip::Stale));
    assert_eq!(stage.counters(), ControlCounters::default(), "a stale cycle is no fallback");
}

#[test]
fn a_cycle_is_commanded_once() {
    let p = params("mss");
    let s = schedule(&p, &[("step:0.1", 1, 0)]);
    let mut stage = ControllerStage::new(&p, &real_time(&p));
    let x = state(&p, 3, 0.0, 0.0);
    published(stage.step(&cycle(&x, &s, Some(3)), &x, None));
    assert_eq!(stage.step(&cycle(&x, &s, Some(3)), &x, None), StepOutput::Skip(Skip::Stale));
    stage.reset();
    published(stage.step(&cycle(&x, &s, Some(3)), &x, None));
}

#[test]
fn without_a_trajectory_nothing_is_commanded() {
    let p = params("lugre");
    let s = schedule(&p, &[]);
    let mut stage = ControllerStage::new(&p, &real_time(&p));
    let x = state(&p, 0, 0.0, 0.0);
    assert_eq!(stage.side_wait(&cycle(&x, &s, None), &x), None);
    assert_eq!(stage.step(&cycle(&x, &s, None), &x, None), StepOutput::Skip(Skip::NoReference));
}

#[test]
fn lugre_waits_for_the_friction_of_the_cycle_as_configured() {
    let p = params("lugre");
    let s = schedule(&p, &[("step:0.1", 1, 0)]);
    let x = state(&p, 0, 0.0, 0.0);
    let mut opts = real_time(&p);
    opts.friction_wait = Duration::from_micros(300);
    assert_eq!(ControllerStage::new(&p, &opts).side_wait(&cycle(&x, &s, None), &x), Some(SideWait::For(Duration::from_micros(300))));
    let lockstep = ControllerOptions::new(&p, true);
    assert_eq!(ControllerStage::new(&p, &lockstep).side_wait(&cycle(&x, &s, None), &x), Some(SideWait::WhilePublished));
}

#[test]
fn mss_in_lockstep_waits_for_the_observer_and_ignores_its_estimate() {
    let p = params("mss");
    let s = schedule(&p, &[("step:0.1", 1, 0)]);
    let x = state(&p, 0, 0.0, 0.0);
    let mut stage = ControllerStage::new(&p, &ControllerOptions::new(&p, true));
    // The chain must not outrun the observer (its input queue would overflow).
    assert_eq!(stage.side_wait(&cycle(&x, &s, None), &x), Some(SideWait::WhilePublished));
    let friction = ObserverFriction { header: x.header, friction_hat_n: 40.0, ..Default::default() };
    let with = published(stage.step(&cycle(&x, &s, None), &x, Some(&friction)));
    let mut fresh = ControllerStage::new(&p, &ControllerOptions::new(&p, true));
    let without = published(fresh.step(&cycle(&x, &s, None), &x, None));
    assert_eq!(with, without, "plain MSS does not use the friction estimate");
    assert_eq!(with.0.mode(), Ok(CommandMode::Mss));
}

#[test]
fn a_missing_friction_estimate_falls_back_to_plain_mss_and_says_so() {
    let p = params("lugre");
    let s = schedule(&p, &[("step:0.1", 1, 0)]);
    let mut stage = ControllerStage::new(&p, &real_time(&p));
    let x0 = state(&p, 0, 0.0, 0.0);
    let (command, trace) = published(stage.step(&cycle(&x0, &s, None), &x0, Some(&friction(&p, 0, 12.0))));
    assert_eq!((command.mode(), trace.mode(), trace.friction_hat_n), (Ok(CommandMode::Lugre), Ok(CommandMode::Lugre), 12.0));

    let x1 = state(&p, 1, 0.0, 0.0);
    let (command, trace) = published(stage.step(&cycle(&x1, &s, None), &x1, None));
    assert_eq!((command.mode(), trace.mode()), (Ok(CommandMode::LugreFallbackMss), Ok(CommandMode::LugreFallbackMss)));
    assert_eq!(trace.friction_hat_n, 0.0, "the fallback uses no friction estimate");
    assert_within_limits(&p, &command);
    assert_eq!(stage.counters().fallback_cycles, 1);
}

#[test]
fn non_finite_inputs_never_give_a_non_finite_command() {
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for kind in ["mss", "lugre"] {
        let p = params(kind);
        let s = schedule(&p, &[("sine:0.1,0.05,1", 1, 0)]);
        let mut stage = ControllerStage::new(&p, &real_time(&p));
        let mut seq = 0;
        for &v in &bad {
            for (x1, x2, f) in [(v, 0.0, 5.0), (0.1, v, 5.0), (0.1, 0.0, v), (v, v, v)] {
                let x = state(&p, seq, x1, x2);
                let (command, trace) = published(stage.step(&cycle(&x, &s, Some(seq)), &x, Some(&friction(&p, seq, f))));
                assert_within_limits(&p, &command);
                assert_eq!(command.header, trace.header);
                seq += 1;
            }
        }
        let x = state(&p, seq, f64::NAN, 0.0);
        let (command, _) = published(stage.step(&cycle(&x, &s, Some(seq)), &x, None));
        assert!(command.flags.contains(CommandFlags::NON_FINITE), "{kind}: a NaN position is flagged");
        assert_eq!(command.u_v, 0.0, "{kind}: and neutral");
        assert!(stage.counters().non_finite >= 1);
    }
}

#[test]
fn a_new_trajectory_rebuilds_the_law_from_its_start_cycle() {
    let p = params("mss");
    let s = schedule(&p, &[("step:0.1", 1, 0), ("sine:0.15,0.05,2", 2, 50)]);
    let mut stage = ControllerStage::new(&p, &real_time(&p));
    for seq in 0..50 {
        let x = state(&p, seq, 0.1, 0.0);
        assert_eq!(published(stage.step(&cycle(&x, &s, None), &x, None)).1.trajectory_generation, 1);
    }
    let second = Trajectory::parse("sine:0.15,0.05,2").expect("spec");
    let mut fresh = controller_for(&p, &second);
    for seq in 50..60 {
        let x = state(&p, seq, 0.12, 0.01);
        let (command, trace) = published(stage.step(&cycle(&x, &s, None), &x, None));
        assert_eq!(trace.trajectory_generation, 2);
        assert_eq!(trace.x1d_m, second.sample(p.period.cycle_time_s(seq - 50)).x_m, "t = 0 at its start cycle");
        let control = fresh.step(&second.sample(p.period.cycle_time_s(seq - 50)), &x.estimate(), &FrictionEstimate::default());
        assert_eq!(command, ValveCommand::from_control(x.header, &control, CommandMode::Mss), "seq {seq}: a fresh law");
    }
}

#[test]
fn a_live_change_of_the_kind_starts_from_the_last_command_and_fades_to_the_new_law() {
    let config = Config::default();
    let p = Params::designed(&config).expect("params");
    let mss = params("mss");
    let mss_config = config.with_override("controller.kind=mss").expect("valid");
    let sched = schedule(&p, &[("sine:0.15,0.1,0.5", 1, 0)]);
    let mut stage = ControllerStage::new(&p, &real_time(&p)).following(&config);
    assert_eq!(stage.live_config(), Some(&config));
    let step = |stage: &mut ControllerStage, seq: u64, f: Option<ObserverFriction>| {
        let s = state(&p, seq, 0.15 + 1e-4 * seq as f64, 0.01);
        published(stage.step(&cycle(&s, &sched, Some(seq)), &s, f.as_ref()))
    };
    let mut last = 0.0;
    for seq in 0..10 {
        last = step(&mut stage, seq, Some(friction(&p, seq, 15.0))).0.u_v;
    }
    stage.retune(&mss_config, &mss, 10);
    assert_eq!(stage.live_config(), Some(&mss_config));
    let (command, trace) = step(&mut stage, 10, None);
    assert_eq!(command.mode().expect("mode"), CommandMode::Mss);
    assert_eq!(command.u_v, last, "the switch cycle commands the last command again");
    // The new law alone, from the same inputs: the offset fades over 0.1 s.
    let n = (0.1 / p.period.s).ceil() as u64;
    let mut alone = ControllerStage::new(&mss, &real_time(&mss));
    let alone_u: Vec<f64> = (0..=11 + n)
        .map(|seq| {
            let s = state(&p, seq, 0.15 + 1e-4 * seq as f64, 0.01);
            published(alone.step(&cycle(&s, &sched, Some(seq)), &s, None)).0.u_v
        })
        .collect();
    let new_law = |seq: u64| alone_u[seq as usize];
    let offset = last - trace.u_unsat_v.clamp(-p.controller.u_limit_v, p.controller.u_limit_v);
    let mut previous = command.u_v;
    for seq in 11..11 + n {
        let (c, _) = step(&mut stage, seq, None);
        let step_v = (c.u_v - previous).abs();
        let new_step_v = (new_law(seq) - new_law(seq - 1)).abs();
        assert!(step_v <= new_step_v + offset.abs() / n as f64 + 1e-12, "cycle {seq}: {step_v} V");
        previous = c.u_v;
    }
    let (c, _) = step(&mut stage, 11 + n, None);
    assert_eq!(c.u_v, new_law(11 + n), "the transfer is over");
}
