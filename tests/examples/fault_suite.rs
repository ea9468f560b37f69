//! The fault suite: each fault injected into a real-time run of the process set
//! (8 s of a 0.2 Hz sine, `--restart on-failure`, the fault 3 s in), judged from the run's log,
//! the logger's disk filling up, and a corrupted log read back. Prints the table; `--json` prints one object with `tried`,
//! `survived`, `lost_samples` and `faults`.
//!
//!   cargo build --release --workspace --examples && target/release/examples/fault_suite [--json]

use std::path::{Path, PathBuf};
use std::time::Duration;

use pneuservo_interfaces::Role;
use pneuservo_logger::Log;
use pneuservo_process_tests::faults::{disk_full, judge, run_with, Fault, Outcome, MAX_MISSED};
use pneuservo_process_tests::temp_dir;

/// A fault the set must survive: the run completes and the log says all is well.
fn survivable(fault: Fault, kind: &str, n: usize) -> (Outcome, Option<PathBuf>) {
    let test = format!("fs{n}");
    let dir = temp_dir(&test);
    let run = run_with(fault, kind, &test, &dir);
    match &run.report {
        Ok(report) => (judge(fault, kind, report, &run), Some(report.log_path.clone())),
        Err(e) => {
            let mut o = Outcome::failed(fault.name(), kind, "tracks again within 2 s");
            o.why_not.push(format!("the run failed: {e:#}"));
            (o, disk_full::log_in(&dir))
        }
    }
}

/// A fault that ends the run (the logger's death): `up` fails naming the service and the log is
/// readable up to the fault.
fn fatal(role: Role, kind: &str, n: usize) -> Outcome {
    let test = format!("fs{n}");
    let dir = temp_dir(&test);
    let fault = Fault::Kill(role);
    let mut o = Outcome::failed(fault.name(), kind, "the run ends with an error naming the service; the log is readable");
    match run_with(fault, kind, &test, &dir).report {
        Ok(_) => o.why_not.push("the run did not fail".into()),
        Err(e) if !format!("{e:#}").contains(role.name()) => o.why_not.push(format!("the error does not name {}: {e:#}", role.name())),
        Err(_) => {}
    }
    match disk_full::log_in(&dir).map(|p| Log::read(&p)) {
        Some(Ok(log)) => {
            o.lost_samples = log.lost();
            if log.records.is_empty() {
                o.why_not.push("an empty log".into());
            }
        }
        Some(Err(e)) => o.why_not.push(format!("log unreadable: {e}")),
        None => o.why_not.push("no log".into()),
    }
    o.survived = o.why_not.is_empty();
    o
}

/// Bit flips and a truncation of a good log: read back, it either loads up to the damage or
/// fails with a message; it never panics.
fn corrupted(log: &Path, n: usize) -> Outcome {
    let mut o = Outcome::failed("corrupted log (8 bit flips; truncated to 61 %)".into(), "-", "read back up to the damage or refused with a message; no panic");
    let Ok(bytes) = std::fs::read(log) else {
        o.why_not.push(format!("cannot read {}", log.display()));
        return o;
    };
    let dir = temp_dir(&format!("fs{n}"));
    let mut flipped = bytes.clone();
    for i in 1..=8 {
        let at = bytes.len() * i / 9;
        flipped[at] ^= 0x5a;
    }
    for (name, data) in [("flipped.pnlog", flipped), ("cut.pnlog", bytes[..bytes.len() * 61 / 100].to_vec())] {
        let path = dir.join(name);
        if std::fs::write(&path, &data).is_err() {
            o.why_not.push(format!("cannot write {}", path.display()));
            continue;
        }
        let read = std::panic::catch_unwind(|| Log::read(&path).map(|l| l.records.len()));
        let export = std::panic::catch_unwind(|| pneuservo_launcher::log_export(&path, &dir.join("out.csv")).map(|r| r.rows));
        match (read, export) {
            (Ok(r), Ok(x)) => eprintln!("{name}: read {:?}, export {:?}", r.map_err(|e| e.to_string()), x.map_err(|e| format!("{e:#}"))),
            _ => o.why_not.push(format!("{name}: a panic")),
        }
    }
    o.survived = o.why_not.is_empty();
    o
}

fn main() {
    let json = std::env::args().any(|a| a == "--json");
    let pause = Duration::from_millis(50);
    let mut outcomes = Vec::new();
    let mut a_log = None;
    let mut n = 0;
    let mut next = || {
        n += 1;
        n
    };
    // Every SIGKILL with both controllers (plain MSS runs the observer too, and ignores it).
    let survivable_faults: Vec<(Fault, &str)> = vec![
        (Fault::Kill(Role::Controller), "mss"),
        (Fault::Kill(Role::Controller), "lugre"),
        (Fault::Kill(Role::Estimator), "mss"),
        (Fault::Kill(Role::Estimator), "lugre"),
        (Fault::Kill(Role::Observer), "mss"),
        (Fault::Kill(Role::Observer), "lugre"),
        (Fault::Stop(Role::Controller, pause), "lugre"),
        (Fault::Stop(Role::Estimator, pause), "lugre"),
        (Fault::Stop(Role::Observer, pause), "lugre"),
        (Fault::Stop(Role::Logger, pause), "lugre"),
        (Fault::Stop(Role::Plant, pause), "lugre"),
        (Fault::Kill(Role::Viewer), "mss"),
        (Fault::Kill(Role::Viewer), "lugre"),
        (Fault::Stop(Role::Viewer, pause), "lugre"),
        (Fault::CpuHog(Duration::from_secs(5)), "lugre"),
        (Fault::Kill(Role::Plant), "mss"),
        (Fault::Kill(Role::Plant), "lugre"),
        (Fault::ChangeDuringRestart(Role::Controller), "lugre"),
        (Fault::ChangeDuringRestart(Role::Plant), "lugre"),
        (Fault::SecondOperator, "lugre"),
        (Fault::ChangeBurst(1000), "lugre"),
    ];
    for (fault, kind) in survivable_faults {
        eprintln!("fault_suite: {} ({kind})", fault.name());
        let (o, log) = survivable(fault, kind, next());
        a_log = a_log.or(log);
        outcomes.push(o);
    }
    for kind in ["mss", "lugre"] {
        eprintln!("fault_suite: SIGKILL logger ({kind}, fatal)");
        outcomes.push(fatal(Role::Logger, kind, next()));
    }
    {
        eprintln!("fault_suite: {} (fatal)", Fault::DiskFull.name());
        let test = format!("fs{}", next());
        let dir = temp_dir(&test);
        let run = run_with(Fault::DiskFull, "lugre", &test, &dir);
        outcomes.push(disk_full::judge("lugre", &run.report, &dir));
    }
    if let Some(log) = &a_log {
        outcomes.push(corrupted(log, next()));
    }
    let survived = outcomes.iter().filter(|o| o.survived).count();
    let lost: u64 = outcomes.iter().map(|o| o.lost_samples).sum();
    if json {
        let v = serde_json::json!({ "tried": outcomes.len(), "survived": survived, "lost_samples": lost, "max_missed_cycles": MAX_MISSED, "faults": outcomes });
        println!("{v}");
    } else {
        println!("{:<34} {:<6} {:>8} {:>6} {:>5} {:>5} {:>9} {:>7}  {}", "fault", "ctl", "survived", "safe", "gap", "lost", "recovery", "missed", "notes");
        for o in &outcomes {
            let safe = o.cycles_to_safe.map_or("-".to_string(), |c| c.to_string());
            let rec = o.recovery_s.map_or("-".to_string(), |r| format!("{r:.3} s"));
            let mut notes = o.why_not.clone();
            if o.later_excursions > 0 {
                notes.push(format!("{} later short excursion(s), {} right after a stall of the loop", o.later_excursions, o.stall_excursions));
            }
            if o.not_run_cycles > 0 {
                notes.push(format!("{} cycles not run (no clock master)", o.not_run_cycles));
            }
            if let Some(c) = &o.changes {
                notes.push(format!("{} requests: {} taken, {} rate limited, {} other failures; {} changes logged", c.requests, c.taken, c.rate_limited, c.other_failures, c.logged_changes));
            }
            println!(
                "{:<34} {:<6} {:>8} {:>6} {:>5} {:>5} {:>9} {:>7}  {}",
                o.fault,
                o.controller,
                if o.survived { "yes" } else { "NO" },
                safe,
                o.longest_gap_cycles,
                o.lost_samples,
                rec,
                o.missed_cycles,
                notes.join("; ")
            );
        }
        println!(
            "{survived} of {} faults survived, {lost} samples lost; safe = cycles from the last command to the safe state (allowed {})",
            outcomes.len(),
            MAX_MISSED + 1
        );
    }
    if survived < outcomes.len() {
        std::process::exit(1);
    }
}
