//! Process-level tests: the real service binaries, an isolated iceoryx2 domain per test.

use std::time::Duration;

use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::{Config, ControllerKind};
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::topics::lifecycle;
use pneuservo_interfaces::Role;
use pneuservo_launcher::{trace_csv, UpOptions, UpReport};
use pneuservo_logger::{Log, LogEnd, Record};
use pneuservo_process_tests::{bin_dir, domain, temp_dir, with_watchdog, Harness};

const WATCHDOG: Duration = Duration::from_secs(240);

fn config_toml(kind: ControllerKind) -> String {
    let kind = match kind {
        ControllerKind::Mss => "mss",
        ControllerKind::Lugre => "lugre",
    };
    format!("[controller]\nkind = \"{kind}\"\n")
}

fn lockstep_matches_offline(kind: ControllerKind, spec: &'static str, duration_s: f64, test: &'static str) {
    lockstep_matches_offline_with(kind, spec, duration_s, test, "");
}

/// The same with `extra` TOML appended to the config (e.g. a `[truth.sensors]` section).
fn lockstep_matches_offline_with(kind: ControllerKind, spec: &'static str, duration_s: f64, test: &'static str, extra: &'static str) {
    with_watchdog(WATCHDOG, move || {
        // The rig stand-in: noise, quantisation, valve lag and dead time, the Kalman estimator and
        // the auto design all take part, and must still give the same bits in both.
        let toml = format!("{}[sensors]\nprofile = \"rig\"\n{extra}", config_toml(kind));
        let config = Config::from_toml_str(&toml).expect("config");
        let params = Params::designed(&config).expect("params");
        let trajectory = Trajectory::parse(spec).expect("trajectory");
        let offline = simulate(&params, &trajectory, Some(duration_s)).expect("offline run");
        let expected = trace_csv(&offline.records.iter().map(|r| r.trace_row()).collect::<Vec<_>>());

        let dir = temp_dir(test);
        let mut opts = UpOptions::new(config, toml, trajectory);
        opts.duration_s = Some(duration_s);
        opts.lockstep = true;
        opts.log_dir = dir.clone();
        opts.domain = domain(test);
        opts.bin_dir = Some(bin_dir());
        let report = pneuservo_launcher::up(&opts).expect("up --lockstep");
        let csv = dir.join("run.csv");
        let export = pneuservo_launcher::log_export(&report.log_path, &csv).expect("log export");
        assert_eq!(export.end, LogEnd::Clean);
        assert_eq!(report.log.lost, 0, "lost log samples");
        assert_eq!(export.rows, offline.records.len());
        let got = std::fs::read_to_string(&csv).expect("csv");
        if got != expected {
            let line = got.lines().zip(expected.lines()).position(|(a, b)| a != b);
            panic!("lockstep CSV differs from the offline one (first differing line {line:?}, {} vs {} lines)", got.lines().count(), expected.lines().count());
        }
        assert_eq!(report.metrics, offline.metrics);
        // The services ran the design the launcher resolved once, and the log says which.
        let log = Log::read(&report.log_path).expect("log");
        assert_eq!(log.header.design, Some(params.design()));
        assert_eq!(log.header.params().expect("stored params"), params);
        let left = pneuservo_process_tests::leftovers(&opts.domain);
        assert!(left.is_empty(), "the set left iceoryx2 resources behind: {left:?}");
        eprintln!("{test}: {} cycles in {:.3} s = {:.0} cycles/s", report.cycles, report.wall_s, report.cycles as f64 / report.wall_s);
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn lockstep_is_byte_identical_to_the_offline_sim_mss() {
    lockstep_matches_offline(ControllerKind::Mss, "step:0.25", 1.0, "ls-mss");
}

#[test]
fn lockstep_is_byte_identical_to_the_offline_sim_lugre() {
    lockstep_matches_offline(ControllerKind::Lugre, "sine:0.15,0.1,0.5", 1.0, "ls-lugre");
}

/// The plant service simulates `[truth.sensors]` (a slower, later valve than the model's) as the
/// offline sim does.
#[test]
fn lockstep_is_byte_identical_with_a_plant_whose_valves_differ_from_the_model() {
    let extra = "[truth.sensors]\nvalve_time_constant_s = 0.006\nvalve_dead_time_s = 0.00232\nposition_noise_m = 4e-5\n";
    lockstep_matches_offline_with(ControllerKind::Lugre, "sine:0.15,0.1,0.5", 1.0, "ls-truth-sensors", extra);
}

#[test]
fn a_second_publisher_on_controller_command_is_refused() {
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("second-pub");
        let mut h = Harness::new(&domain("second-pub"), &dir, "");
        h.spawn(Role::Controller, &[]);
        h.wait_ready(&[Role::Controller], Duration::from_secs(60));
        let out = std::process::Command::new(bin_dir().join(Role::Controller.binary()))
            .arg("--config")
            .arg(&h.config_path)
            .arg("--domain")
            .arg(&h.domain)
            .output()
            .expect("run a second controller");
        assert!(!out.status.success(), "the second controller must not start");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("pneuservo/controller/command") && stderr.contains("refused"), "{stderr}");
        let statuses = h.stop(&[Role::Controller]);
        assert!(statuses.iter().all(|(_, s)| s.success()), "{statuses:?}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_killed_controller_sends_the_plant_to_the_safe_state_in_time() {
    with_watchdog(WATCHDOG, || {
        let max_missed = 5u64;
        let toml = format!("[controller]\nkind = \"mss\"\n[safety]\nmax_missed_cycles = {max_missed}\n[timing]\nperiod_us = 2000\n");
        let dir = temp_dir("kill-ctl");
        let log_path = dir.join("run.pnlog");
        let mut h = Harness::new(&domain("kill-ctl"), &dir, &toml);
        h.spawn(Role::Logger, &["--out", log_path.to_str().expect("utf8")]);
        h.spawn(Role::Estimator, &[]);
        h.spawn(Role::Observer, &[]);
        h.spawn(Role::Controller, &[]);
        h.spawn(Role::Plant, &[]);
        h.wait_ready(&[Role::Logger, Role::Estimator, Role::Observer, Role::Controller, Role::Plant], Duration::from_secs(60));
        h.start("step:0.1", 2_000_000);
        std::thread::sleep(Duration::from_millis(500));
        h.signal(Role::Controller, libc::SIGKILL);
        h.wait_event(lifecycle::SAFE_STATE, Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(100));
        let statuses = h.stop(&[Role::Plant, Role::Controller, Role::Observer, Role::Estimator, Role::Logger]);
        for (role, st) in &statuses {
            if *role != Role::Controller {
                assert!(st.success(), "{} {st}", role.name());
            }
        }
        let log = Log::read(&log_path).expect("log");
        let last_command = log.records.iter().filter_map(|r| if let Record::Command(c) = r { Some(c.header.seq) } else { None }).max().expect("some commands");
        let first_safe = log
            .records
            .iter()
            .filter_map(|r| if let Record::Status(s) = r { (s.in_safe_state() && s.header.seq > last_command).then_some(s.header.seq) } else { None })
            .min()
            .expect("the plant reached the safe state after the controller died");
        assert!(first_safe > last_command, "safe state {first_safe} before the last command {last_command}?");
        assert!(first_safe - last_command <= max_missed, "safe state at cycle {first_safe}, last command at {last_command}, max_missed_cycles {max_missed}");
        // From then on every cycle is in the safe state, and the measurements say so.
        let after: Vec<_> = log.records.iter().filter_map(|r| if let Record::Status(s) = r { (s.header.seq >= first_safe).then_some(s.in_safe_state()) } else { None }).collect();
        assert!(after.iter().all(|safe| *safe));
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_killed_logger_leaves_a_readable_log() {
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("kill-log");
        let log_path = dir.join("run.pnlog");
        let mut h = Harness::new(&domain("kill-log"), &dir, "[logger]\nflush_interval_ms = 20\n");
        h.spawn(Role::Logger, &["--out", log_path.to_str().expect("utf8")]);
        h.spawn(Role::Estimator, &[]);
        h.spawn(Role::Observer, &[]);
        h.spawn(Role::Controller, &["--lockstep"]);
        h.spawn(Role::Plant, &["--lockstep"]);
        h.wait_ready(&[Role::Logger, Role::Estimator, Role::Observer, Role::Controller, Role::Plant], Duration::from_secs(60));
        h.start("sine:0.15,0.1,0.5", 1_160_000);
        // Wait until the log has grown well past its header, then kill the logger mid-write.
        let start = std::time::Instant::now();
        while std::fs::metadata(&log_path).map_or(0, |m| m.len()) < 200_000 {
            assert!(start.elapsed() < Duration::from_secs(120), "the log does not grow");
            std::thread::sleep(Duration::from_millis(5));
        }
        h.signal(Role::Logger, libc::SIGKILL);
        let _ = h.stop(&[Role::Plant, Role::Controller, Role::Observer, Role::Estimator, Role::Logger]);
        let log = Log::read(&log_path).expect("the log stays readable");
        assert!(log.records.len() > 1000, "{} records", log.records.len());
        assert!(matches!(log.end, LogEnd::Clean | LogEnd::Truncated { .. }), "{:?}", log.end);
        assert!(log.logger_stats().is_none(), "a killed logger cannot have written its stats");
        let export = pneuservo_launcher::log_export(&log_path, &dir.join("run.csv")).expect("export a killed run");
        assert!(export.rows > 100);
        eprintln!("killed logger: {} records, end {:?}", log.records.len(), log.end);
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_broken_config_fails_fast_and_names_the_key() {
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("bad-config");
        for (text, key) in [("[rig]\nmass_kgg = 1.0\n", "mass_kgg"), ("[rig]\nmass_kg = -0.5\n", "rig.mass_kg"), ("[safety]\nmax_missed_cycles = 0\n", "safety.max_missed_cycles")] {
            let path = dir.join("bad.toml");
            std::fs::write(&path, text).expect("write");
            let err = pneuservo_launcher::load_config_file(&path).expect_err("rejected").to_string();
            assert!(err.contains(key), "{err}");
            for role in [Role::Plant, Role::Controller, Role::Logger] {
                let out = std::process::Command::new(bin_dir().join(role.binary()))
                    .arg("--config")
                    .arg(&path)
                    .arg("--domain")
                    .arg(domain("bad-config"))
                    .args(if role == Role::Logger { vec!["--out", "/nonexistent/x.pnlog"] } else { vec![] })
                    .output()
                    .expect("run");
                assert!(!out.status.success());
                let stderr = String::from_utf8_lossy(&out.stderr);
                assert!(stderr.contains(key), "{}: {stderr}", role.name());
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn the_daq_bridge_refuses_to_start_without_a_board() {
    let out = std::process::Command::new(bin_dir().join(Role::Daq.binary())).arg("--domain").arg(domain("daq")).output().expect("run daq");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no DAQ board configured"));
}

#[test]
fn a_second_command_changes_the_reference_of_a_running_set() {
    with_watchdog(WATCHDOG, || {
        let toml = "[controller]\nkind = \"lugre\"\n".to_string();
        let config = Config::from_toml_str(&toml).expect("config");
        let params = Params::designed(&config).expect("params");
        let dir = temp_dir("retarget");
        let mut opts = UpOptions::new(config, toml, Trajectory::parse("step:0.05").expect("trajectory"));
        opts.duration_s = Some(4.0);
        opts.log_dir = dir.clone();
        opts.domain = domain("retarget");
        opts.bin_dir = Some(bin_dir());
        let domain_name = opts.domain.clone();
        let running = std::thread::spawn(move || pneuservo_launcher::up(&opts));
        let new_reference = Trajectory::parse("step:0.2").expect("trajectory");
        // A generous lead: on a loaded machine a service can be off the CPU for tens of ms.
        let retarget = pneuservo_process_tests::retarget_when_up(&domain_name, &new_reference, params.period, Duration::from_millis(1000));
        assert_eq!(retarget.taken_by, [Role::Plant, Role::Estimator, Role::Observer, Role::Controller], "every follower takes the change");
        assert_eq!(retarget.generation, 2);
        let report = running.join().expect("up thread").expect("up");
        let log = Log::read(&report.log_path).expect("log");
        let references: Vec<(u64, f64)> =
            log.records.iter().filter_map(|r| if let Record::Trace(t) = r { Some((t.header.seq, t.x1d_m)) } else { None }).collect();
        assert!(references.iter().any(|&(k, x)| k < retarget.start_seq && x == 0.05), "the first reference ran");
        let after: Vec<f64> = references.iter().filter(|&&(k, _)| k >= retarget.start_seq).map(|&(_, x)| x).collect();
        assert!(!after.is_empty() && after.iter().all(|&x| x == 0.2), "the new reference applies from cycle {} on", retarget.start_seq);
        let _ = std::fs::remove_dir_all(&dir);
    });
}

/// Runs the set with `--viewer save=live.rrd`, turns its log into a second recording with
/// `log to-rrd`, and returns (report, live, to-rrd).
fn viewer_run(name: &str, lockstep: bool, duration_s: f64) -> (UpReport, pneuservo_viewer::rrd::RrdContents, pneuservo_viewer::rrd::RrdContents) {
    let mut config = Config::from_toml_str(&config_toml(ControllerKind::Lugre)).expect("config");
    // The simulated supply channel and the rig stand-in's bristle-state filter too, so that
    // every series of the viewer has data.
    config.sensors.supply_measured = Some(true);
    config.sensors.profile = pneuservo_core::config::SensorProfile::Rig;
    let toml = config.to_toml_string();
    let dir = temp_dir(name);
    let live_rrd = dir.join("live.rrd");
    let mut opts = UpOptions::new(config, toml, Trajectory::parse("sine:0.15,0.1,0.5").expect("trajectory"));
    opts.duration_s = Some(duration_s);
    opts.lockstep = lockstep;
    opts.log_dir = dir.clone();
    opts.domain = domain(name);
    opts.bin_dir = Some(bin_dir());
    opts.viewer = format!("save={}", live_rrd.display());
    let report = pneuservo_launcher::up(&opts).expect("up --viewer save=");
    assert_eq!(report.log.lost, 0);
    let from_log = dir.join("from-log.rrd");
    pneuservo_viewer::log_to_rrd(&report.log_path, &from_log, 1).expect("log to-rrd");
    let live = pneuservo_viewer::rrd::read_rrd(&live_rrd).expect("read the live recording");
    let offline = pneuservo_viewer::rrd::read_rrd(&from_log).expect("read the to-rrd recording");
    let _ = std::fs::remove_dir_all(&dir);
    (report, live, offline)
}

/// Both recordings have the same series, cycles and bits; except that the live one may lack, per
/// series, up to `may_lack` samples the log has (a stage stalled past the bridge's status lag).
fn assert_same_recordings(live: &pneuservo_viewer::rrd::RrdContents, offline: &pneuservo_viewer::rrd::RrdContents, may_lack: usize) {
    assert_eq!(live.series.keys().collect::<Vec<_>>(), offline.series.keys().collect::<Vec<_>>());
    for (path, l) in &live.series {
        let o = &offline.series[path];
        let in_log: std::collections::BTreeMap<i64, u64> = o.seq.iter().copied().zip(o.values.iter().map(|v| v.to_bits())).collect();
        for (seq, value) in l.seq.iter().zip(&l.values) {
            assert_eq!(in_log.get(seq), Some(&value.to_bits()), "{path} cycle {seq}: the live and the to-rrd recordings differ");
        }
        assert!(o.seq.len() - l.seq.len() <= may_lack, "{path}: the live recording lacks {} of {} samples", o.seq.len() - l.seq.len(), o.seq.len());
    }
    assert!(!live.views.is_empty() && live.views.len() == offline.views.len(), "both carry the blueprint");
    assert_eq!(live.events, [(0, "reference sine:0.15,0.1,0.5 from cycle 0 (generation 1)".to_owned())], "the reference as an event");
    assert_eq!(live.events, offline.events);
}

/// Real time: the bridge sends in the loop's idle time, a series after each cycle (the paced
/// path); the recording still holds every cycle the log holds.
#[test]
fn a_real_time_run_streams_to_rrd_and_to_rrd_of_its_log_holds_the_same_data() {
    with_watchdog(WATCHDOG, || {
        let (report, live, offline) = viewer_run("viewer-rt", false, 2.0);
        let cycles = report.cycles as usize;
        assert_eq!(cycles, 1724, "2 s of 1.16 ms cycles");
        // Every cycle has a measurement (published before the status), missed or not.
        let measured = live.series.get("position/measured").expect("position/measured");
        assert_eq!(measured.seq, (0..cycles as i64).collect::<Vec<_>>());
        // A sample can miss the live view only if its stage stalled past the status lag, which
        // makes the cycles after it miss their deadline.
        assert_same_recordings(&live, &offline, report.missed_cycles as usize);
    });
}

#[test]
fn a_lockstep_run_streams_to_rrd_and_to_rrd_of_its_log_holds_the_same_data() {
    with_watchdog(WATCHDOG, || {
        let (report, live, offline) = viewer_run("viewer", true, 1.0);
        let cycles = report.cycles as usize;
        assert_eq!(cycles, 862);
        let mut expected: Vec<&str> = pneuservo_viewer::SERIES.iter().map(|s| s.path).collect();
        expected.sort_unstable();
        assert_eq!(live.series.keys().map(String::as_str).collect::<Vec<_>>(), expected, "every series");
        for (path, l) in &live.series {
            assert_eq!(l.values.len(), cycles, "{path}: one sample per cycle");
        }
        assert_same_recordings(&live, &offline, 0);
    });
}
