//! The process set of a run: each service started with its arguments, a service that died
//! noticed, a stage that died started again (`--restart on-failure`), and the set stopped in
//! order.

use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::str::FromStr;
use std::time::{Duration, Instant};

use anyhow::Context;
use pneuservo_interfaces::Role;
use serde::Serialize;

/// What `up` does when a service dies mid-run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RestartPolicy {
    /// Stop the set and fail (the default: a run with a restart in it is not the run asked for).
    #[default]
    Never,
    /// Start a stage or the clock master that died (non-zero exit or a signal) again, up to
    /// [`MAX_RESTARTS`] times. For a stage, the clock master's watchdog holds the valves safe
    /// meanwhile; the new process reopens its iceoryx2 services once iceoryx2 has cleaned up the
    /// dead node (it does so when a node is created), takes the trajectory from the topic's
    /// history and picks up at the next cycle. A new clock master opens its board with the valves
    /// safe and picks up the run's cycle count where the wall clock has it (`--first-seq`).
    OnFailure,
}

impl FromStr for RestartPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "never" => Ok(RestartPolicy::Never),
            "on-failure" => Ok(RestartPolicy::OnFailure),
            other => Err(format!("unknown restart policy {other:?}: expected never or on-failure")),
        }
    }
}

/// Restarts of one service in one run before its death ends the run (a crash loop is a bug).
pub const MAX_RESTARTS: u32 = 3;

/// The roles that may be restarted: the stages, the clock master (plant simulator or DAQ
/// bridge) and the viewer bridge. The logger owns the run's one log file: its death ends the run
/// (a second logger would write a second file, and the run's record would be split).
pub fn restartable(role: Role) -> bool {
    matches!(role, Role::Estimator | Role::Observer | Role::Controller | Role::Viewer | Role::Plant | Role::Daq)
}

/// A restart during a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Restart {
    pub service: String,
    /// Wall time since the trajectory started, s.
    pub at_s: f64,
    /// How the old process died.
    pub how: String,
}

/// How each service of a run is started.
#[derive(Debug, Clone)]
pub(crate) struct Launch {
    pub bin_dir: PathBuf,
    pub config_path: PathBuf,
    /// The run's design, resolved once by the launcher.
    pub resolved_path: PathBuf,
    pub domain: String,
    pub iceoryx2_config: Option<PathBuf>,
    pub log_path: PathBuf,
    pub viewer: String,
    pub cycles: u64,
    pub lockstep: bool,
}

/// Where a clock master started again mid-run picks up the run's count: cycle `seq` was due at
/// `due_ns` (CLOCK_MONOTONIC, the same for every process of the machine); it skips the cycles
/// that went by while it started, so the count stays on the wall clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Resume {
    pub seq: u64,
    pub due_ns: u64,
}

impl Launch {
    /// The command of `role`; a clock master started again mid-run gets where to resume.
    pub(crate) fn command(&self, role: Role, resume: Option<Resume>) -> Command {
        let mut cmd = Command::new(self.bin_dir.join(role.binary()));
        if role == Role::Viewer {
            // One recording per run, named after its log: a restarted bridge continues it.
            let run_id = self.log_path.file_stem().map_or_else(|| self.domain.clone(), |s| s.to_string_lossy().into_owned());
            cmd.arg("--viewer").arg(&self.viewer).arg("--recording-id").arg(&run_id);
            cmd.arg("--fallback").arg(self.log_path.with_extension("rrd")).arg("live");
            // In SCHED_IDLE from its first instruction: a launcher run under `chrt -f` would
            // otherwise hand its priority to the bridge, whose start-up (loading Rerun, a
            // restart's dead-node cleanup) then holds a core from the loop's stages until the
            // bridge lowers itself (measured: 14 cycles without a command at a restart).
            // SAFETY: sched_setscheduler is async-signal-safe and touches only the child.
            unsafe {
                std::os::unix::process::CommandExt::pre_exec(&mut cmd, || {
                    let param = libc::sched_param { sched_priority: 0 };
                    libc::sched_setscheduler(0, libc::SCHED_IDLE, &param);
                    Ok(())
                });
            }
        }
        cmd.arg("--config").arg(&self.config_path).arg("--resolved").arg(&self.resolved_path).arg("--domain").arg(&self.domain);
        if let Some(c) = &self.iceoryx2_config {
            cmd.arg("--iceoryx2-config").arg(c);
        }
        if self.lockstep && role.in_chain() {
            // As fast as the chain goes: under SCHED_FIFO two lockstep sets side by side (tests)
            // would hold both cores and starve their loggers.
            cmd.arg("--scheduling").arg("normal");
        }
        match role {
            Role::Logger => {
                cmd.arg("--out").arg(&self.log_path);
            }
            Role::Plant | Role::Daq => {
                cmd.arg("--cycles").arg(self.cycles.to_string());
                if let Some(r) = resume {
                    cmd.arg("--first-seq").arg(r.seq.to_string()).arg("--first-seq-due-ns").arg(r.due_ns.to_string());
                }
                if self.lockstep {
                    cmd.arg("--lockstep");
                }
            }
            Role::Controller if self.lockstep => {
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
        cmd
    }
}

/// A started service.
#[derive(Debug)]
struct Service {
    role: Role,
    child: Child,
    exited: Option<ExitStatus>,
    restarts: u32,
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
    } else if status.code() == Some(i32::from(pneuservo_runtime::cli::EXIT_NO_SPACE)) {
        format!(
            "exited with status {}: no space to write its file (disk full, quota or file size limit; ENOSPC/EFBIG)",
            pneuservo_runtime::cli::EXIT_NO_SPACE
        )
    } else {
        format!("exited with status {}", status.code().unwrap_or(-1))
    }
}

/// The services that did not stop cleanly, each with what happened.
pub(crate) type Problems = Vec<(Role, String)>;

/// The process set of a run, stopped (in order) when dropped.
#[derive(Debug)]
pub(crate) struct ProcessSet {
    launch: Launch,
    services: Vec<Service>,
}

impl ProcessSet {
    pub(crate) fn new(launch: Launch) -> ProcessSet {
        ProcessSet { launch, services: Vec::new() }
    }

    /// Starts `role`.
    pub(crate) fn spawn(&mut self, role: Role) -> anyhow::Result<()> {
        let child = self.launch.command(role, None).spawn().with_context(|| format!("cannot start {}", role.binary()))?;
        self.services.push(Service { role, child, exited: None, restarts: 0 });
        Ok(())
    }

    /// Starts `role` again after it died, with the same arguments (a clock master from
    /// `resume`), if the policy allows it and it has not died too often. Returns whether it did.
    pub(crate) fn restart(&mut self, role: Role, policy: RestartPolicy, resume: Option<Resume>) -> anyhow::Result<bool> {
        if policy != RestartPolicy::OnFailure || !restartable(role) {
            return Ok(false);
        }
        let Some(s) = self.services.iter_mut().find(|s| s.role == role && s.exited.is_some()) else { return Ok(false) };
        if s.exited.is_some_and(|st| st.success()) || s.restarts >= MAX_RESTARTS {
            return Ok(false);
        }
        s.child = self.launch.command(role, resume).spawn().with_context(|| format!("cannot restart {}", role.binary()))?;
        s.exited = None;
        s.restarts += 1;
        Ok(true)
    }
    /// The first service found dead, with how it died.
    pub(crate) fn dead(&mut self) -> Option<(Role, u32, String)> {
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
    /// the children that did not exit cleanly, with what happened.
    pub(crate) fn stop(&mut self, order: &[Role], grace: Duration) -> Problems {
        let mut problems = Vec::new();
        for role in order {
            let grace = match role {
                Role::Viewer => grace.max(pneuservo_runtime::cli::VIEWER_FINISH_TIMEOUT + Duration::from_secs(2)),
                _ => grace,
            };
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
                        problems.push((*role, format!("{} did not stop within {grace:?} of SIGTERM and was killed", role.name())));
                        let _ = s.child.kill();
                        match s.child.wait() {
                            Ok(st) => st,
                            Err(_) => continue,
                        }
                    }
                };
                s.exited = Some(status);
                // Killed after the grace: said above already.
                if !status.success() && problems.last().is_none_or(|(r, _)| r != role) {
                    problems.push((*role, format!("{} {}", role.name(), describe(status))));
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
pub(crate) const STOP_ORDER: [Role; 7] = [Role::Plant, Role::Daq, Role::Controller, Role::Observer, Role::Estimator, Role::Viewer, Role::Logger];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_policy_parses_and_names_what_is_allowed() {
        assert_eq!("on-failure".parse::<RestartPolicy>(), Ok(RestartPolicy::OnFailure));
        assert_eq!("never".parse::<RestartPolicy>(), Ok(RestartPolicy::Never));
        let e = "always".parse::<RestartPolicy>().expect_err("refused");
        assert!(e.contains("\"always\"") && e.contains("on-failure"), "{e}");
    }

    #[test]
    fn every_service_but_the_logger_restarts() {
        assert!(restartable(Role::Controller) && restartable(Role::Estimator) && restartable(Role::Observer) && restartable(Role::Viewer));
        assert!(restartable(Role::Plant) && restartable(Role::Daq));
        assert!(!restartable(Role::Logger));
    }
}
