//! The watchdog without IPC: each test drives [`ClockCycle`] cycle by cycle and records what it
//! wrote to the valves.

use pneuservo_core::config::SafeState;
use pneuservo_core::model::gas::VALVE_NEUTRAL_V;
use pneuservo_interfaces::samples::{CycleFlags, Watchdog};
use pneuservo_interfaces::{CycleHeader, ValveCommand};

use super::*;

const MAX_MISSED: u32 = 3;

fn config() -> CycleConfig {
    CycleConfig { safe_state: SafeState::Closed, max_missed_cycles: MAX_MISSED, simulated: false, lockstep: false, cycles: None, first_seq: 0 }
}

fn command(seq: u64, u_v: f64) -> ValveCommand {
    ValveCommand { header: CycleHeader::new(seq, 1_000_000), u_v, ..ValveCommand::default() }
}

/// Runs the cycle in force as the loop does: offers `received` in order, then steps with the
/// first one taken. Returns the outcome and every write.
fn run(cycle: &mut ClockCycle, fault: Option<BackendFault>, received: &[ValveCommand], fault_after_write: Option<BackendFault>) -> (CycleOutcome, Vec<(f64, f64)>) {
    let mut taken = None;
    for c in received {
        if cycle.take(c, taken.is_some()) {
            taken = Some(*c);
        }
    }
    let mut writes = Vec::new();
    let outcome = cycle.step(fault, taken.as_ref(), |u1, u2| {
        writes.push((u1, u2));
        fault_after_write
    });
    (outcome, writes)
}

/// A cycle whose own command arrives in time.
fn on_time(cycle: &mut ClockCycle, u_v: f64) -> (CycleOutcome, Vec<(f64, f64)>) {
    let seq = cycle.seq();
    run(cycle, None, &[command(seq, u_v)], None)
}

fn missed(cycle: &mut ClockCycle) -> (CycleOutcome, Vec<(f64, f64)>) {
    run(cycle, None, &[], None)
}

const CLOSED: (f64, f64) = (VALVE_NEUTRAL_V, VALVE_NEUTRAL_V);

#[test]
fn a_command_in_time_reaches_the_valves_and_the_cycle_moves_on() {
    let mut cycle = ClockCycle::new(config());
    let (out, writes) = on_time(&mut cycle, 0.5);
    assert_eq!(writes, vec![(3.0, 2.0)]);
    assert_eq!((out.seq, out.valves, out.watchdog, out.entered_safe_state), (0, (3.0, 2.0), Watchdog::Ok, None));
    assert_eq!(cycle.seq(), 1);
    assert_eq!(out.counters, ClockCounters { cycles: 1, ..ClockCounters::default() });
}

#[test]
fn a_missed_cycle_holds_the_last_command_and_flags_the_next_measurement() {
    let mut cycle = ClockCycle::new(config());
    on_time(&mut cycle, 0.5);
    assert!(!cycle.measurement_bits(None).contains(CycleFlags::COMMAND_MISSED));
    let (out, writes) = missed(&mut cycle);
    assert_eq!(writes, vec![(3.0, 2.0)]);
    assert_eq!((out.watchdog, out.counters.missed_cycles, out.counters.consecutive_missed), (Watchdog::Holding, 1, 1));
    assert!(cycle.measurement_bits(None).contains(CycleFlags::COMMAND_MISSED));
    assert!(!cycle.measurement_bits(None).contains(CycleFlags::SAFE_STATE));
}

#[test]
fn before_the_first_command_a_missed_cycle_holds_the_configured_safe_state() {
    let mut cycle = ClockCycle::new(CycleConfig { safe_state: SafeState::Venting, ..config() });
    let (out, writes) = missed(&mut cycle);
    assert_eq!(writes, vec![(0.0, 0.0)]);
    // Held, not tripped: one miss is not the watchdog's limit.
    assert_eq!(out.watchdog, Watchdog::Holding);
    let mut closed = ClockCycle::new(config());
    assert_eq!(missed(&mut closed).1, vec![CLOSED]);
}

#[test]
fn consecutive_misses_are_counted_and_trip_the_safe_state_at_the_limit() {
    let mut cycle = ClockCycle::new(config());
    on_time(&mut cycle, 0.5);
    for n in 1..MAX_MISSED {
        let (out, writes) = missed(&mut cycle);
        assert_eq!((out.watchdog, out.counters.consecutive_missed, writes[0]), (Watchdog::Holding, n, (3.0, 2.0)));
    }
    let (out, writes) = missed(&mut cycle);
    assert_eq!(writes, vec![CLOSED]);
    assert_eq!(out.watchdog, Watchdog::SafeState);
    assert_eq!(out.entered_safe_state, Some(SafeCause::Missed { consecutive: MAX_MISSED }));
    assert_eq!((out.counters.missed_cycles, out.counters.safe_state_cycles), (u64::from(MAX_MISSED), 1));
    // It stays safe, and says it went there only once.
    let (out, writes) = missed(&mut cycle);
    assert_eq!((out.watchdog, out.entered_safe_state, writes[0]), (Watchdog::SafeState, None, CLOSED));
    assert_eq!(out.counters.consecutive_missed, MAX_MISSED + 1);
    assert!(cycle.measurement_bits(None).contains(CycleFlags::SAFE_STATE));
}

#[test]
fn a_command_between_misses_restarts_the_count() {
    let mut cycle = ClockCycle::new(config());
    for _ in 0..3 {
        for _ in 1..MAX_MISSED {
            assert_eq!(missed(&mut cycle).0.watchdog, Watchdog::Holding);
        }
        assert_eq!(on_time(&mut cycle, 0.5).0.counters.consecutive_missed, 0);
    }
    assert_eq!(cycle.counters().safe_state_cycles, 0);
    assert_eq!(cycle.counters().missed_cycles, 3 * u64::from(MAX_MISSED - 1));
}

#[test]
fn the_first_command_after_the_safe_state_leaves_it_at_once() {
    let mut cycle = ClockCycle::new(config());
    for _ in 0..MAX_MISSED + 2 {
        missed(&mut cycle);
    }
    let (out, writes) = on_time(&mut cycle, 0.25);
    assert!(out.left_safe_state);
    assert_eq!((out.watchdog, writes, out.counters.consecutive_missed), (Watchdog::Ok, vec![(2.75, 2.25)], 0));
    assert!(!cycle.measurement_bits(None).intersects(CycleFlags::SAFE_STATE | CycleFlags::COMMAND_MISSED));
    // The next miss holds the new command, it does not go back to safe at once.
    assert_eq!(missed(&mut cycle).1, vec![(2.75, 2.25)]);
}

#[test]
fn a_stale_an_early_a_second_or_a_non_finite_command_is_late_and_never_reaches_a_valve() {
    let mut cycle = ClockCycle::new(config());
    on_time(&mut cycle, 0.5);
    on_time(&mut cycle, 0.5);
    let k = cycle.seq();
    let received = [command(k - 1, 1.5), command(k + 1, 1.5), command(k, f64::NAN), command(k, f64::NEG_INFINITY)];
    let (out, writes) = run(&mut cycle, None, &received, None);
    assert_eq!((out.watchdog, writes), (Watchdog::Holding, vec![(3.0, 2.0)]));
    assert_eq!(out.counters.late_commands, 4);
    let k = cycle.seq();
    let (out, writes) = run(&mut cycle, None, &[command(k, 0.125), command(k, 1.5)], None);
    assert_eq!((out.watchdog, writes), (Watchdog::Ok, vec![(2.625, 2.375)]));
    assert_eq!(out.counters.late_commands, 5);
}

#[test]
fn a_hold_safe_fault_keeps_the_valves_safe_whatever_the_commands_and_the_run_goes_on() {
    let mut cycle = ClockCycle::new(config());
    on_time(&mut cycle, 0.5);
    assert!(cycle.measurement_bits(Some(BackendFault::HoldSafe)).contains(CycleFlags::SAFE_STATE));
    let k = cycle.seq();
    let (out, writes) = run(&mut cycle, Some(BackendFault::HoldSafe), &[command(k, 0.5)], None);
    assert_eq!((out.watchdog, out.entered_safe_state, out.ends_run), (Watchdog::SafeState, Some(SafeCause::BoardFault), false));
    assert_eq!(writes, vec![CLOSED]);
    let (out, writes) = run(&mut cycle, Some(BackendFault::HoldSafe), &[command(k + 1, 0.5)], None);
    assert_eq!((out.entered_safe_state, writes), (None, vec![CLOSED]));
    assert_eq!((out.counters.safe_state_cycles, out.counters.missed_cycles), (2, 0));
}

#[test]
fn a_fatal_fault_goes_safe_and_ends_the_run() {
    let mut cycle = ClockCycle::new(config());
    on_time(&mut cycle, 0.5);
    let (out, writes) = run(&mut cycle, Some(BackendFault::Fatal), &[], None);
    assert_eq!((out.watchdog, out.ends_run, writes), (Watchdog::SafeState, true, vec![CLOSED]));
    // Not a missed command: the loop did not wait for one.
    assert_eq!(out.counters.missed_cycles, 0);
}

#[test]
fn a_fault_during_the_write_rewrites_the_safe_state_and_the_cycle_says_so() {
    let mut cycle = ClockCycle::new(config());
    let k = cycle.seq();
    let (out, writes) = run(&mut cycle, None, &[command(k, 0.5)], Some(BackendFault::Fatal));
    assert_eq!(writes, vec![(3.0, 2.0), CLOSED]);
    assert_eq!((out.valves, out.watchdog, out.entered_safe_state, out.ends_run), (CLOSED, Watchdog::SafeState, Some(SafeCause::BoardFault), true));
    assert_eq!(out.counters.safe_state_cycles, 1);
}

#[test]
fn a_cycle_that_trips_on_misses_and_then_fails_its_write_counts_as_one_safe_cycle() {
    let mut cycle = ClockCycle::new(CycleConfig { max_missed_cycles: 1, ..config() });
    let (out, writes) = run(&mut cycle, None, &[], Some(BackendFault::HoldSafe));
    assert_eq!(writes, vec![CLOSED, CLOSED]);
    assert_eq!(out.entered_safe_state, Some(SafeCause::Missed { consecutive: 1 }));
    assert_eq!(out.counters.safe_state_cycles, 1);
}

#[test]
fn lockstep_waits_for_the_command_however_late_real_time_until_the_cycle_ends() {
    let lockstep = CycleConfig { lockstep: true, simulated: true, ..config() };
    assert_eq!(lockstep.command_wait(u64::MAX, 0), Some(POLL_SHUTDOWN));
    let real_time = config();
    assert_eq!(real_time.command_wait(1_000, 1_000), None);
    assert_eq!(real_time.command_wait(400_000, 1_000_000), Some(std::time::Duration::from_micros(600)));
    assert_eq!(real_time.command_wait(0, u64::MAX), Some(POLL_SHUTDOWN));
    let mut cycle = ClockCycle::new(lockstep);
    let bits = cycle.measurement_bits(None);
    assert_eq!(bits, CycleFlags::SIMULATED | CycleFlags::LOCKSTEP);
    let (out, _) = on_time(&mut cycle, 0.5);
    assert_eq!(out.flags, CycleFlags::SIMULATED | CycleFlags::LOCKSTEP);
}

#[test]
fn the_last_cycle_asked_for_is_flagged_finished_and_ends_the_count() {
    let mut cycle = ClockCycle::new(CycleConfig { cycles: Some(2), ..config() });
    assert!(!cycle.done());
    assert!(!on_time(&mut cycle, 0.5).0.flags.contains(CycleFlags::FINISHED));
    assert!(on_time(&mut cycle, 0.5).0.flags.contains(CycleFlags::FINISHED));
    assert!(cycle.done());
}

#[test]
fn the_status_sample_carries_the_counters_and_the_loop_timing() {
    let mut cycle = ClockCycle::new(config());
    missed(&mut cycle);
    let (out, _) = on_time(&mut cycle, 0.5);
    let timing = CycleTiming { command_latency_ns: 40_000, wake_late_ns: 7_000, latency_p50_ns: 1, latency_p99_ns: 2, latency_max_ns: 3 };
    let status = out.io_status(CycleHeader::new(out.seq, 1_000_000), timing);
    assert_eq!((status.header.seq, status.missed_cycles, status.consecutive_missed, status.watchdog), (1, 1, 0, Watchdog::Ok.into()));
    assert_eq!((status.command_latency_ns, status.wake_late_ns, status.latency_max_ns), (40_000, 7_000, 3));
}

#[test]
fn a_live_change_of_the_safety_limits_acts_from_the_next_cycle() {
    let mut cycle = ClockCycle::new(config());
    on_time(&mut cycle, 0.5);
    cycle.set_safety(SafeState::Venting, 1);
    assert_eq!((cycle.config().max_missed_cycles, cycle.safe_voltages()), (1, (0.0, 0.0)));
    let (out, writes) = missed(&mut cycle);
    assert_eq!((out.watchdog, out.entered_safe_state, writes), (Watchdog::SafeState, Some(SafeCause::Missed { consecutive: 1 }), vec![(0.0, 0.0)]), "one miss is the new limit, venting the new safe state");
}

#[test]
fn a_clock_master_started_again_mid_run_picks_up_the_count_and_flags_its_first_cycle() {
    let mut cycle = ClockCycle::new(CycleConfig { cycles: Some(1002), first_seq: 1000, ..config() });
    assert_eq!(cycle.seq(), 1000);
    assert!(cycle.measurement_bits(None).contains(CycleFlags::RESUMED));
    // A command of the old master's last cycle is stale here: it never reaches a valve.
    let (out, writes) = run(&mut cycle, None, &[command(999, 0.9)], None);
    assert_eq!((out.seq, out.watchdog, writes), (1000, Watchdog::Holding, vec![CLOSED]), "before its first command it holds the safe state");
    assert!(out.flags.contains(CycleFlags::RESUMED));
    assert_eq!((out.counters.cycles, out.counters.late_commands), (1, 1), "the counters are this master's own");
    let (out, _) = on_time(&mut cycle, 0.5);
    assert_eq!((out.seq, out.watchdog), (1001, Watchdog::Ok));
    assert!(!out.flags.contains(CycleFlags::RESUMED) && !cycle.measurement_bits(None).contains(CycleFlags::RESUMED), "only the first cycle is flagged");
    assert!(out.flags.contains(CycleFlags::FINISHED) && cycle.done(), "it stops at the run's count, not after as many cycles again");
}

#[test]
fn a_run_from_cycle_zero_is_never_flagged_resumed() {
    let mut cycle = ClockCycle::new(config());
    assert!(!cycle.measurement_bits(None).contains(CycleFlags::RESUMED));
    assert!(!on_time(&mut cycle, 0.5).0.flags.contains(CycleFlags::RESUMED));
}
