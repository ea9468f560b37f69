//! What `pneuservo up` reports: the metrics against the trajectory in force at the end, a viewer
//! bridge that does not stop in time, and lockstep runs that lose nothing and repeat exactly.

use std::process::Command;
use std::time::{Duration, Instant};

use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::Role;
use pneuservo_launcher::UpOptions;
use pneuservo_process_tests::{bin_dir, domain, pid_of, temp_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(240);

/// The tests of this file run one at a time: each starts a whole process set, and a lockstep
/// set beside real-time ones on 2 cores starves the logger (not part of the lockstep loop) until
/// its buffers overflow, which the lockstep tests would report as lost samples.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn options(test: &str, spec: &str, duration_s: f64) -> (UpOptions, Params, std::path::PathBuf) {
    let toml = "[controller]\nkind = \"lugre\"\n".to_string();
    let config = Config::from_toml_str(&toml).expect("config");
    let params = Params::designed(&config).expect("params");
    let dir = temp_dir(test);
    let mut opts = UpOptions::new(config, toml, Trajectory::parse(spec).expect("trajectory"));
    opts.duration_s = Some(duration_s);
    opts.log_dir = dir.clone();
    opts.domain = domain(test);
    opts.bin_dir = Some(bin_dir());
    (opts, params, dir)
}

#[test]
fn metrics_are_against_the_trajectory_in_force_at_the_end() {
    let _serial = serial();
    with_watchdog(WATCHDOG, || {
        let (mut opts, params, dir) = options("in-force", "step:0.1", 8.0);
        // With a viewer bridge the trajectory topic has all its subscribers: the change must
        // still go through (it failed with ExceedsMaxSupportedSubscribers).
        opts.viewer = format!("save={}", dir.join("live.rrd").display());
        let d = opts.domain.clone();
        let running = std::thread::spawn(move || pneuservo_launcher::up(&opts));
        let second = Trajectory::parse("step:0.2").expect("trajectory");
        let retarget = pneuservo_process_tests::retarget_when_up(&d, &second, params.period, Duration::from_millis(500));
        let report = running.join().expect("up thread").expect("up");
        let force = &report.trajectory;
        assert_eq!((force.generation, force.start_seq, force.trajectory.to_string()), (retarget.generation, retarget.start_seq, second.to_string()));
        // Against the launch trajectory's 0.1 m this would be the 100 mm between the two.
        let m = &report.metrics;
        assert!(m.ss_peak_error_m < 0.01, "steady-state peak error {} mm against the trajectory in force", m.ss_peak_error_m * 1e3);
        // A step needs 3 s (rise + 1 s): the report says whether the second one had them.
        assert_eq!(m.short_run.is_some(), m.end_s - force.start_s < 3.0, "{:?}, {} s of the second step", m.short_run, m.end_s - force.start_s);
        let text = report.to_text();
        assert!(text.contains("against the trajectory in force at the end: step:0.2"), "{text}");
        assert_eq!(report.to_json()["trajectory"]["generation"], retarget.generation);
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_viewer_bridge_that_does_not_stop_is_killed_and_the_run_still_reported() {
    let _serial = serial();
    with_watchdog(WATCHDOG, || {
        let (mut opts, _, dir) = options("slow-viewer", "sine:0.15,0.05,0.5", 4.0);
        opts.viewer = format!("save={}", dir.join("live.rrd").display());
        let d = opts.domain.clone();
        let running = std::thread::spawn(move || pneuservo_launcher::up(&opts));
        // Freeze the bridge mid-run: SIGTERM then cannot stop it, only SIGKILL can.
        let started = Instant::now();
        let viewer = loop {
            if let Some(pid) = pid_of(Role::Viewer.binary(), &d) {
                break pid;
            }
            assert!(started.elapsed() < Duration::from_secs(60), "the viewer bridge never started");
            std::thread::sleep(Duration::from_millis(20));
        };
        std::thread::sleep(Duration::from_secs(2));
        // SAFETY: kill(2) on the viewer bridge this test's run started.
        unsafe {
            libc::kill(viewer as libc::pid_t, libc::SIGSTOP);
        }
        let report = running.join().expect("up thread").expect("the run is reported although the viewer hung");
        assert!(report.cycles > 0 && report.metrics.cycles > 0);
        assert_eq!(report.unclean.len(), 1, "{:?}", report.unclean);
        assert!(report.unclean[0].starts_with("viewer did not stop"), "{:?}", report.unclean);
        assert!(report.to_text().contains("unclean stop: viewer"), "{}", report.to_text());
        assert_eq!(report.to_json()["unclean"][0], report.unclean[0].as_str());
        let _ = std::fs::remove_dir_all(&dir);
    });
}

/// `pneuservo up --lockstep ... --json`: (the JSON object, stderr).
fn lockstep_run(test: &str, dir: &std::path::Path, controller: &str) -> (serde_json::Value, String) {
    let out = Command::new(bin_dir().join("pneuservo"))
        .args(["up", "--lockstep", "--json", "--controller", controller, "--trajectory", "sine:0.15,0.1,0.5", "--duration", "10"])
        .arg("--domain")
        .arg(domain(test))
        .arg("--log")
        .arg(dir)
        .output()
        .expect("run pneuservo up");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{test}: {stderr}");
    (serde_json::from_slice(&out.stdout).expect("one JSON object"), stderr)
}

#[test]
fn lockstep_runs_lose_no_input_and_repeat_their_record_counts() {
    let _serial = serial();
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("lockstep-repeat");
        for controller in ["mss", "lugre"] {
            let (a, a_err) = lockstep_run(&format!("lsr-{controller}-1"), &dir, controller);
            let (b, b_err) = lockstep_run(&format!("lsr-{controller}-2"), &dir, controller);
            for err in [&a_err, &b_err] {
                assert!(!err.contains("input samples lost"), "{controller}: a stage lost inputs in lockstep:\n{err}");
            }
            assert_eq!(a["log"]["lost"], 0);
            assert_eq!(a["log"]["records"], b["log"]["records"], "{controller}: two identical lockstep runs logged different counts");
            assert_eq!(a["ss_peak_error_mm"], b["ss_peak_error_mm"]);
            // `up --json` carries the designed gains, as `sim --json` does.
            assert!(a["gains"]["tau3_n_per_s"].as_f64().is_some_and(|t| t > 0.0), "{a}");
            assert_eq!(a["steady_state_valid"], true, "10 s of a 0.5 Hz sine are a steady state");
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
}

/// `pneuservo experiment friction --lockstep` (its two stages, 184 k cycles): (stderr, the run
/// logs in the order of their stages: the names start with the start time).
fn friction_experiment(test: &str, dir: &std::path::Path) -> (String, Vec<pneuservo_logger::Log>) {
    let run_dir = dir.join(test);
    let out = Command::new(bin_dir().join("pneuservo"))
        .args(["experiment", "friction", "--lockstep", "--quiet"])
        .arg("--domain")
        .arg(domain(test))
        .arg("--log")
        .arg(&run_dir)
        .output()
        .expect("run pneuservo experiment friction");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{test}: {stderr}");
    let mut paths: Vec<_> = std::fs::read_dir(&run_dir).expect("log dir").flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "pnlog")).collect();
    paths.sort();
    assert_eq!(paths.len(), 2, "{test}: one log per stage: {paths:?}");
    (stderr, paths.iter().map(|p| pneuservo_logger::Log::read(p).expect("log")).collect())
}

#[test]
fn the_lockstep_friction_experiment_loses_no_input_and_repeats_its_records() {
    let _serial = serial();
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("lockstep-friction");
        // Before the fix the chain outran the observer here: 122 and 41 warnings (12 131 and
        // 4 795 states lost by the observer) in two runs.
        let (a_err, a) = friction_experiment("lsf-1", &dir);
        let (b_err, b) = friction_experiment("lsf-2", &dir);
        for err in [&a_err, &b_err] {
            assert!(!err.contains("input samples lost"), "a stage lost inputs in lockstep:\n{}", err.lines().filter(|l| l.contains("lost")).take(5).collect::<Vec<_>>().join("\n"));
        }
        let counts = |log: &pneuservo_logger::Log| log.topic_counts().iter().map(|c| (c.topic, c.received, c.lost)).collect::<Vec<_>>();
        for (stage, (a, b)) in a.iter().zip(&b).enumerate() {
            assert_eq!(counts(a), counts(b), "stage {}: two identical lockstep runs logged different samples", stage + 1);
            assert_eq!(a.records.len(), b.records.len());
            assert!(counts(a).iter().all(|&(_, _, lost)| lost == 0), "{:?}", counts(a));
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_service_logging_to_a_pipe_writes_no_colour_codes() {
    let _serial = serial();
    with_watchdog(WATCHDOG, || {
        let child = Command::new(bin_dir().join(Role::Estimator.binary()))
            .arg("--domain")
            .arg(domain("no-colour"))
            // Not NO_COLOR: the pipe alone must turn the colours off.
            .env_remove("NO_COLOR")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn the estimator");
        std::thread::sleep(Duration::from_millis(500));
        // SAFETY: kill(2) on the child this test started.
        unsafe {
            libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
        }
        let out = child.wait_with_output().expect("wait");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("estimator up"), "{err}");
        assert!(!err.contains('\u{1b}'), "colour codes in a piped log: {err:?}");
    });
}
