//! Helpers of the process tests: find (or build) the service binaries, give each test its own
//! iceoryx2 domain, start single services and wait until they announce themselves, and a
//! watchdog so that a hung process fails the test instead of hanging CI.

pub mod faults;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use pneuservo_interfaces::ports::{self, Listener, Ports};
use pneuservo_interfaces::Role;

/// The service binaries a test needs (each is its package's name).
pub const BINARIES: [&str; 8] = [
    "pneuservo-plant",
    "pneuservo-estimator",
    "pneuservo-observer",
    "pneuservo-controller",
    "pneuservo-logger",
    "pneuservo-daq",
    "pneuservo-viewer",
    "pneuservo",
];

/// The simulated DAQ boards (cdylibs in the profile directory).
pub const SIM_BOARD_PACKAGES: [&str; 2] = ["pneuservo-sim-comedi", "pneuservo-sim-daqnavi"];

/// The profile directory (`target/<profile>`) of the running test or example, which runs from
/// `target/<profile>/deps` or `target/<profile>/examples`: where the service binaries are built.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current exe");
    exe.parent().and_then(Path::parent).expect("profile dir").to_path_buf()
}

/// The directory holding the service binaries: `PNEUSERVO_BIN_DIR` (taken as is), else the
/// profile directory of the target dir this test runs from, where the binaries are (re)built once
/// per test process with `cargo build` (a no-op when fresh; cargo has released its lock by the
/// time tests run), so a test never runs stale binaries.
pub fn bin_dir() -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        if let Some(d) = std::env::var_os("PNEUSERVO_BIN_DIR") {
            return PathBuf::from(d);
        }
        let profile_dir = profile_dir();
        build_binaries(&profile_dir);
        profile_dir
    })
    .clone()
}

fn build_binaries(profile_dir: &Path) {
    // One build of the packages (each binary's package is named after it), so that cargo unifies
    // their features as `cargo test --workspace` does (the pins in services/viewer/Cargo.toml make
    // up for the dev-dependencies): the build is then a no-op after the tests' own.
    let packages: Vec<String> = BINARIES.iter().chain(SIM_BOARD_PACKAGES.iter()).flat_map(|p| ["-p".to_string(), p.to_string()]).collect();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let target_dir = profile_dir.parent().expect("target dir");
    let mut cmd = Command::new(cargo);
    cmd.arg("build").arg("--manifest-path").arg(concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.toml")).args(&packages);
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        cmd.arg("--release");
    }
    cmd.env("CARGO_TARGET_DIR", target_dir);
    // Cargo gives a test the package's own variables; a build script that reruns when one of them
    // changes (ring's: CARGO_MANIFEST_DIR, CARGO_PKG_NAME, ...) would see them differ from the
    // shell's `cargo test` and rebuild ring and rerun's tree here, then again in the next `cargo
    // test` (50 s each on this machine). Without them the build is a no-op after the tests' own.
    for (key, _) in std::env::vars_os() {
        let Some(name) = key.to_str() else { continue };
        let from_cargo_for_the_test = name.starts_with("CARGO_PKG_")
            || name.starts_with("CARGO_BIN_EXE_")
            || matches!(
                name,
                "CARGO_MANIFEST_DIR"
                    | "CARGO_MANIFEST_PATH"
                    | "CARGO_MANIFEST_LINKS"
                    | "CARGO_CRATE_NAME"
                    | "CARGO_PRIMARY_PACKAGE"
                    | "CARGO_TARGET_TMPDIR"
                    | "CARGO_RUSTC_CURRENT_DIR"
                    | "OUT_DIR"
            );
        if from_cargo_for_the_test {
            cmd.env_remove(&key);
        }
    }
    let status = cmd.status().expect("run cargo build");
    assert!(status.success(), "building the service binaries failed; build them first: cargo build --workspace");
}

/// The repository root (where `deploy/examples` is).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("repo root").to_path_buf()
}

/// The built simulated board library `libpneuservo_sim_NAME.so` (NAME `comedi` or `daqnavi`).
pub fn sim_board_library(name: &str) -> PathBuf {
    bin_dir().join(format!("libpneuservo_sim_{name}.so"))
}

/// A domain of its own for each test (and each run of it).
pub fn domain(test: &str) -> String {
    let mut d = format!("t{}-{test}", std::process::id());
    d.truncate(pneuservo_interfaces::domain::MAX_DOMAIN_LEN);
    d
}

/// A fresh temporary directory for a test.
pub fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pneuservo-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Runs `f` on a thread and fails the test if it takes longer than `limit` (a watchdog against a
/// hung process set, not a timing assertion).
pub fn with_watchdog<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    let handle = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(limit) {
        Ok(v) => {
            let _ = handle.join();
            v
        }
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => match handle.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => panic!("test body ended without a result"),
        },
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => panic!("watchdog: the test did not finish within {limit:?}"),
    }
}

/// `pneuservo trajectory` from a test: publishes `trajectory` to the set of `domain` with `lead`,
/// retrying until the set (started by `up` on another thread) is up and answers.
pub fn retarget_when_up(domain: &str, trajectory: &pneuservo_core::trajectory::Trajectory, period: pneuservo_core::config::params::Period, lead: Duration) -> pneuservo_launcher::Retarget {
    let started = Instant::now();
    loop {
        match pneuservo_launcher::set_trajectory(domain, None, trajectory, period, lead, Duration::from_millis(500)) {
            Ok(r) => return r,
            Err(e) => {
                assert!(started.elapsed() < Duration::from_secs(60), "the running set never answered: {e:#}");
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
}

/// A process set started piece by piece, for tests that kill members.
#[derive(Debug)]
pub struct Harness {
    pub domain: String,
    pub ports: Ports,
    pub lifecycle: Listener,
    pub children: Vec<(Role, Child)>,
    pub config_path: PathBuf,
    trajectory: Option<pneuservo_interfaces::Publisher<pneuservo_interfaces::OperatorTrajectory>>,
}

impl Harness {
    pub fn new(domain: &str, dir: &Path, config_toml: &str) -> Harness {
        let config_path = dir.join("config.toml");
        std::fs::write(&config_path, config_toml).expect("write config");
        let ports = Ports::new(domain, "test", None).expect("test node");
        let lifecycle = ports.lifecycle_listener().expect("lifecycle listener");
        Harness { domain: domain.to_string(), ports, lifecycle, children: Vec::new(), config_path, trajectory: None }
    }

    /// Starts a service binary with `--config` and `--domain` plus `args`.
    pub fn spawn(&mut self, role: Role, args: &[&str]) -> u32 {
        let child = Command::new(bin_dir().join(role.binary()))
            .arg("--config")
            .arg(&self.config_path)
            .arg("--domain")
            .arg(&self.domain)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("spawn service");
        let pid = child.id();
        self.children.push((role, child));
        pid
    }

    /// Starts a service binary like [`Harness::spawn`], with `env` added to its environment and
    /// its stderr captured (read it with [`Harness::finish`]).
    pub fn spawn_captured(&mut self, role: Role, args: &[&str], env: &[(&str, &Path)]) -> u32 {
        let mut cmd = Command::new(bin_dir().join(role.binary()));
        cmd.arg("--config").arg(&self.config_path).arg("--domain").arg(&self.domain).args(args);
        for (k, v) in env {
            cmd.env(k, v);
        }
        let child = cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().expect("spawn service");
        let pid = child.id();
        self.children.push((role, child));
        pid
    }

    /// Waits until `role` exits by itself (or `limit` passes, then SIGTERMs it) and returns its
    /// output; the child is no longer part of the harness.
    pub fn finish(&mut self, role: Role, limit: Duration) -> std::process::Output {
        let i = self.children.iter().position(|(r, _)| *r == role).expect("role started");
        let (_, mut child) = self.children.remove(i);
        let start = Instant::now();
        while child.try_wait().ok().flatten().is_none() && start.elapsed() < limit {
            std::thread::sleep(Duration::from_millis(20));
        }
        // SAFETY: kill(2) on a child of this test (a no-op if it has exited).
        unsafe {
            libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
        }
        child.wait_with_output().expect("wait child")
    }

    /// Waits until each of `roles` has announced itself (or panics naming the missing ones).
    pub fn wait_ready(&mut self, roles: &[Role], limit: Duration) {
        let mut seen: Vec<Role> = Vec::new();
        let mut events = Vec::new();
        let start = Instant::now();
        while !roles.iter().all(|r| seen.contains(r)) {
            for (role, child) in &mut self.children {
                if let Ok(Some(st)) = child.try_wait() {
                    panic!("{} exited while starting: {st}", role.name());
                }
            }
            assert!(start.elapsed() < limit, "services not up within {limit:?}: have {seen:?}, want {roles:?}");
            std::thread::sleep(Duration::from_millis(10));
            ports::poll_events(&self.lifecycle, &mut events).expect("wait");
            seen.extend(events.iter().filter_map(|id| Role::from_id(*id)));
        }
    }

    /// Waits for lifecycle event `id`.
    pub fn wait_event(&self, id: usize, limit: Duration) {
        let mut events = Vec::new();
        let start = Instant::now();
        loop {
            std::thread::sleep(Duration::from_millis(10));
            ports::poll_events(&self.lifecycle, &mut events).expect("wait");
            if events.contains(&id) {
                return;
            }
            assert!(start.elapsed() < limit, "lifecycle event {id} not seen within {limit:?}");
        }
    }

    /// Publishes a trajectory starting at cycle 0.
    pub fn start(&mut self, spec: &str, period_ns: u64) {
        let publisher = self.ports.publisher(&pneuservo_interfaces::topics::OPERATOR_TRAJECTORY).expect("trajectory publisher");
        let wake = self.ports.wake_notifier(&pneuservo_interfaces::topics::OPERATOR_TRAJECTORY).expect("wake");
        let sample = pneuservo_interfaces::OperatorTrajectory::new(spec, 1, 0, period_ns).expect("spec");
        publisher.send_copy(sample).expect("send trajectory");
        ports::wake(&wake);
        self.trajectory = Some(publisher);
    }

    pub fn pid(&self, role: Role) -> u32 {
        self.children.iter().find(|(r, _)| *r == role).map(|(_, c)| c.id()).expect("role started")
    }

    pub fn signal(&self, role: Role, sig: i32) {
        // SAFETY: kill(2) on a child of this test.
        unsafe {
            libc::kill(self.pid(role) as libc::pid_t, sig);
        }
    }

    /// SIGTERMs the remaining children in `order` and reaps them; returns their exit statuses.
    pub fn stop(&mut self, order: &[Role]) -> Vec<(Role, std::process::ExitStatus)> {
        let mut out = Vec::new();
        for role in order {
            for (r, child) in self.children.iter_mut().filter(|(r, _)| r == role) {
                if let Ok(Some(st)) = child.try_wait() {
                    out.push((*r, st));
                    continue;
                }
                // SAFETY: kill(2) on a child of this test.
                unsafe {
                    libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
                }
                out.push((*r, child.wait().expect("wait child")));
            }
        }
        out
    }
}

impl Drop for Harness {
    fn drop(&mut self) {
        for (_, child) in &mut self.children {
            if let Ok(None) = child.try_wait() {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
    }
}

/// iceoryx2 files of a domain still present in /dev/shm and /tmp/iceoryx2 (there must be none
/// once every process of the domain has stopped). iceoryx2's per-prefix `*.global_mgmt` segment
/// is persistent by design and not counted.
pub fn leftovers(domain: &str) -> Vec<PathBuf> {
    let prefix = pneuservo_interfaces::domain::prefix(domain);
    let mut out = Vec::new();
    fn walk(dir: &Path, prefix: &str, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, prefix, out);
            } else if e.file_name().to_string_lossy().starts_with(prefix) && !e.file_name().to_string_lossy().ends_with(".global_mgmt") {
                out.push(p);
            }
        }
    }
    walk(Path::new("/dev/shm"), &prefix, &mut out);
    walk(Path::new("/tmp/iceoryx2"), &prefix, &mut out);
    out
}

/// The pid of the running `binary` started with `--domain domain` (a service of a set that
/// `pneuservo up` started), from /proc.
pub fn pid_of(binary: &str, domain: &str) -> Option<u32> {
    for entry in std::fs::read_dir("/proc").ok()?.flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else { continue };
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else { continue };
        let args: Vec<&[u8]> = cmdline.split(|b| *b == 0).collect();
        let is_binary = args.first().is_some_and(|a| Path::new(std::str::from_utf8(a).unwrap_or("")).file_name().is_some_and(|n| n == binary));
        let in_domain = args.windows(2).any(|w| w[0] == b"--domain" && w[1] == domain.as_bytes());
        if is_binary && in_domain {
            return Some(pid);
        }
    }
    None
}
