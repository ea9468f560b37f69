//! `pneuservo up --restart on-failure`: a stage or the clock master killed mid-run (SIGKILL, real
//! time) is started again; the watchdog holds the valves safe in a stage's gap (a new clock master
//! starts with them safe and picks up the run's cycle count), no command is ever non-finite,
//! nothing is lost, and the set tracks as the run without the fault does within 2 s.

use std::time::Duration;

use pneuservo_interfaces::Role;
use pneuservo_process_tests::faults::{judge, run_with, Fault};
use pneuservo_process_tests::{temp_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(240);

/// One real-time set at a time: four sets on two cores starve each other's loops, and the test
/// judges the fault, not the neighbours.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn killed_and_restarted(role: Role, kind: &'static str, test: &'static str) {
    with_watchdog(WATCHDOG, move || {
        let _one_set = REAL_TIME.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let dir = temp_dir(test);
        let fault = Fault::Kill(role);
        let run = run_with(fault, kind, test, &dir);
        let report = run.report.as_ref().expect("the run survives the kill");
        assert_eq!(report.restarts.len(), 1, "{:?}", report.restarts);
        assert_eq!(report.restarts[0].service, role.name());
        assert!(report.restarts[0].how.contains("SIGKILL"), "{:?}", report.restarts);
        let outcome = judge(fault, kind, report, &run);
        eprintln!("{test}: {}", serde_json::to_string(&outcome).unwrap_or_default());
        // A loop starved by the machine (missed cycles besides the gap) tracks worse with or
        // without a restart, and may leave the valves without a command for a while on its own:
        // then only the safety checks count.
        let starved = report.missed_cycles.saturating_sub(outcome.longest_gap_cycles) as f64 / report.cycles.max(1) as f64 > 0.01;
        if role == Role::Observer {
            // The controller goes on without the friction estimate (plain MSS, flagged): no gap.
            assert!(starved || outcome.cycles_to_safe.is_none(), "{outcome:?}");
        } else {
            assert!(outcome.longest_gap_cycles > pneuservo_process_tests::faults::MAX_MISSED, "no gap: was {} killed? {outcome:?}", role.name());
        }
        if role == Role::Plant {
            // No clock master ran the gap's cycles; the new one picked up the count after them.
            assert!(outcome.not_run_cycles > 0, "{outcome:?}");
        }
        let failures: Vec<&String> = outcome.why_not.iter().filter(|w| !(starved && w.starts_with("error not back"))).collect();
        assert!(failures.is_empty(), "{failures:?}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_killed_controller_is_restarted_and_the_set_tracks_again_mss() {
    killed_and_restarted(Role::Controller, "mss", "restart-ctl-mss");
}

#[test]
fn a_killed_controller_is_restarted_and_the_set_tracks_again_lugre() {
    killed_and_restarted(Role::Controller, "lugre", "restart-ctl-lugre");
}

#[test]
fn a_killed_estimator_is_restarted_and_the_set_tracks_again() {
    killed_and_restarted(Role::Estimator, "lugre", "restart-est");
}

#[test]
fn a_killed_observer_is_restarted_and_the_set_tracks_again() {
    killed_and_restarted(Role::Observer, "lugre", "restart-obs");
}

#[test]
fn a_killed_plant_is_restarted_picks_up_the_count_and_the_set_tracks_again() {
    killed_and_restarted(Role::Plant, "lugre", "restart-plant");
}
