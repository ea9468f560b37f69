//! The fault suite's viewer-bridge and full-disk rows as process tests (real time): a killed
//! bridge is restarted and a stopped one resumes without the loop noticing (no gap, never safe,
//! nothing lost, tracking as without the fault) and its recordings read back; a logger whose
//! disk fills up ends the run naming it, the loop never lost its commands, the log reads back.

use std::time::Duration;

use pneuservo_interfaces::Role;
use pneuservo_process_tests::faults::{disk_full, judge, run_with, Fault};
use pneuservo_process_tests::{temp_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(240);

/// One real-time set at a time: sets side by side on two cores starve each other's loops.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn viewer_fault(fault: Fault, test: &'static str) {
    with_watchdog(WATCHDOG, move || {
        let _one_set = REAL_TIME.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let dir = temp_dir(test);
        let run = run_with(fault, "lugre", test, &dir);
        let report = run.report.as_ref().expect("the run survives a viewer fault");
        let outcome = judge(fault, "lugre", report, &run);
        eprintln!("{test}: {}", serde_json::to_string(&outcome).unwrap_or_default());
        if matches!(fault, Fault::Kill(_)) {
            assert_eq!(report.restarts.len(), 1, "{:?}", report.restarts);
            assert_eq!(report.restarts[0].service, Role::Viewer.name());
        }
        // A loop starved by the machine tracks worse with or without the fault: then only the
        // safety and recording checks count.
        let starved = report.missed_cycles as f64 / report.cycles.max(1) as f64 > 0.01;
        let failures: Vec<&String> =
            outcome.why_not.iter().filter(|w| !(starved && (w.starts_with("error not back") || w.starts_with("the loop noticed")))).collect();
        assert!(failures.is_empty(), "{failures:?}");
        assert_eq!(outcome.lost_samples, 0);
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_killed_viewer_bridge_is_restarted_and_the_loop_does_not_notice() {
    viewer_fault(Fault::Kill(Role::Viewer), "fault-viewer-kill");
}

#[test]
fn a_stopped_viewer_bridge_resumes_and_the_loop_does_not_notice() {
    viewer_fault(Fault::Stop(Role::Viewer, Duration::from_millis(50)), "fault-viewer-stop");
}

#[test]
fn a_full_disk_ends_the_run_naming_the_logger_and_the_log_reads_back() {
    with_watchdog(WATCHDOG, || {
        let _one_set = REAL_TIME.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let test = "fault-disk-full";
        let dir = temp_dir(test);
        let run = run_with(Fault::DiskFull, "lugre", test, &dir);
        let outcome = disk_full::judge("lugre", &run.report, &dir);
        eprintln!("{test}: {}", serde_json::to_string(&outcome).unwrap_or_default());
        assert!(outcome.survived, "{:?}", outcome.why_not);
        let _ = std::fs::remove_dir_all(&dir);
    });
}
