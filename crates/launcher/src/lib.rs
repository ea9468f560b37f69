//! pneuservo-launcher: the logic of `pneuservo up`, `pneuservo log export` and `pneuservo log compare`.
//!
//! [`up`] finds the service binaries beside the current executable, starts the set in a domain,
//! waits until every service has announced itself, publishes the trajectory, stops after the
//! duration (the clock master runs exactly `cycles_in(duration, Ts)` cycles) or on Ctrl-C
//! (SIGTERM to each child, clock master first and logger last, wait, reap), then reads the log
//! and reports the metrics of docs/design.md §5, the latency figures and the logger's counts. If a child
//! dies it names it and how, stops the rest and returns an error.

mod change_lock;
pub mod compare;
mod compare_table;
pub mod events;
pub mod export;
pub mod ident_log;
pub mod live_set;
mod log_path;
mod options;
pub mod operator;
pub mod parquet_export;
mod report;
mod run_files;
mod supervisor;

use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use pneuservo_core::simulation::closed_loop::cycles_in;
use pneuservo_core::config::params::Params;
use pneuservo_interfaces::ports::{self, Ports};
use pneuservo_interfaces::topics::{lifecycle, IO_STATUS, OPERATOR_TRAJECTORY};
use pneuservo_interfaces::{OperatorTrajectory, Role};

pub use change_lock::{Busy, WAIT as CHANGE_WAIT};
pub use compare::{compare_runs, Compared, Segment};
pub use compare_table::{to_json as compare_json, to_text as compare_text};
pub use ident_log::{ident_run, IdentRun};
pub use export::{log_export, run_rows, trace_csv, ExportReport, RunRows};
pub use live_set::{set_live, LiveSet, Refused};
pub use operator::{set_trajectory, Retarget};
pub use options::{load_config_file, PlantKind, Progress, UpOptions};
pub use parquet_export::log_export_parquet;
pub use report::{report, LatencyUs, LogCounts, MissedFrom, UpReport};
pub use supervisor::{restartable, Restart, RestartPolicy, MAX_RESTARTS};

use log_path::unique_log_path;
use pneuservo_runtime::resolved_file::ResolvedFile;
pub use run_files::binary_dir;
use run_files::RunFiles;
use supervisor::{Launch, Problems, ProcessSet, STOP_ORDER};

/// Starts the process set, runs the trajectory, stops the set and reports. Setting `opts.stop`
/// (the CLI hands in the token of [`pneuservo_runtime::signals::stop_on_signals`]: Ctrl-C) stops
/// the run early and still reports.
pub fn up(opts: &UpOptions) -> anyhow::Result<UpReport> {
    // The run's configuration and design, resolved once here: every service gets this design
    // (`--resolved`), so none re-runs the search and no two can disagree on a gain.
    let params = Params::designed(&opts.config)?;
    opts.trajectory.check_stroke(params.rig.stroke_m)?;
    pneuservo_interfaces::domain::check_domain(&opts.domain)?;
    if opts.lockstep && opts.plant == PlantKind::Daq {
        bail!("--lockstep needs --plant sim: a rig cannot wait for its controller");
    }
    if opts.plant == PlantKind::Daq && params.daq.backend == pneuservo_core::config::daq::DaqBackend::None {
        bail!(
            "--plant daq needs a board: daq.backend is \"none\" (allowed: {}); e.g. --config deploy/examples/sim-comedi.toml",
            pneuservo_core::config::daq::DaqBackend::ALLOWED
        );
    }
    let spec = opts.trajectory.to_string();
    let duration_s = opts.duration_s.unwrap_or_else(|| opts.trajectory.default_duration_s());
    if !(duration_s.is_finite() && duration_s > 0.0) {
        bail!("invalid --duration {duration_s}: must be > 0 s");
    }
    let cycles = cycles_in(duration_s, params.period.s);

    let bin_dir = binary_dir(opts.bin_dir.as_deref())?;
    let clock_role = match opts.plant {
        PlantKind::Sim => Role::Plant,
        PlantKind::Daq => Role::Daq,
    };
    let mut roles = vec![Role::Logger, Role::Estimator, Role::Observer, Role::Controller, clock_role];
    if opts.viewer != "off" {
        roles.push(Role::Viewer);
    }
    for role in &roles {
        let bin = bin_dir.join(role.binary());
        if !bin.is_file() {
            bail!("{} not found in {} (build the workspace: cargo build --release)", role.binary(), bin_dir.display());
        }
    }

    std::fs::create_dir_all(&opts.log_dir).with_context(|| format!("cannot create the log directory {}", opts.log_dir.display()))?;
    let log_path = unique_log_path(&opts.log_dir, &opts.domain);
    let run_files = RunFiles::write(&opts.domain, &opts.config_toml, &ResolvedFile::of(&opts.config, &params))?;
    if !opts.lockstep {
        run_files::cache_other_kind_in_background(run_files.state());
    }

    let ports = Ports::new(&opts.domain, "launcher", opts.iceoryx2_config.as_deref())?;
    let lifecycle_in = ports.lifecycle_listener()?;
    let trajectory_out = ports.publisher(&OPERATOR_TRAJECTORY)?;
    // The trajectories of the run, ours and any `pneuservo set` sent: a restarted stage takes the
    // newest from our publisher's history.
    let trajectory_in = ports.subscriber(&OPERATOR_TRAJECTORY, 4)?;
    let trajectory_wake = ports.wake_notifier(&OPERATOR_TRAJECTORY)?;

    let launch = Launch {
        bin_dir: bin_dir.clone(),
        config_path: run_files.config.clone(),
        resolved_path: run_files.resolved.clone(),
        domain: opts.domain.clone(),
        iceoryx2_config: opts.iceoryx2_config.clone(),
        log_path: log_path.clone(),
        viewer: opts.viewer.clone(),
        cycles,
        lockstep: opts.lockstep,
    };
    let mut set = ProcessSet::new(launch);
    for role in &roles {
        set.spawn(*role)?;
    }

    // Wait until every service has all its ports.
    let mut ready: Vec<Role> = Vec::new();
    let mut events = Vec::new();
    let started = Instant::now();
    while ready.len() < roles.len() {
        if let Some((role, pid, how)) = set.dead() {
            let problems = set.stop(&STOP_ORDER, Duration::from_secs(2));
            bail!("{} (pid {pid}) {how} while starting{}", role.name(), extra(&problems));
        }
        if opts.stop.requested() {
            set.stop(&STOP_ORDER, Duration::from_secs(2));
            bail!("interrupted while starting the set");
        }
        if started.elapsed() > opts.startup_timeout {
            let missing: Vec<&str> = roles.iter().filter(|r| !ready.contains(r)).map(|r| r.name()).collect();
            set.stop(&STOP_ORDER, Duration::from_secs(2));
            bail!("the set did not come up within {:?}: no word from {}", opts.startup_timeout, missing.join(", "));
        }
        lifecycle_events(&lifecycle_in, &mut events)?;
        for id in &events {
            if let Some(role) = Role::from_id(*id) {
                if roles.contains(&role) && !ready.contains(&role) {
                    ready.push(role);
                }
            }
        }
    }
    tracing::info!(domain = %opts.domain, log = %log_path.display(), cycles, lockstep = opts.lockstep, "set up: starting {spec}");

    // Go.
    let sample = OperatorTrajectory::new(&spec, 1, 0, params.period.ns)?;
    let t_start = Instant::now();
    trajectory_out.send_copy(sample).map_err(|e| anyhow::anyhow!("publish the trajectory: {e:?}"))?;
    ports::wake(&trajectory_wake);
    let mut history = TrajectoryHistory { newest: sample, ours: sample.generation };

    let mut interrupted = false;
    let mut finished = false;
    let mut restarts = Vec::new();
    let status_in = ports.subscriber(&IO_STATUS, 64)?;
    let mut clock = ClockSeen::default();
    while !finished {
        if let Some(seq) = clock.take(&status_in) {
            if let Some(progress) = &opts.progress {
                (progress.0)(seq);
            }
        }
        if let Some((role, pid, how)) = set.dead() {
            let resume = if role == clock_role { clock.resume(params.period.ns) } else { None };
            if set.restart(role, opts.restart, resume)? {
                history.keep_newest(&trajectory_out)?;
                let at_s = t_start.elapsed().as_secs_f64();
                tracing::warn!(service = role.name(), pid, at_s, "{} {how}: restarted", role.name());
                restarts.push(Restart { service: role.name().to_string(), at_s, how });
                continue;
            }
            let problems = set.stop(&STOP_ORDER, Duration::from_secs(5));
            bail!("{} (pid {pid}) {how}; the set was stopped{}; log: {}", role.name(), extra(&problems), log_path.display());
        }
        if opts.stop.requested() {
            interrupted = true;
            break;
        }
        history.take(&trajectory_in);
        // History reaches a subscriber that connected since (a restarted stage) only when the
        // publisher updates its connections.
        ports::update_connections(&trajectory_out);
        lifecycle_events(&lifecycle_in, &mut events)?;
        for id in &events {
            match *id {
                lifecycle::CLOCK_FINISHED => finished = true,
                lifecycle::SAFE_STATE => tracing::warn!("the clock master put the valves into the safe state"),
                _ => {}
            }
        }
    }
    let wall_s = t_start.elapsed().as_secs_f64();
    let problems = set.stop(&STOP_ORDER, Duration::from_secs(5));
    drop(set);
    // The viewer bridge only shows the run (the logger is its record): one that had to be killed
    // is named in the report, the run is still reported.
    let (viewer_problems, problems): (Problems, Problems) = problems.into_iter().partition(|(role, _)| *role == Role::Viewer);
    if !problems.is_empty() {
        bail!("the set did not stop cleanly: {}; log: {}", texts(&problems).join("; "), log_path.display());
    }
    for (_, problem) in &viewer_problems {
        tracing::warn!("{problem}: the run is reported all the same (its log is the record)");
    }

    let mut report = report(&log_path, &opts.trajectory, wall_s, interrupted, opts.lockstep)?;
    report.restarts = restarts;
    report.unclean = texts(&viewer_problems);
    Ok(report)
}

/// The lifecycle events of the last few milliseconds. The launcher needs no low latency here, so
/// it polls and sleeps rather than spin in iceoryx2's timed wait.
fn lifecycle_events(listener: &ports::Listener, events: &mut Vec<usize>) -> anyhow::Result<()> {
    std::thread::sleep(LIFECYCLE_POLL);
    ports::poll_events(listener, events).map_err(|e| anyhow::anyhow!("lifecycle listener: {e}"))
}

const LIFECYCLE_POLL: Duration = Duration::from_millis(10);

fn extra(problems: &[(Role, String)]) -> String {
    if problems.is_empty() {
        String::new()
    } else {
        format!(" (also: {})", texts(problems).join("; "))
    }
}

fn texts(problems: &[(Role, String)]) -> Vec<String> {
    problems.iter().map(|(_, text)| text.clone()).collect()
}

/// The clock master's newest cycle as the launcher saw it, and when.
#[derive(Debug, Default)]
struct ClockSeen {
    /// The newest cycle seen, and when (CLOCK_MONOTONIC).
    last: Option<(u64, u64)>,
}

impl ClockSeen {
    /// Takes the status samples sent since the last call; the newest cycle if there was one.
    fn take(&mut self, status_in: &ports::Subscriber<pneuservo_interfaces::IoStatus>) -> Option<u64> {
        let mut newest = None;
        while let Ok(Some(sample)) = status_in.receive() {
            newest = Some(sample.payload().header.seq);
        }
        if let Some(seq) = newest {
            self.last = Some((seq, pneuservo_runtime::signals::monotonic_ns()));
        }
        newest
    }

    /// Where a clock master started now picks up: the cycle after the last seen, due a period
    /// after it was seen (the run's count goes on at the wall clock's pace, so the trajectory and
    /// any change scheduled for a cycle keep their time). None: it never cycled.
    fn resume(&self, period_ns: u64) -> Option<supervisor::Resume> {
        self.last.map(|(seq, seen_ns)| supervisor::Resume { seq: seq + 1, due_ns: seen_ns + period_ns })
    }
}

/// The newest trajectory of the run, and the newest of our own publisher's history.
struct TrajectoryHistory {
    newest: OperatorTrajectory,
    ours: u64,
}

impl TrajectoryHistory {
    fn take(&mut self, subscriber: &ports::Subscriber<OperatorTrajectory>) {
        while let Ok(Some(sample)) = subscriber.receive() {
            if sample.payload().generation > self.newest.generation {
                self.newest = *sample.payload();
            }
        }
    }

    /// Before a restarted stage connects: if a `pneuservo set` changed the reference (its
    /// publisher is gone with its history), our history must hold that trajectory instead of
    /// the first. The others ignore a generation they have.
    fn keep_newest(&mut self, publisher: &ports::Publisher<OperatorTrajectory>) -> anyhow::Result<()> {
        if self.newest.generation > self.ours {
            publisher.send_copy(self.newest).map_err(|e| anyhow::anyhow!("publish the trajectory: {e:?}"))?;
            self.ours = self.newest.generation;
        }
        Ok(())
    }
}
