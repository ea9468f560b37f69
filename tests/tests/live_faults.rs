//! The fault suite's live-change rows as process tests (real time, the real `pneuservo set`): a
//! change while the controller or the clock master is being restarted reaches the new one; two
//! operators at once are served one after the other; of a burst of 1000 requests at once each is
//! taken or refused as rate limited, none lost silently, and the set runs the newest change.

use std::time::Duration;

use pneuservo_interfaces::Role;
use pneuservo_process_tests::faults::live_changes::ChangeCounts;
use pneuservo_process_tests::faults::{judge, run_with, Fault};
use pneuservo_process_tests::{temp_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(300);

/// One real-time set at a time: sets side by side on two cores starve each other's loops.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn live_change_fault(fault: Fault, test: &'static str) -> ChangeCounts {
    with_watchdog(WATCHDOG, move || {
        let _one_set = REAL_TIME.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let dir = temp_dir(test);
        let run = run_with(fault, "lugre", test, &dir);
        let report = run.report.as_ref().expect("the run survives live changes");
        let outcome = judge(fault, "lugre", report, &run);
        let mut shown = outcome.clone();
        shown.why_not.truncate(20);
        eprintln!("{test}: {}", serde_json::to_string(&shown).unwrap_or_default());
        let changes = outcome.changes.clone().expect("a live-change row counts its requests");
        assert_eq!(changes.requests, run.requests.len());
        // A loop starved by the machine tracks worse with or without the changes: then only the
        // safety and accounting checks count.
        let starved = report.missed_cycles.saturating_sub(outcome.longest_gap_cycles) as f64 / report.cycles.max(1) as f64 > 0.01;
        let failures: Vec<&String> = outcome.why_not.iter().filter(|w| !(starved && w.starts_with("error not back"))).collect();
        assert!(failures.is_empty(), "{failures:?}");
        assert_eq!(outcome.lost_samples, 0);
        let _ = std::fs::remove_dir_all(&dir);
        changes
    })
}

#[test]
fn a_change_while_the_controller_restarts_reaches_the_restarted_controller() {
    let changes = live_change_fault(Fault::ChangeDuringRestart(Role::Controller), "live-restart");
    assert_eq!((changes.taken, changes.logged_changes), (1, 1), "{changes:?}");
}

#[test]
fn a_change_while_the_clock_master_restarts_reaches_the_new_clock_master() {
    let changes = live_change_fault(Fault::ChangeDuringRestart(Role::Plant), "live-restart-plant");
    assert_eq!((changes.taken, changes.logged_changes), (1, 1), "{changes:?}");
}

#[test]
fn two_operators_at_once_are_served_one_after_the_other() {
    let changes = live_change_fault(Fault::SecondOperator, "live-two-operators");
    assert_eq!((changes.taken, changes.logged_changes), (2, 2), "both operators' changes are taken, in turn: {changes:?}");
}

#[test]
fn a_burst_of_1000_changes_is_rate_limited_and_none_is_lost_silently() {
    let changes = live_change_fault(Fault::ChangeBurst(1000), "live-burst");
    assert_eq!(changes.taken + changes.rate_limited + changes.other_failures, 1000, "{changes:?}");
    assert!(changes.rate_limited > 0, "a burst is more than the set takes: {changes:?}");
}
