//! The loops in one process, without their binaries: `run_stage` and `run_clock_master` on real
//! iceoryx2 services in a domain of their own per test, each in a thread, stopped by its token
//! and watched by a timeout.
//!
//! A service's loop blocked in a wait is woken by the signal that sets its token; a thread that
//! sets the token here wakes it with the event it waits on instead ([`stop_and_join`]).

use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_interfaces::ports::{self, Listener, Notifier, Ports, Publisher, Subscriber};
use pneuservo_interfaces::samples::{CycleFlags, Watchdog};
use pneuservo_interfaces::topics::{CONTROLLER_COMMAND, IO_STATUS, LOGGER_BUFFER, MEASUREMENT, OPERATOR_TRAJECTORY};
use pneuservo_interfaces::{CycleHeader, IoStatus, Measurement, OperatorTrajectory, Role, Topic, ValveCommand};
use pneuservo_plant::{ClockOptions, ClockReport, SimBackend};
use pneuservo_process_tests::domain;
use pneuservo_runtime::clock::run_clock_master;
use pneuservo_runtime::stage::{run_stage, Cycle, Never, Skip, Stage, StageStats, StepOutput};
use pneuservo_runtime::stop::Stop;

/// Longest any loop of these tests may take to do its part.
const WATCHDOG: Duration = Duration::from_secs(60);
const MAX_MISSED: u32 = 5;
/// The fixed stage's command, V.
const COMMAND_V: f64 = 0.4;

/// The watchdog state a status sample reports.
fn watchdog(s: &IoStatus) -> Watchdog {
    Watchdog::try_from(s.watchdog).expect("a known watchdog state")
}

/// The simplest stage that closes the loop: measurement k -> a fixed command of cycle k, until
/// cycle `silent_from`, from which on it skips every cycle (a controller that stopped answering).
struct FixedCommand {
    u_v: f64,
    silent_from: u64,
}

impl Stage for FixedCommand {
    type Input = Measurement;
    type Output = ValveCommand;
    type Trace = Never;
    type Side = Never;
    const ROLE: Role = Role::Controller;
    const INPUT: Topic<Measurement> = MEASUREMENT;
    const OUTPUT: Topic<ValveCommand> = CONTROLLER_COMMAND;

    fn step(&mut self, cycle: &Cycle<'_>, _: &Measurement, _: Option<&Never>) -> StepOutput<ValveCommand, Never> {
        if cycle.header.seq >= self.silent_from {
            return StepOutput::Skip(Skip::Stale);
        }
        let command = ValveCommand { header: cycle.header, u_v: self.u_v, ..ValveCommand::default() };
        StepOutput::Publish { output: command, trace: None }
    }

    fn reset(&mut self) {}
}

fn params(toml: &str) -> Params {
    Params::new(&Config::from_toml_str(toml).expect("config")).expect("params")
}

/// Sets `stop`, then wakes the waits a loop may be blocked in (its input, the trajectory) until
/// the thread ends, at most [`WATCHDOG`].
fn stop_and_join<T>(stop: &Stop, domain: &str, thread: JoinHandle<T>) -> T {
    stop.request();
    let ports = Ports::new(domain, "stopper", None).expect("ports");
    let wakes = [ports.wake_notifier(&MEASUREMENT).expect("wake"), ports.wake_notifier(&OPERATOR_TRAJECTORY).expect("wake")];
    let started = Instant::now();
    while !thread.is_finished() {
        assert!(started.elapsed() < WATCHDOG, "the loop did not stop within {WATCHDOG:?} of its token");
        wakes.iter().for_each(ports::wake);
        std::thread::sleep(Duration::from_millis(10));
    }
    thread.join().expect("the loop panicked")
}

/// Drains `statuses` into `seen` until one says FINISHED, at most [`WATCHDOG`].
fn statuses_until_finished(statuses: &Subscriber<IoStatus>, seen: &mut Vec<IoStatus>) {
    let started = Instant::now();
    loop {
        while let Some(s) = statuses.receive().expect("receive status") {
            seen.push(*s.payload());
        }
        if seen.last().is_some_and(|s| s.flags.contains(CycleFlags::FINISHED)) {
            return;
        }
        assert!(started.elapsed() < WATCHDOG, "the clock master did not finish within {WATCHDOG:?} ({} statuses)", seen.len());
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Waits until `roles` announced themselves on `lifecycle` (opened before they started, so that
/// no announcement is missed), then starts the run with a trajectory.
fn start_run(observer: &Observer, roles: &[Role], period_ns: u64) {
    let Observer { lifecycle, trajectory, trajectory_wake, .. } = observer;
    let mut ready = Vec::new();
    let mut events = Vec::new();
    let started = Instant::now();
    while !roles.iter().all(|r| ready.contains(r)) {
        assert!(started.elapsed() < WATCHDOG, "only {ready:?} of {roles:?} came up");
        ports::wait_events(lifecycle, Duration::from_millis(20), &mut events).expect("lifecycle events");
        ready.extend(events.iter().filter_map(|id| Role::from_id(*id)));
    }
    trajectory.send_copy(OperatorTrajectory::new("step:0.05", 1, 0, period_ns).expect("spec")).expect("publish trajectory");
    ports::wake(trajectory_wake);
}

fn spawn_stage(domain: &str, params: &Params, stop: &Stop, silent_from: u64) -> JoinHandle<StageStats> {
    let (domain, params, stop) = (domain.to_string(), params.clone(), stop.clone());
    std::thread::spawn(move || {
        let mut stage = FixedCommand { u_v: COMMAND_V, silent_from };
        run_stage(&mut stage, &params, &domain, None, &stop).expect("run_stage")
    })
}

/// The test's own ports, opened before any loop starts (as the launcher opens its own before
/// it spawns the set): the lifecycle listener, so that no announcement is missed, and the
/// trajectory's publisher.
struct Observer {
    ports: Ports,
    lifecycle: Listener,
    trajectory: Publisher<OperatorTrajectory>,
    trajectory_wake: Notifier,
}

fn observer(domain: &str) -> Observer {
    let ports = Ports::new(domain, "test", None).expect("ports");
    let lifecycle = ports.lifecycle_listener().expect("lifecycle");
    let trajectory = ports.publisher(&OPERATOR_TRAJECTORY).expect("trajectory publisher");
    let trajectory_wake = ports.wake_notifier(&OPERATOR_TRAJECTORY).expect("trajectory wake");
    Observer { ports, lifecycle, trajectory, trajectory_wake }
}

/// The plant simulator's clock master, in a thread.
fn spawn_clock(domain: &str, params: &Params, stop: &Stop, opts: ClockOptions) -> JoinHandle<ClockReport> {
    let (domain, params, stop) = (domain.to_string(), params.clone(), stop.clone());
    std::thread::spawn(move || {
        let ports = Ports::new(&domain, Role::Plant.name(), None).expect("ports");
        run_clock_master(&mut SimBackend::new(&params), &params, &opts, &ports, Role::Plant, &stop).expect("clock master")
    })
}

#[test]
fn run_stage_answers_each_measurement_counts_gaps_and_restarts_and_stops_on_its_token() {
    let domain = domain("inproc-stage");
    let params = params("");
    let stop = Stop::new();
    let observer = observer(&domain);
    let ports = &observer.ports;
    let stage = spawn_stage(&domain, &params, &stop, u64::MAX);
    let measurements = ports.publisher(&MEASUREMENT).expect("measurement publisher");
    let wake = ports.wake_notifier(&MEASUREMENT).expect("wake");
    let commands = ports.subscriber(&CONTROLLER_COMMAND, 16).expect("command subscriber");
    start_run(&observer, &[Role::Controller], params.period.ns);
    // 0 to 4, a gap of 3 (5, 6, 7 lost), 8 and 9, then a new run from 0.
    let seqs = [0, 1, 2, 3, 4, 8, 9, 0, 1];
    for seq in seqs {
        let m = Measurement { header: CycleHeader::new(seq, params.period.ns), ..Measurement::default() };
        measurements.send_copy(m).expect("publish measurement");
        ports::wake(&wake);
        let started = Instant::now();
        let command = loop {
            if let Some(c) = commands.receive().expect("receive command") {
                break *c.payload();
            }
            assert!(started.elapsed() < WATCHDOG, "no command for measurement {seq}");
            std::thread::sleep(Duration::from_micros(200));
        };
        assert_eq!((command.header.seq, command.u_v), (seq, COMMAND_V));
    }
    let stats = stop_and_join(&stop, &domain, stage);
    assert_eq!((stats.received, stats.published, stats.gaps, stats.resets, stats.last_seq), (9, 9, 3, 1, Some(1)));
}

#[test]
fn the_clock_master_in_lockstep_runs_every_cycle_with_its_command() {
    let domain = domain("inproc-lockstep");
    let params = params("");
    let stop = Stop::new();
    let observer = observer(&domain);
    let ports = &observer.ports;
    let stage = spawn_stage(&domain, &params, &stop, u64::MAX);
    let cycles = 300;
    let clock = spawn_clock(&domain, &params, &stop, ClockOptions { lockstep: true, cycles: Some(cycles), first_seq: 0, first_seq_due_ns: None, config: None });
    let statuses = ports.subscriber(&IO_STATUS, LOGGER_BUFFER).expect("status subscriber");
    start_run(&observer, &[Role::Controller, Role::Plant], params.period.ns);
    let mut seen = Vec::new();
    statuses_until_finished(&statuses, &mut seen);
    let report = stop_and_join(&stop, &domain, clock);
    let stage = stop_and_join(&stop, &domain, stage);
    assert_eq!((report.cycles, report.missed_cycles, report.late_commands, report.safe_state_cycles), (cycles, 0, 0, 0));
    assert_eq!(seen.len() as u64, cycles);
    assert!(seen.iter().enumerate().all(|(k, s)| s.header.seq == k as u64 && watchdog(s) == Watchdog::Ok && s.flags.contains(CycleFlags::LOCKSTEP)));
    assert_eq!((stage.published, stage.gaps), (cycles, 0));
}

#[test]
fn in_real_time_the_clock_master_holds_then_goes_safe_when_the_commands_stop() {
    let domain = domain("inproc-watchdog");
    let params = params(&format!("[safety]\nmax_missed_cycles = {MAX_MISSED}\nsafe_state = \"venting\"\n"));
    let stop = Stop::new();
    let silent_from = 400;
    let cycles = 600;
    let observer = observer(&domain);
    let ports = &observer.ports;
    let stage = spawn_stage(&domain, &params, &stop, silent_from);
    let clock = spawn_clock(&domain, &params, &stop, ClockOptions { lockstep: false, cycles: Some(cycles), first_seq: 0, first_seq_due_ns: None, config: None });
    let statuses = ports.subscriber(&IO_STATUS, LOGGER_BUFFER).expect("status subscriber");
    let measurements = ports.subscriber(&MEASUREMENT, LOGGER_BUFFER).expect("measurement subscriber");
    start_run(&observer, &[Role::Controller, Role::Plant], params.period.ns);
    let mut seen = Vec::new();
    statuses_until_finished(&statuses, &mut seen);
    let mut bits = Vec::new();
    while let Some(m) = measurements.receive().expect("receive measurement") {
        bits.push((m.header.seq, m.status));
    }
    let report = stop_and_join(&stop, &domain, clock);
    stop_and_join(&stop, &domain, stage);

    assert_eq!(report.cycles, cycles);
    assert_eq!(seen.len() as u64, cycles, "one status per cycle");
    // A loaded machine may miss a cycle before the silence; from it on every cycle misses.
    let silent = |s: &&IoStatus| s.header.seq >= silent_from;
    for s in seen.iter().filter(silent) {
        let run = s.header.seq - silent_from + 1;
        assert!(u64::from(s.consecutive_missed) >= run, "cycle {}: {} consecutive misses", s.header.seq, s.consecutive_missed);
        let expected = if s.consecutive_missed >= MAX_MISSED { Watchdog::SafeState } else { Watchdog::Holding };
        assert_eq!(watchdog(s), expected, "cycle {}", s.header.seq);
    }
    // The first miss after a command holds it rather than going safe.
    if watchdog(&seen[silent_from as usize - 1]) == Watchdog::Ok {
        assert_eq!(watchdog(&seen[silent_from as usize]), Watchdog::Holding);
    }
    let tripped = silent_from + u64::from(MAX_MISSED) - 1;
    assert!(seen.iter().filter(|s| s.header.seq >= tripped).all(|s| watchdog(s) == Watchdog::SafeState));
    assert!(report.missed_cycles >= cycles - silent_from && report.safe_state_cycles >= cycles - tripped);
    // Most cycles before the silence had their command (a test of the loop, not of the machine's load).
    assert!(seen.iter().take(silent_from as usize).filter(|s| watchdog(s) == Watchdog::Ok).count() > silent_from as usize / 10);
    // The measurements say so too: the miss of cycle k in measurement k + 1, the safe state once in it.
    for (seq, status) in bits.into_iter().filter(|(seq, _)| *seq > tripped) {
        assert!(status.contains(CycleFlags::COMMAND_MISSED), "measurement {seq}");
        assert!(status.contains(CycleFlags::SAFE_STATE), "measurement {seq}");
    }
}

#[test]
fn a_clock_master_without_an_end_stops_on_its_token_mid_run() {
    let domain = domain("inproc-stop");
    let params = params("");
    let stop = Stop::new();
    let observer = observer(&domain);
    let ports = &observer.ports;
    let stage = spawn_stage(&domain, &params, &stop, u64::MAX);
    let clock = spawn_clock(&domain, &params, &stop, ClockOptions::default());
    let statuses = ports.subscriber(&IO_STATUS, LOGGER_BUFFER).expect("status subscriber");
    start_run(&observer, &[Role::Controller, Role::Plant], params.period.ns);
    let started = Instant::now();
    let mut last = None;
    while !last.is_some_and(|seq| seq >= 100) {
        assert!(started.elapsed() < WATCHDOG, "the clock master did not cycle");
        while let Some(s) = statuses.receive().expect("receive status") {
            last = Some(s.header.seq);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let report = stop_and_join(&stop, &domain, clock);
    stop_and_join(&stop, &domain, stage);
    assert!(report.cycles > 100, "{} cycles", report.cycles);
}
