//! pneuservo-launcher: the logic of `pneuservo up` and `pneuservo log export`.
//!
//! [`up`] finds the service binaries beside the current executable, starts the set in a domain,
//! waits until every service has announced itself, publishes the trajectory, stops after the
//! duration (the clock master runs exactly `cycles_in(duration, Ts)` cycles) or on Ctrl-C
//! (SIGTERM to each child, clock master first and logger last, wait, reap), then reads the log
//! and reports the metrics of DESIGN §5, the latency figures and the logger's counts. If a child
//! dies it names it and how, stops the rest and returns an error.

pub mod export;
pub mod ident_log;
pub mod operator;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use pneuservo_core::closed_loop::cycles_in;
use pneuservo_core::config::Config;
use pneuservo_core::metrics::{self, Metrics};
use pneuservo_core::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::ports::{self, Ports};
use pneuservo_runtime::signals as runtime;
use pneuservo_interfaces::samples::NO_LATENCY;
use pneuservo_interfaces::topics::{lifecycle, IO_STATUS, MEASUREMENT, OPERATOR_TRAJECTORY};
use pneuservo_interfaces::{OperatorTrajectory, Role};
use pneuservo_logger::{Log, LogEnd};
use serde::Serialize;

pub use ident_log::{ident_run, IdentRun};
pub use export::{log_export, run_rows, trace_csv, ExportReport, RunRows};
pub use operator::{set_trajectory, Retarget};

/// Which clock master runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantKind {
    /// The plant simulator.
    Sim,
    /// The DAQ bridge on the rig.
    Daq,
}

/// Everything `pneuservo up` needs; the config is already parsed and validated.
#[derive(Debug, Clone)]
pub struct UpOptions {
    pub config: Config,
    /// The config text as the user wrote it (stored in the log; the services read it).
    pub config_toml: String,
    pub trajectory: Trajectory,
    /// Run length, s (None: the trajectory's default).
    pub duration_s: Option<f64>,
    pub lockstep: bool,
    pub plant: PlantKind,
    /// Where the run's log file goes (created if missing).
    pub log_dir: PathBuf,
    pub domain: String,
    /// `spawn`, `connect[=URL]`, `save=FILE` or `off`: anything but `off` starts `pneuservo-viewer --mode MODE`.
    pub viewer: String,
    /// Print the report as one JSON object (else as text).
    pub json: bool,
    /// Where the service binaries are (None: beside the current executable).
    pub bin_dir: Option<PathBuf>,
    /// deploy/iceoryx2.toml, passed to every service.
    pub iceoryx2_config: Option<PathBuf>,
    /// How long the services get to come up.
    pub startup_timeout: Duration,
    /// Called every few milliseconds while the set runs with the last cycle the clock master reported.
    pub progress: Option<Progress>,
}

/// A progress callback (the cycle the clock master last reported).
#[derive(Clone)]
pub struct Progress(pub std::sync::Arc<dyn Fn(u64) + Send + Sync>);

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress(..)")
    }
}

impl UpOptions {
    /// Options with the defaults of DESIGN §7 (`--log` defaults to `./runs`).
    pub fn new(config: Config, config_toml: String, trajectory: Trajectory) -> UpOptions {
        UpOptions {
            config,
            config_toml,
            trajectory,
            duration_s: None,
            lockstep: false,
            plant: PlantKind::Sim,
            log_dir: PathBuf::from("runs"),
            domain: pneuservo_interfaces::domain::DEFAULT_DOMAIN.to_string(),
            viewer: "off".to_string(),
            json: false,
            bin_dir: None,
            iceoryx2_config: None,
            startup_timeout: Duration::from_secs(20),
            progress: None,
        }
    }
}

#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct LatencyUs {
    pub p50: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

/// Missed cycles by cause.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct MissedFrom {
    /// The clock master woke more than half a period late: the machine's timer.
    pub late_wakeup: u64,
    /// The clock master woke on time and the command still came late: a stage.
    pub late_stage: u64,
}

impl MissedFrom {
    /// Attributes each missed cycle of `statuses` (cumulative `missed_cycles`) by its wake-up.
    pub fn of(statuses: &[pneuservo_interfaces::IoStatus], period_ns: u64) -> MissedFrom {
        let mut m = MissedFrom::default();
        let mut before = 0;
        for s in statuses {
            if s.missed_cycles > before {
                if s.wake_late_ns > period_ns / 2 {
                    m.late_wakeup += s.missed_cycles - before;
                } else {
                    m.late_stage += s.missed_cycles - before;
                }
            }
            before = s.missed_cycles;
        }
        m
    }
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LogCounts {
    pub records: u64,
    pub lost: u64,
    pub path: String,
    /// Whether the log ended cleanly.
    pub clean: bool,
}

/// What a run of the set did.
#[derive(Debug, Clone)]
pub struct UpReport {
    pub metrics: Metrics,
    pub cycles: u64,
    pub wall_s: f64,
    pub missed_cycles: u64,
    /// Where the missed cycles came from: after a late wake-up of the clock master (the OS
    /// timer: more than half a period late) or with the clock on time (a late stage).
    pub missed_from: MissedFrom,
    pub latency_us: LatencyUs,
    pub log: LogCounts,
    pub log_path: PathBuf,
    /// Stopped by Ctrl-C/SIGTERM before the duration was over.
    pub interrupted: bool,
    pub lockstep: bool,
}

impl UpReport {
    /// The one object of DESIGN §7.
    pub fn to_json(&self) -> serde_json::Value {
        let mut object = serde_json::to_value(self.metrics.summary(self.cycles, self.wall_s)).unwrap_or_default();
        if let Some(map) = object.as_object_mut() {
            map.insert("missed_cycles".into(), self.missed_cycles.into());
            map.insert("missed_cycles_from".into(), serde_json::to_value(self.missed_from).unwrap_or_default());
            map.insert("latency_us".into(), serde_json::to_value(self.latency_us).unwrap_or_default());
            map.insert("log".into(), serde_json::to_value(&self.log).unwrap_or_default());
        }
        object
    }

    /// The report as text for a terminal.
    pub fn to_text(&self) -> String {
        let m = &self.metrics;
        let rise = m.rise_time_s.map_or("-".to_string(), |r| format!("{r:.3} s"));
        let l = &self.latency_us;
        format!(
            "run: {} cycles in {:.3} s ({:.0} cycles/s){}{}\n\
             rise time {rise}, steady-state peak error {:.3} mm, RMS {:.3} mm, mean |du| {:.4} V, saturated {:.1} %\n\
             missed cycles {} ({} after a late wake-up of the clock master: the machine's timer; {} with the clock on time: a late stage), latency measurement -> command: p50 {:.1} us, p99 {:.1} us, p99.9 {:.1} us, max {:.1} us\n\
             log {}: {} records, {} lost{}\n",
            self.cycles,
            self.wall_s,
            self.cycles as f64 / self.wall_s.max(1e-9),
            if self.lockstep { ", lockstep" } else { ", real time" },
            if self.interrupted { ", interrupted" } else { "" },
            m.ss_peak_error_m * 1e3,
            m.ss_rms_error_m * 1e3,
            m.mean_abs_du_v,
            m.saturated_fraction * 100.0,
            self.missed_cycles,
            self.missed_from.late_wakeup,
            self.missed_from.late_stage,
            l.p50,
            l.p99,
            l.p999,
            l.max,
            self.log.path,
            self.log.records,
            self.log.lost,
            if self.log.clean { "" } else { " (the log does not end cleanly)" },
        )
    }
}

/// Reads, parses and validates a config file (for callers that have a path, and for tests):
/// errors name the offending key.
pub fn load_config_file(path: &Path) -> anyhow::Result<(Config, String)> {
    let loaded = pneuservo_runtime::cli::load_config(Some(path))?;
    Ok((loaded.config, loaded.toml))
}

/// A started service.
#[derive(Debug)]
struct Service {
    role: Role,
    child: Child,
    exited: Option<ExitStatus>,
}

fn describe(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    if let Some(sig) = status.signal() {
        let name = match sig {
            libc::SIGKILL => " (SIGKILL)",
            libc::SIGTERM => " (SIGTERM)",
            libc::SIGINT => " (SIGINT)",
            libc::SIGSEGV => " (SIGSEGV)",
            libc::SIGABRT => " (SIGABRT)",
            _ => "",
        };
        format!("was killed by signal {sig}{name}")
    } else {
        format!("exited with status {}", status.code().unwrap_or(-1))
    }
}

/// The process set of a run, stopped (in order) when dropped.
#[derive(Debug)]
struct ProcessSet {
    services: Vec<Service>,
}

impl ProcessSet {
    /// The first service found dead, with how it died.
    fn dead(&mut self) -> Option<(Role, u32, String)> {
        for s in &mut self.services {
            if s.exited.is_none() {
                if let Ok(Some(status)) = s.child.try_wait() {
                    s.exited = Some(status);
                    return Some((s.role, s.child.id(), describe(status)));
                }
            }
        }
        None
    }

    /// SIGTERM each child in the given order, wait (then SIGKILL after `grace`), reap. Returns
    /// the children that did not exit cleanly.
    fn stop(&mut self, order: &[Role], grace: Duration) -> Vec<String> {
        let mut problems = Vec::new();
        for role in order {
            for s in self.services.iter_mut().filter(|s| s.role == *role) {
                if s.exited.is_some() {
                    continue;
                }
                let sigterm = |pid: u32| {
                    // SAFETY: plain kill(2) on our own child's pid.
                    unsafe {
                        libc::kill(pid as libc::pid_t, libc::SIGTERM);
                    }
                };
                sigterm(s.child.id());
                let started = Instant::now();
                let mut resent = started;
                let status = loop {
                    match s.child.try_wait() {
                        Ok(Some(st)) => break Some(st),
                        Ok(None) if started.elapsed() < grace => {
                            // A signal that lands just before a service enters its blocking wait
                            // would be missed; a second one is not.
                            if resent.elapsed() >= Duration::from_millis(100) {
                                sigterm(s.child.id());
                                resent = Instant::now();
                            }
                            std::thread::sleep(Duration::from_millis(5));
                        }
                        _ => break None,
                    }
                };
                let status = match status {
                    Some(st) => st,
                    None => {
                        problems.push(format!("{} did not stop within {grace:?} of SIGTERM and was killed", role.name()));
                        let _ = s.child.kill();
                        match s.child.wait() {
                            Ok(st) => st,
                            Err(_) => continue,
                        }
                    }
                };
                s.exited = Some(status);
                if !status.success() {
                    problems.push(format!("{} {}", role.name(), describe(status)));
                }
            }
        }
        problems
    }
}

impl Drop for ProcessSet {
    fn drop(&mut self) {
        let order: Vec<Role> = self.services.iter().map(|s| s.role).collect();
        let _ = self.stop(&order, Duration::from_secs(2));
    }
}

/// The order in which the set is stopped: the clock first (no new cycles), the logger last (it
/// drains every sample already sent).
const STOP_ORDER: [Role; 7] = [Role::Plant, Role::Daq, Role::Controller, Role::Observer, Role::Estimator, Role::Viewer, Role::Logger];

fn unique_log_path(dir: &Path, domain: &str) -> PathBuf {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let stem = format!("run-{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z-{domain}", rem / 3600, rem / 60 % 60, rem % 60);
    let mut path = dir.join(format!("{stem}.pnlog"));
    let mut n = 2;
    while path.exists() {
        path = dir.join(format!("{stem}-{n}.pnlog"));
        n += 1;
    }
    path
}

/// Where the service binaries are: `bin_dir`, else the directory of the current executable.
pub fn binary_dir(bin_dir: Option<&Path>) -> anyhow::Result<PathBuf> {
    match bin_dir {
        Some(d) => Ok(d.to_path_buf()),
        None => {
            let exe = std::env::current_exe().context("cannot find the current executable")?;
            Ok(exe.parent().map(Path::to_path_buf).unwrap_or_default())
        }
    }
}

/// Starts the process set, runs the trajectory, stops the set and reports. Installs the
/// SIGINT/SIGTERM handler of [`pneuservo_runtime::signals`] (the caller must not install
/// another): Ctrl-C stops the run early and still reports.
pub fn up(opts: &UpOptions) -> anyhow::Result<UpReport> {
    let params = Params::new(&opts.config)?;
    opts.trajectory.check_stroke(params.rig.stroke_m)?;
    pneuservo_interfaces::domain::check_domain(&opts.domain)?;
    if opts.lockstep && opts.plant == PlantKind::Daq {
        bail!("--lockstep needs --plant sim: a rig cannot wait for its controller");
    }
    if opts.plant == PlantKind::Daq && params.daq.backend == pneuservo_core::daq::DaqBackend::None {
        bail!(
            "--plant daq needs a board: daq.backend is \"none\" (allowed: {}); e.g. --config deploy/examples/sim-comedi.toml",
            pneuservo_core::daq::DaqBackend::ALLOWED
        );
    }
    runtime::install_signal_handlers().map_err(|e| anyhow::anyhow!("cannot install the Ctrl-C handler: {e}"))?;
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
    let config_path = std::env::temp_dir().join(format!("pneuservo-{}-{}.toml", opts.domain, std::process::id()));
    std::fs::write(&config_path, &opts.config_toml).with_context(|| format!("cannot write {}", config_path.display()))?;
    struct RemoveOnDrop(PathBuf);
    impl Drop for RemoveOnDrop {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }
    let _config_file = RemoveOnDrop(config_path.clone());

    let ports = Ports::new(&opts.domain, "launcher", opts.iceoryx2_config.as_deref())?;
    let lifecycle_in = ports.lifecycle_listener()?;
    let trajectory_out = ports.publisher(&OPERATOR_TRAJECTORY)?;
    let trajectory_wake = ports.wake_notifier(&OPERATOR_TRAJECTORY)?;

    let mut set = ProcessSet { services: Vec::new() };
    for role in &roles {
        let mut cmd = Command::new(bin_dir.join(role.binary()));
        if *role == Role::Viewer {
            // One recording per run, named after its log: a restarted bridge continues it.
            let run_id = log_path.file_stem().map_or_else(|| opts.domain.clone(), |s| s.to_string_lossy().into_owned());
            cmd.arg("--viewer").arg(&opts.viewer).arg("--recording-id").arg(&run_id);
            cmd.arg("--fallback").arg(log_path.with_extension("rrd")).arg("live");
        }
        cmd.arg("--config").arg(&config_path).arg("--domain").arg(&opts.domain);
        if let Some(c) = &opts.iceoryx2_config {
            cmd.arg("--iceoryx2-config").arg(c);
        }
        match role {
            Role::Logger => {
                cmd.arg("--out").arg(&log_path);
            }
            Role::Plant => {
                cmd.arg("--cycles").arg(cycles.to_string());
                if opts.lockstep {
                    cmd.arg("--lockstep");
                }
            }
            Role::Daq => {
                cmd.arg("--cycles").arg(cycles.to_string());
            }
            Role::Controller if opts.lockstep => {
                cmd.arg("--lockstep");
            }
            _ => {}
        }
        // Own process group: a Ctrl-C in the terminal reaches the launcher only, which then
        // stops the set in order.
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        // The services' start-up chatter is for `RUST_LOG=info`; by default only warnings show.
        if std::env::var_os("RUST_LOG").is_none() {
            cmd.env("RUST_LOG", "warn");
        }
        cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::inherit());
        let child = cmd.spawn().with_context(|| format!("cannot start {}", role.binary()))?;
        set.services.push(Service { role: *role, child, exited: None });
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
        if runtime::shutdown_requested() {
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

    let mut interrupted = false;
    let mut finished = false;
    let status_in = match &opts.progress {
        Some(_) => Some(ports.subscriber(&IO_STATUS, 64)?),
        None => None,
    };
    while !finished {
        if let (Some(progress), Some(status_in)) = (&opts.progress, &status_in) {
            let mut last = None;
            while let Ok(Some(sample)) = status_in.receive() {
                last = Some(sample.payload().header.seq);
            }
            if let Some(seq) = last {
                (progress.0)(seq);
            }
        }
        if let Some((role, pid, how)) = set.dead() {
            let problems = set.stop(&STOP_ORDER, Duration::from_secs(5));
            bail!("{} (pid {pid}) {how}; the set was stopped{}; log: {}", role.name(), extra(&problems), log_path.display());
        }
        if runtime::shutdown_requested() {
            interrupted = true;
            break;
        }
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
    if !problems.is_empty() {
        bail!("the set did not stop cleanly: {}; log: {}", problems.join("; "), log_path.display());
    }

    report(&log_path, &opts.trajectory, wall_s, interrupted, opts.lockstep)
}

/// The lifecycle events of the last few milliseconds. The launcher needs no low latency here, so
/// it polls and sleeps rather than spin in iceoryx2's timed wait.
fn lifecycle_events(listener: &ports::Listener, events: &mut Vec<usize>) -> anyhow::Result<()> {
    std::thread::sleep(LIFECYCLE_POLL);
    ports::poll_events(listener, events).map_err(|e| anyhow::anyhow!("lifecycle listener: {e}"))
}

const LIFECYCLE_POLL: Duration = Duration::from_millis(10);

fn extra(problems: &[String]) -> String {
    if problems.is_empty() {
        String::new()
    } else {
        format!(" (also: {})", problems.join("; "))
    }
}

/// Nearest-rank percentile of sorted values.
fn percentile(sorted: &[u64], q: f64) -> u64 {
    if sorted.is_empty() {
        return 0;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

/// The report of a finished run, from its log.
pub fn report(log_path: &Path, trajectory: &Trajectory, wall_s: f64, interrupted: bool, lockstep: bool) -> anyhow::Result<UpReport> {
    let log = Log::read(log_path)?;
    let rr = run_rows(&log)?;
    let shape = trajectory.metric_shape(rr.params.plant.initial.x_m);
    let metrics = metrics::compute(&rr.metric_samples, &shape, rr.params.period.s);
    let mut latencies: Vec<u64> = rr.statuses.iter().map(|s| s.command_latency_ns).filter(|l| *l != NO_LATENCY).collect();
    latencies.sort_unstable();
    let us = |ns: u64| ns as f64 / 1e3;
    let latency_us = LatencyUs {
        p50: us(percentile(&latencies, 0.5)),
        p99: us(percentile(&latencies, 0.99)),
        p999: us(percentile(&latencies, 0.999)),
        max: us(latencies.last().copied().unwrap_or(0)),
    };
    let missed_cycles = rr.statuses.last().map_or(0, |s| s.missed_cycles);
    // Lost: seq gaps on any topic, plus clock-master cycles whose status or measurement never
    // reached the log.
    let counts = log.topic_counts();
    let cycles = rr.statuses.len().max(rr.rows.len()) as u64;
    let mut lost = log.lost();
    for c in counts.iter().filter(|c| c.topic == MEASUREMENT.short_name() || c.topic == IO_STATUS.short_name()) {
        lost += c.first_seq + cycles.saturating_sub(c.last_seq + 1).min(cycles);
    }
    if let Some(stats) = log.logger_stats() {
        lost = lost.max(stats.topics.iter().map(|t| t.lost).sum());
    }
    Ok(UpReport {
        metrics,
        // The clock master's cycles (one io/status each); rows may be fewer in real time when
        // the controller skipped stale cycles.
        cycles: if rr.statuses.is_empty() { rr.rows.len() as u64 } else { rr.statuses.len() as u64 },
        wall_s,
        missed_cycles,
        missed_from: MissedFrom::of(&rr.statuses, rr.params.period.ns),
        latency_us,
        log: LogCounts { records: log.records.len() as u64, lost, path: log_path.display().to_string(), clean: log.end == LogEnd::Clean },
        log_path: log_path.to_path_buf(),
        interrupted,
        lockstep,
    })
}

#[cfg(test)]
mod tests {
    use super::MissedFrom;
    use pneuservo_interfaces::IoStatus;

    #[test]
    fn missed_cycles_are_put_down_to_the_timer_or_a_stage() {
        let status = |missed_cycles, wake_late_ns| IoStatus { missed_cycles, wake_late_ns, ..IoStatus::default() };
        let statuses = [status(0, 5_000), status(1, 900_000), status(1, 3_000), status(3, 10_000), status(3, 0)];
        assert_eq!(MissedFrom::of(&statuses, 1_000_000), MissedFrom { late_wakeup: 1, late_stage: 2 });
    }
}
