//! Who may touch the rig: the logger's files get the configured mode and group, the iceoryx2
//! files of a set are its user's alone, and a second set in another domain can neither see nor
//! command this one.

use std::os::unix::fs::MetadataExt;
use std::time::{Duration, Instant};

use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::topics::{IO_STATUS, OPERATOR_TRAJECTORY};
use pneuservo_interfaces::{ports, OperatorTrajectory, Role};
use pneuservo_launcher::UpOptions;
use pneuservo_logger::{Log, Record};
use pneuservo_process_tests::{bin_dir, domain, leftovers, temp_dir, with_watchdog, Harness};

const WATCHDOG: Duration = Duration::from_secs(240);

/// This process's group name (the one a member may always give a file to).
fn own_group() -> String {
    // SAFETY: getgrgid with our own gid; the name is copied before any other call.
    unsafe {
        let g = libc::getgrgid(libc::getegid());
        assert!(!g.is_null(), "no group entry for our gid");
        std::ffi::CStr::from_ptr((*g).gr_name).to_string_lossy().into_owned()
    }
}

/// Starts a logger with `args`, waits until it is up, checks the domain's iceoryx2 files, stops
/// it and returns the log's mode and gid.
fn logged_file(test: &str, args: &[&str]) -> (u32, u32) {
    let dir = temp_dir(test);
    let d = domain(test);
    let out = dir.join("run.pnlog");
    let mut h = Harness::new(&d, &dir, "");
    let out_arg = out.display().to_string();
    let mut all = vec!["--out", out_arg.as_str()];
    all.extend_from_slice(args);
    h.spawn(Role::Logger, &all);
    h.wait_ready(&[Role::Logger], Duration::from_secs(60));
    let shared = leftovers(&d);
    assert!(!shared.is_empty(), "the logger's services made no iceoryx2 files");
    for f in &shared {
        let mode = std::fs::metadata(f).map(|m| m.mode() & 0o777).unwrap_or(0);
        assert_eq!(mode & 0o077, 0, "{} is open to others: mode {mode:o}", f.display());
    }
    let stopped = h.stop(&[Role::Logger]);
    assert!(stopped.iter().all(|(_, st)| st.success()), "{stopped:?}");
    let meta = std::fs::metadata(&out).expect("the log");
    Log::read(&out).expect("the log reads back");
    let _ = std::fs::remove_dir_all(&dir);
    (meta.mode() & 0o777, meta.gid())
}

#[test]
fn a_log_is_created_owner_and_group_only_and_its_iceoryx2_files_owner_only() {
    with_watchdog(WATCHDOG, || {
        let (mode, _) = logged_file("access-default", &[]);
        assert_eq!(mode, 0o640, "default mode {mode:o}");
        let group = own_group();
        let (mode, gid) = logged_file("access-600", &["--log-mode", "600", "--log-group", &group]);
        assert_eq!(mode, 0o600, "mode {mode:o}");
        // SAFETY: getegid cannot fail.
        assert_eq!(gid, unsafe { libc::getegid() });
    });
}

#[test]
fn a_set_in_another_domain_can_neither_see_nor_command_this_one() {
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("access-domains");
        let toml = String::new();
        let config = Config::from_toml_str(&toml).expect("config");
        let params = Params::designed(&config).expect("params");
        let spec = "sine:0.15,0.05,0.5";
        let mut opts = UpOptions::new(config, toml, Trajectory::parse(spec).expect("trajectory"));
        opts.duration_s = Some(6.0);
        opts.log_dir = dir.clone();
        opts.domain = domain("access-a");
        opts.bin_dir = Some(bin_dir());
        let domain_a = opts.domain.clone();
        let running = std::thread::spawn(move || pneuservo_launcher::up(&opts));
        let started = Instant::now();
        while pneuservo_process_tests::pid_of(Role::Plant.binary(), &domain_a).is_none() {
            assert!(started.elapsed() < Duration::from_secs(60), "set A never started");
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_secs(2));

        // Domain B: the operator's command finds no set, a listener hears nothing, and a
        // trajectory published there reaches nobody in A.
        let domain_b = domain("access-b");
        let other = Trajectory::parse("step:0.05").expect("trajectory");
        let refused = pneuservo_launcher::set_trajectory(&domain_b, None, &other, params.period, Duration::from_millis(50), Duration::from_secs(2));
        let e = format!("{:#}", refused.expect_err("domain B has no set"));
        assert!(e.contains("no process set"), "{e}");
        let b = ports::Ports::new(&domain_b, "intruder", None).expect("domain B");
        let status = b.subscriber(&IO_STATUS, 64).expect("status in B");
        let publisher = b.publisher(&OPERATOR_TRAJECTORY).expect("trajectory publisher in B");
        let wake = b.wake_notifier(&OPERATOR_TRAJECTORY).expect("wake in B");
        publisher.send_copy(OperatorTrajectory::new("step:0.05", 7, 0, params.period.ns).expect("sample")).expect("send in B");
        ports::wake(&wake);
        std::thread::sleep(Duration::from_millis(500));
        let mut heard = 0;
        while let Ok(Some(_)) = status.receive() {
            heard += 1;
        }
        assert_eq!(heard, 0, "domain B received set A's status");

        let report = running.join().expect("up thread").expect("set A's run is unaffected");
        assert_eq!(report.log.lost, 0);
        assert!(report.restarts.is_empty());
        let log = Log::read(&report.log_path).expect("A's log");
        let generations: Vec<(u64, String)> = log
            .records
            .iter()
            .filter_map(|r| match r {
                Record::Trajectory(t) => Some((t.generation, t.spec.clone())),
                _ => None,
            })
            .collect();
        assert!(!generations.is_empty() && generations.iter().all(|(g, s)| *g == 1 && s == spec), "{generations:?}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}
