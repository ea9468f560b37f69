//! Faults injected into a running set and what the log says about them: how many cycles the
//! valves took to go safe, whether a command was ever non-finite, samples lost, and how long the
//! set took to track again. Shared by `tests/tests/restart.rs`, `tests/tests/faults.rs` and
//! `examples/fault_suite.rs`.

pub mod disk_full;
pub mod live_changes;
pub mod recovery;
pub mod viewer;

use std::collections::HashMap;
use std::path::Path;
use std::time::{Duration, Instant};

use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::ports::Ports;
use pneuservo_interfaces::topics::IO_STATUS;
use pneuservo_interfaces::samples::NO_LATENCY;
use pneuservo_interfaces::Role;
use pneuservo_launcher::{RestartPolicy, UpOptions, UpReport};
use pneuservo_logger::{Log, Record};
use serde::Serialize;

use crate::{bin_dir, domain, pid_of};

/// The run every fault is injected into: 8 s of a 0.2 Hz sine, real time, the fault at 3 s.
pub const TRAJECTORY: &str = "sine:0.15,0.05,0.2";
pub const DURATION_S: f64 = 8.0;
pub const FAULT_AT: Duration = Duration::from_secs(3);
pub const MAX_MISSED: u64 = 10;

/// What is done to the running set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// SIGKILL the service.
    Kill(Role),
    /// SIGSTOP the service, then SIGCONT after this long.
    Stop(Role, Duration),
    /// Two busy threads (both cores of this machine) for this long.
    CpuHog(Duration),
    /// The logger's file may grow only [`disk_full::ROOM`] more bytes (RLIMIT_FSIZE, set with
    /// prlimit(2): no root needed): its next writes fail as on a full disk.
    DiskFull,
    /// SIGKILL the service (the controller or the clock master), and 20 ms later `pneuservo set
    /// controller.kind=mss`: the change arrives while the service is being started again.
    ChangeDuringRestart(Role),
    /// Two operators' `pneuservo set` started at once (`controller.kind=mss`, `observer.tau_z_per_s=20`).
    SecondOperator,
    /// This many `pneuservo set` started at once (the controller kind, alternately).
    ChangeBurst(usize),
}

impl Fault {
    /// How long the run lasts: a burst gets the time for every request to be answered while
    /// the set still runs (a thousand processes take seconds to start on 2 cores, and each may
    /// wait [`pneuservo_launcher::CHANGE_WAIT`] for its turn), and the newest change's commands.
    pub fn duration_s(&self) -> f64 {
        match self {
            Fault::ChangeBurst(_) => DURATION_S + 10.0,
            _ => DURATION_S,
        }
    }

    /// A row of `pneuservo set` requests, judged by [`live_changes::judge`].
    pub fn changes_live(&self) -> bool {
        matches!(self, Fault::ChangeDuringRestart(_) | Fault::SecondOperator | Fault::ChangeBurst(_))
    }

    pub fn name(&self) -> String {
        match self {
            Fault::Kill(r) => format!("SIGKILL {}", r.name()),
            Fault::Stop(r, d) => format!("SIGSTOP {} for {} ms", r.name(), d.as_millis()),
            Fault::CpuHog(d) => format!("CPU hog on 2 cores for {} s", d.as_secs()),
            Fault::DiskFull => "logger's disk full (RLIMIT_FSIZE)".to_string(),
            Fault::ChangeDuringRestart(r) => format!("live change while the {} restarts", r.name()),
            Fault::SecondOperator => "two operators' live changes at once".to_string(),
            Fault::ChangeBurst(n) => format!("burst of {n} live changes at once"),
        }
    }

    /// The role the fault is done to, if it is one process.
    pub fn role(&self) -> Option<Role> {
        match self {
            Fault::Kill(r) | Fault::Stop(r, _) => Some(*r),
            Fault::DiskFull => Some(Role::Logger),
            Fault::ChangeDuringRestart(r) => Some(*r),
            Fault::CpuHog(_) | Fault::SecondOperator | Fault::ChangeBurst(_) => None,
        }
    }
}

/// What the log and the report say about one fault.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub fault: String,
    pub controller: String,
    /// The run ended as it should have (see `expected`), every check passed.
    pub survived: bool,
    pub expected: String,
    /// Cycles from the last command before the fault to the first cycle in the safe state (None:
    /// the commands never stopped for longer than the watchdog allows).
    pub cycles_to_safe: Option<u64>,
    /// The longest run of cycles without a command.
    pub longest_gap_cycles: u64,
    /// Of them, cycles no clock master ran (between a killed one and the one started again).
    pub not_run_cycles: u64,
    pub non_finite_commands: u64,
    pub lost_samples: u64,
    pub restarts: usize,
    /// From the first command after the gap until the error stays within max(1 mm, 1.2 × the
    /// error of the same run without the fault), s; later excursions a stall of the loop
    /// explains are not counted (see [`recovery`]).
    pub recovery_s: Option<f64>,
    /// Excursions later than the recovery window and over within it (not the fault's), and of
    /// them those right after a stall of the loop (a missed cycle outside the gap).
    pub later_excursions: usize,
    pub stall_excursions: usize,
    pub missed_cycles: u64,
    /// The live-change rows: what became of the requests.
    pub changes: Option<live_changes::ChangeCounts>,
    pub why_not: Vec<String>,
}

fn signal(pid: u32, sig: i32) {
    // SAFETY: kill(2) on a service of the set under test.
    unsafe {
        libc::kill(pid as libc::pid_t, sig);
    }
}

/// The config every fault runs with, and its parameters.
fn set_toml(kind: &str) -> String {
    format!("[controller]\nkind = \"{kind}\"\n[safety]\nmax_missed_cycles = {MAX_MISSED}\n")
}

fn set_params(kind: &str) -> Params {
    Params::designed(&Config::from_toml_str(&set_toml(kind)).expect("config")).expect("params")
}

/// Runs the set with `kind` (`mss` or `lugre`) in `domain_name`, injects `fault` at [`FAULT_AT`]
/// and returns the run's report (or the error `up` ended with).
pub fn run_with(fault: Fault, kind: &str, test: &str, log_dir: &Path) -> Run {
    let toml = set_toml(kind);
    let config = Config::from_toml_str(&toml).expect("config");
    let params = Params::designed(&config).expect("params");
    let trajectory = Trajectory::parse(TRAJECTORY).expect("trajectory");
    let mut opts = UpOptions::new(config, toml, trajectory.clone());
    opts.duration_s = Some(fault.duration_s());
    opts.log_dir = log_dir.to_path_buf();
    opts.domain = domain(test);
    opts.bin_dir = Some(bin_dir());
    opts.restart = RestartPolicy::OnFailure;
    if fault.role() == Some(Role::Viewer) {
        opts.viewer = format!("save={}", viewer::live_rrd(log_dir).display());
    }
    let set_domain = opts.domain.clone();
    let running = std::thread::spawn(move || pneuservo_launcher::up(&opts));
    let pid_of_role = |role: Role| {
        let started = Instant::now();
        loop {
            if let Some(pid) = pid_of(role.binary(), &set_domain) {
                return pid;
            }
            assert!(started.elapsed() < Duration::from_secs(60), "{} never started", role.binary());
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    // The bridge announces itself last (its recording opens first): a fault before the set
    // cycles would be one while starting, which ends the run. Its judge needs the cycle of the fault.
    let status = (fault.role() == Some(Role::Viewer)).then(|| StatusWatch::cycling(&set_domain));
    let mut injected_seq = None;
    let mut requests = Vec::new();
    let requests_dir = log_dir.join("requests");
    match fault {
        Fault::DiskFull => {
            let pid = pid_of_role(Role::Logger);
            std::thread::sleep(FAULT_AT);
            if let Err(e) = disk_full::limit_file_size(pid, log_dir) {
                eprintln!("fault_suite: cannot limit the logger's file size, the disk-full fault is not injected: {e}");
            }
        }
        Fault::Kill(role) => {
            let pid = pid_of_role(role);
            std::thread::sleep(FAULT_AT);
            injected_seq = status.as_ref().and_then(StatusWatch::last_seq);
            signal(pid, libc::SIGKILL);
        }
        Fault::Stop(role, pause) => {
            let pid = pid_of_role(role);
            std::thread::sleep(FAULT_AT);
            injected_seq = status.as_ref().and_then(StatusWatch::last_seq);
            signal(pid, libc::SIGSTOP);
            std::thread::sleep(pause);
            signal(pid, libc::SIGCONT);
        }
        Fault::CpuHog(length) => {
            pid_of_role(Role::Controller);
            std::thread::sleep(FAULT_AT);
            let hogs: Vec<_> = (0..2)
                .map(|_| {
                    std::thread::spawn(move || {
                        // The normal scheduler even when the suite runs under `chrt -f`: a hog
                        // competes with the set as a build or a browser would.
                        to_normal_scheduler();
                        let until = Instant::now() + length;
                        let mut x = 0u64;
                        while Instant::now() < until {
                            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                        }
                    })
                })
                .collect();
            for h in hogs {
                let _ = h.join();
            }
        }
        Fault::ChangeDuringRestart(role) => {
            let pid = pid_of_role(role);
            std::thread::sleep(FAULT_AT);
            signal(pid, libc::SIGKILL);
            std::thread::sleep(Duration::from_millis(20));
            requests = send_requests(&set_domain, &requests_dir, vec![vec!["controller.kind=mss".to_string()]]);
        }
        Fault::SecondOperator => {
            pid_of_role(Role::Controller);
            std::thread::sleep(FAULT_AT);
            requests = send_requests(&set_domain, &requests_dir, vec![vec!["controller.kind=mss".into()], vec!["observer.tau_z_per_s=20".into()]]);
        }
        Fault::ChangeBurst(n) => {
            pid_of_role(Role::Controller);
            std::thread::sleep(FAULT_AT);
            requests = send_requests(&set_domain, &requests_dir, (0..n).map(live_changes::burst_sets).collect());
        }
    }
    Run { report: running.join().expect("up thread"), params, trajectory, injected_seq, requests }
}

/// Puts the calling thread (or, from `pre_exec`, the child) on the normal scheduler.
pub(crate) fn to_normal_scheduler() {
    let normal = libc::sched_param { sched_priority: 0 };
    // SAFETY: sched_setscheduler(0, ..) changes the caller's own policy only; it is
    // async-signal-safe, so a child may call it between fork and exec.
    unsafe {
        libc::sched_setscheduler(0, libc::SCHED_OTHER, &normal);
    }
}

/// Starts one `pneuservo set` per entry of `sets` at once and waits for them all.
fn send_requests(domain: &str, dir: &Path, sets: Vec<Vec<String>>) -> Vec<live_changes::Request> {
    std::fs::create_dir_all(dir).expect("requests dir");
    let mut children = Vec::new();
    for (n, keys) in sets.iter().enumerate() {
        match live_changes::spawn(domain, keys, dir, n) {
            Ok(child) => children.push(child),
            Err(e) => eprintln!("fault_suite: cannot start request {n}: {e}"),
        }
    }
    live_changes::collect(children, dir)
}

/// A run with a fault in it.
#[derive(Debug)]
pub struct Run {
    /// The run's report, or the error `up` ended with.
    pub report: anyhow::Result<UpReport>,
    pub params: Params,
    pub trajectory: Trajectory,
    /// The last cycle the set had reported when the fault was injected (viewer faults only).
    pub injected_seq: Option<u64>,
    /// The `pneuservo set` requests of a live-change row.
    pub requests: Vec<live_changes::Request>,
}

/// What a log says about the valves: the longest run of cycles without a command, how soon the
/// watchdog put the valves safe in it, and non-finite commands.
#[derive(Debug, Clone, Copy, Default)]
pub struct Safety {
    pub gap_from: u64,
    pub gap_to: u64,
    pub longest_gap_cycles: u64,
    /// Cycles of the gap the clock master never ran (it was dead and a new one picked up the
    /// count later): no valve was driven by the loop then, so no watchdog could count them.
    pub not_run_cycles: u64,
    /// Cycles the clock master ran, from the last command before the gap to the first in the
    /// safe state.
    pub cycles_to_safe: Option<u64>,
    pub non_finite_commands: u64,
    /// Status records in the safe state.
    pub safe_statuses: u64,
}

impl Safety {
    pub fn of(log: &Log) -> Safety {
        let mut statuses = Vec::new();
        let mut commands = Vec::new();
        for r in &log.records {
            match r {
                Record::Status(s) => statuses.push((s.header.seq, s.in_safe_state())),
                Record::Command(c) => commands.push((c.header.seq, c.u_v.is_finite())),
                _ => {}
            }
        }
        let non_finite_commands = commands.iter().filter(|(_, finite)| !finite).count() as u64;
        let (gap_from, gap_to) = commands.windows(2).map(|w| (w[0].0, w[1].0)).max_by_key(|(a, b)| b.saturating_sub(*a)).unwrap_or((0, 0));
        let longest_gap_cycles = gap_to.saturating_sub(gap_from);
        // The watchdog counts the cycles it ran: in a gap the clock master was alive for, every one.
        let ran: Vec<bool> = statuses.iter().filter(|(k, _)| *k > gap_from && *k < gap_to).map(|(_, safe)| *safe).collect();
        let not_run_cycles = longest_gap_cycles.saturating_sub(1).saturating_sub(ran.len() as u64);
        let cycles_to_safe = (ran.len() as u64 + 1 > MAX_MISSED).then(|| ran.iter().position(|safe| *safe).map(|i| i as u64 + 1)).flatten();
        let safe_statuses = statuses.iter().filter(|(_, safe)| *safe).count() as u64;
        Safety { gap_from, gap_to, longest_gap_cycles, not_run_cycles, cycles_to_safe, non_finite_commands, safe_statuses }
    }

    /// The checks every fault must pass: no non-finite command, and a gap longer than the
    /// watchdog allows ends in the safe state within `MAX_MISSED + 1` cycles.
    pub fn check(&self, why_not: &mut Vec<String>) {
        if self.non_finite_commands > 0 {
            why_not.push(format!("{} non-finite commands", self.non_finite_commands));
        }
        if self.longest_gap_cycles.saturating_sub(self.not_run_cycles) > MAX_MISSED {
            match self.cycles_to_safe {
                Some(c) if c <= MAX_MISSED + 1 => {}
                other => why_not.push(format!("valves safe after {other:?} cycles of a {}-cycle gap (allowed {})", self.longest_gap_cycles, MAX_MISSED + 1)),
            }
        }
    }
}

/// The clock master's status stream of a running set, seen from the fault injector.
struct StatusWatch {
    _ports: Ports,
    status: pneuservo_interfaces::ports::Subscriber<pneuservo_interfaces::IoStatus>,
}

impl StatusWatch {
    /// Waits until the set in `domain` publishes its first status (it cycles).
    fn cycling(domain: &str) -> StatusWatch {
        let ports = Ports::new(domain, "fault-injector", None).expect("join the set's domain");
        let status = ports.subscriber(&IO_STATUS, 16).expect("status subscriber");
        let started = Instant::now();
        while !matches!(status.receive(), Ok(Some(_))) {
            assert!(started.elapsed() < Duration::from_secs(60), "the set in {domain} never cycled");
            std::thread::sleep(Duration::from_millis(5));
        }
        StatusWatch { _ports: ports, status }
    }

    /// The newest cycle reported since the last call.
    fn last_seq(&self) -> Option<u64> {
        let mut last = None;
        while let Ok(Some(sample)) = self.status.receive() {
            last = Some(sample.payload().header.seq);
        }
        last
    }
}

/// Reads the run's log and judges it.
pub fn judge(fault: Fault, kind: &str, report: &UpReport, run: &Run) -> Outcome {
    let (params, trajectory) = (&run.params, &run.trajectory);
    let mut why_not = Vec::new();
    let log = match Log::read(&report.log_path) {
        Ok(log) => log,
        Err(e) => {
            why_not.push(format!("log unreadable: {e}"));
            let mut o = Outcome::failed(fault.name(), kind, "");
            o.lost_samples = report.log.lost;
            o.restarts = report.restarts.len();
            o.missed_cycles = report.missed_cycles;
            o.why_not = why_not;
            return o;
        }
    };
    let mut truth = HashMap::new();
    let mut traces = Vec::new();
    for r in &log.records {
        match r {
            Record::Truth(t) => {
                truth.insert(t.header.seq, t.x_m);
            }
            Record::Trace(t) => traces.push((t.header.seq, t.x1d_m)),
            _ => {}
        }
    }
    let safety = Safety::of(&log);
    safety.check(&mut why_not);
    if report.log.lost > 0 {
        why_not.push(format!("{} samples lost", report.log.lost));
    }
    // Recovery: against the same run without the fault, from the end of the gap (or the fault).
    let period_s = params.period.s;
    let fault_seq = (FAULT_AT.as_secs_f64() / period_s) as u64;
    let back_from = if safety.longest_gap_cycles > MAX_MISSED { safety.gap_to } else { fault_seq };
    // A row that changes the controller kind is held to the worse of the two kinds' runs.
    let kinds: &[&str] = if fault.changes_live() { &["mss", "lugre"] } else { &[kind] };
    let undisturbed_peak_m = kinds
        .iter()
        .map(|k| {
            let params = set_params(k);
            let offline = simulate(&params, trajectory, Some(fault.duration_s())).expect("offline run");
            offline.records.iter().filter(|r| r.seq >= back_from).map(|r| (r.truth.state.x_m - r.reference.x_m).abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let allowed_m = 1e-3f64.max(1.2 * undisturbed_peak_m);
    let mut errors: Vec<(u64, f64)> = traces.iter().filter(|(k, _)| *k >= back_from).filter_map(|(k, x1d)| truth.get(k).map(|x| (*k, (x - x1d).abs()))).collect();
    errors.sort_by_key(|e| e.0);
    let missed: Vec<u64> = log
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Status(s) if s.command_latency_ns == NO_LATENCY && !(safety.gap_from..=safety.gap_to).contains(&s.header.seq) => Some(s.header.seq),
            _ => None,
        })
        .collect();
    let recovery = recovery::judge_recovery(&errors, allowed_m, back_from, period_s, &missed);
    let recovery_s = recovery.recovery_s;
    let expected = match fault {
        Fault::Kill(Role::Plant | Role::Daq) => "restarted: picks up the run's cycle count, valves safe until its first command; tracks again within 2 s".to_string(),
        Fault::Kill(Role::Logger) => "the run ends with an error naming the service; the log is readable".to_string(),
        Fault::Kill(Role::Viewer) => "restarted; the loop unaffected; both .rrd files readable".to_string(),
        Fault::Stop(Role::Viewer, _) => "the loop unaffected; the .rrd readable".to_string(),
        Fault::Kill(_) => "restarted; tracks again within 2 s".to_string(),
        Fault::ChangeDuringRestart(r) => format!("restarted; the change taken by every process, the restarted {} included; tracks again within 2 s", r.name()),
        Fault::SecondOperator | Fault::ChangeBurst(_) => {
            "one change at a time: each request taken (in the log) or refused with its reason; the set runs the newest; tracks within 2 s".to_string()
        }
        _ => "tracks again within 2 s".to_string(),
    };
    match recovery_s {
        Some(r) if r <= recovery::RECOVERY_WINDOW_S => {}
        other => why_not.push(format!("error not back within max(1 mm, 1.2 × {:.3} mm) 2 s after the fault: recovery {other:?} s", undisturbed_peak_m * 1e3)),
    }
    if matches!(fault, Fault::Kill(_) | Fault::ChangeDuringRestart(_)) && report.restarts.len() != 1 {
        why_not.push(format!("{} restarts", report.restarts.len()));
    }
    if matches!(fault, Fault::Kill(Role::Plant | Role::Daq)) && log.resumed_cycles().is_empty() {
        why_not.push("no cycle of the log is flagged RESUMED: the new clock master did not pick up the count".into());
    }
    let changes = fault.changes_live().then(|| live_changes::judge(&run.requests, &log, &mut why_not));
    if fault.role() == Some(Role::Viewer) {
        viewer::check_unaffected(&log, run.injected_seq, &mut why_not);
        let log_dir = report.log_path.parent().unwrap_or(Path::new("."));
        viewer::check_recordings(log_dir, matches!(fault, Fault::Kill(_)), fault_seq, report.cycles, &mut why_not);
    }
    Outcome {
        fault: fault.name(),
        controller: kind.into(),
        survived: why_not.is_empty(),
        expected,
        cycles_to_safe: safety.cycles_to_safe,
        longest_gap_cycles: safety.longest_gap_cycles,
        not_run_cycles: safety.not_run_cycles,
        non_finite_commands: safety.non_finite_commands,
        lost_samples: report.log.lost,
        restarts: report.restarts.len(),
        recovery_s,
        later_excursions: recovery.later_excursions,
        stall_excursions: recovery.stall_excursions,
        missed_cycles: report.missed_cycles,
        changes,
        why_not,
    }
}

impl Outcome {
    /// An outcome with nothing measured yet and not survived (fill in what is known).
    pub fn failed(fault: String, controller: &str, expected: &str) -> Outcome {
        Outcome {
            fault,
            controller: controller.into(),
            survived: false,
            expected: expected.into(),
            cycles_to_safe: None,
            longest_gap_cycles: 0,
            not_run_cycles: 0,
            non_finite_commands: 0,
            lost_samples: 0,
            restarts: 0,
            recovery_s: None,
            later_excursions: 0,
            stall_excursions: 0,
            missed_cycles: 0,
            changes: None,
            why_not: Vec::new(),
        }
    }
}
