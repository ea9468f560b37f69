//! The DAQ bridge against the simulated boards, loaded through the same libloading path as the
//! hardware's libraries, in real time: the whole set with `--plant daq`, each fault, and each
//! start-up refusal.

use std::process::Command;
use std::time::{Duration, Instant};

use pneuservo_core::config::Config;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::samples::Watchdog;
use pneuservo_interfaces::topics::lifecycle;
use pneuservo_interfaces::Role;
use pneuservo_launcher::{PlantKind, UpOptions};
use pneuservo_logger::{Log, LogEnd};
use pneuservo_process_tests::{bin_dir, domain, repo_root, sim_board_library, temp_dir, with_watchdog, Harness};

const WATCHDOG: Duration = Duration::from_secs(240);

/// The example config of `board` (`deploy/examples/sim-BOARD.toml`) with the board library of
/// this build and `overrides` (`--set` syntax).
fn example_config(board: &str, overrides: &[&str]) -> Config {
    let path = repo_root().join(format!("deploy/examples/sim-{board}.toml"));
    let (config, _) = pneuservo_launcher::load_config_file(&path).expect("the example config loads");
    let library = sim_board_library(if board == "comedi" { "comedi" } else { "daqnavi" });
    let mut sets = vec![format!("daq.library=\"{}\"", library.display())];
    sets.extend(overrides.iter().map(|s| s.to_string()));
    config.with_overrides(&sets).expect("overrides")
}

/// The tracking runs one at a time: each wants the CPU in real time.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn tracks(board: &'static str, name: &'static str) {
    with_watchdog(WATCHDOG, move || {
        let _one_at_a_time = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let dir = temp_dir(name);
        let config = example_config(board, &[]);
        let toml = config.to_toml_string();
        let mut opts = UpOptions::new(config, toml, Trajectory::parse("sine:0.15,0.1,0.5").expect("trajectory"));
        opts.plant = PlantKind::Daq;
        opts.duration_s = Some(6.0);
        opts.log_dir = dir.clone();
        opts.domain = domain(name);
        opts.bin_dir = Some(bin_dir());
        let params = pneuservo_core::config::params::Params::designed(&opts.config).expect("params");
        let report = pneuservo_launcher::up(&opts).expect("up --plant daq");
        eprintln!("{name}: {}", report.to_json());
        assert_eq!(report.log.lost, 0, "lost log samples");
        assert!(report.log.clean);
        // The offline simulation of the same config: the same core functions, the board's converter
        // span (params), an ideal clock. RMS, not the peak: one burst of missed cycles on a loaded
        // machine makes one large excursion.
        let sim = pneuservo_core::simulation::closed_loop::simulate(&params, &opts.trajectory, opts.duration_s).expect("sim");
        let (rms_mm, sim_rms_mm) = (report.metrics.ss_rms_error_m * 1e3, sim.metrics.ss_rms_error_m * 1e3);
        let missed = report.missed_cycles as f64 / report.cycles.max(1) as f64;
        eprintln!("{name}: steady-state RMS {rms_mm:.3} mm, sim {sim_rms_mm:.3} mm, missed {:.2} % of cycles", missed * 100.0);
        // Given the CPU (under 1 % missed cycles) the board run is near the simulation's;
        // on a machine that starves the loop (tens of % missed) only that it stays near the
        // reference.
        if missed < 0.05 {
            assert!(rms_mm < 10.0, "steady-state RMS error {rms_mm} mm: it does not track");
        }
        if missed < 0.01 {
            // Wide enough for one burst of late wake-ups in these 6 s (25 missed cycles made a
            // 5 mm excursion, RMS 0.74 mm against 0.19 mm); a wrong channel map or converter model
            // is off by far more. The 30 s runs of docs/boards.md measure the 20 % figure.
            assert!(rms_mm < 3.0 * sim_rms_mm + 0.5, "steady-state RMS {rms_mm} mm against the simulation's {sim_rms_mm} mm");
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn up_plant_daq_tracks_against_the_simulated_comedi_board() {
    tracks("comedi", "daq-comedi");
}

#[test]
fn up_plant_daq_tracks_against_the_simulated_usb4711a() {
    tracks("usb4711a", "daq-usb4711a");
}

#[test]
fn daqnavi_a_read_error_mid_run_ends_it_with_safe_valves_and_the_boards_text() {
    fault("usb4711a", "dn-read-error", "[fault]\nkind = \"read_error\"\nafter_s = 1.0\n", &["InstantAiCtrl_ReadAny", "ErrorDeviceIoTimeOut", "valves are in the safe state"]);
}

#[test]
fn daqnavi_a_missing_device_is_named() {
    refused_on("usb4711a", "dn-nodev", &["daq.device=\"USB-4704,BID#0\""], &["USB-4704,BID#0", "ErrorDeviceNotExist"]);
}

/// The set piece by piece, ready: the logger writing `log_path`, the chain, and the DAQ bridge
/// for `cycles` cycles on the simulated board `sim_board_path` configures (its stderr captured).
fn board_chain(name: &str, dir: &std::path::Path, config: &Config, log_path: &std::path::Path, cycles: u32, sim_board_path: &std::path::Path) -> Harness {
    let mut h = Harness::new(&domain(name), dir, &config.to_toml_string());
    h.spawn(Role::Logger, &["--out", log_path.to_str().expect("utf8")]);
    h.spawn(Role::Estimator, &[]);
    h.spawn(Role::Observer, &[]);
    h.spawn(Role::Controller, &[]);
    h.spawn_captured(Role::Daq, &["--cycles", &cycles.to_string()], &[("PNEUSERVO_SIM_BOARD", sim_board_path)]);
    h.wait_ready(&[Role::Logger, Role::Estimator, Role::Observer, Role::Controller, Role::Daq], Duration::from_secs(60));
    h
}

/// Runs the set piece by piece with a fault injected by the simulated board's config and checks:
/// the DAQ bridge exits non-zero with `expect` in its stderr, the log is clean and its last
/// cycle has the valves in the safe state.
fn fault(board: &'static str, name: &'static str, sim_board: &'static str, expect: &'static [&'static str]) {
    with_watchdog(WATCHDOG, move || {
        let dir = temp_dir(name);
        let config = example_config(board, &["safety.max_missed_cycles=20"]);
        let sim_board_path = dir.join("sim-board.toml");
        std::fs::write(&sim_board_path, sim_board).expect("write the simulated board's config");
        let log_path = dir.join("run.pnlog");
        // 3 s of cycles; the faults start after 1 s.
        let mut h = board_chain(name, &dir, &config, &log_path, 2586, &sim_board_path);
        h.start("step:0.1", 1_160_000);
        h.wait_event(lifecycle::SAFE_STATE, Duration::from_secs(60));
        // A fatal fault ends the DAQ bridge by itself; a held one at the end of its cycles.
        let out = h.finish(Role::Daq, Duration::from_secs(10));
        let statuses = h.stop(&[Role::Controller, Role::Observer, Role::Estimator, Role::Logger]);
        assert!(statuses.iter().all(|(_, s)| s.success()), "{statuses:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "the DAQ bridge should fail: {stderr}");
        for e in expect {
            assert!(stderr.contains(e), "stderr should contain `{e}`: {stderr}");
        }
        let log = Log::read(&log_path).expect("a readable log");
        assert_eq!(log.end, LogEnd::Clean, "the log ends cleanly");
        let rows = pneuservo_launcher::run_rows(&log).expect("rows");
        let last = rows.statuses.last().expect("statuses");
        assert_eq!(last.watchdog(), Ok(Watchdog::SafeState), "the last cycle has the valves safe: {last:?}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

/// A rig with a supply transducer on AI3 and a supply of 7 bar where the model says 5: the DAQ
/// bridge reads it every cycle, the estimator passes it on and the law's p̂_s is within its band
/// of it from the first cycle (the estimate alone starts at the model's 5 bar).
#[test]
fn a_supply_channel_is_read_every_cycle_and_the_law_runs_on_it() {
    with_watchdog(WATCHDOG, move || {
        let name = "daq-supply";
        let dir = temp_dir(name);
        let mut config = example_config("comedi", &[]);
        config.daq.supply = Some(pneuservo_core::config::daq::ChannelConfig { subdevice: None, channel: 3, range_v: [-10.0, 10.0], gain: 1.0e5, offset: 1.0e5 });
        let plant_path = dir.join("plant.toml");
        std::fs::write(&plant_path, "[sensors]\nprofile = \"rig\"\n\n[truth.rig]\nsupply_pressure_pa = 700000.0\n").expect("write the plant's config");
        let sim_board_path = dir.join("sim-board.toml");
        std::fs::write(&sim_board_path, format!("config = \"{}\"\n", plant_path.display())).expect("write the simulated board's config");
        let log_path = dir.join("run.pnlog");
        let mut h = board_chain(name, &dir, &config, &log_path, 1724, &sim_board_path);
        h.start("sine:0.15,0.05,0.5", 1_160_000);
        let out = h.finish(Role::Daq, Duration::from_secs(30));
        let statuses = h.stop(&[Role::Controller, Role::Observer, Role::Estimator, Role::Logger]);
        assert!(statuses.iter().all(|(_, s)| s.success()), "{statuses:?}");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let log = Log::read(&log_path).expect("a readable log");
        let mut supplies = std::collections::HashMap::new();
        let (mut measured, mut traced) = (0, 0);
        for r in &log.records {
            match r {
                pneuservo_logger::Record::Measurement(m) => {
                    // 7 bar through a 12-bit ±10 V input at 1 bar/V: within a few codes.
                    assert!((m.supply_pa - 7.0e5).abs() < 3_000.0, "seq {}: supply {} Pa", m.header.seq, m.supply_pa);
                    measured += 1;
                }
                pneuservo_logger::Record::State(s) => {
                    supplies.insert(s.header.seq, s.supply_pa);
                }
                pneuservo_logger::Record::Trace(t) => {
                    if let Some(&supply_pa) = supplies.get(&t.header.seq) {
                        let band = pneuservo_core::control::supply_estimate::MEASURED_BAND;
                        assert!((t.supply_hat_pa / supply_pa - 1.0).abs() <= band + 1e-9, "seq {}: p̂_s {} Pa, measured {supply_pa} Pa", t.header.seq, t.supply_hat_pa);
                        traced += 1;
                    }
                }
                _ => {}
            }
        }
        assert!(measured > 1_000 && traced > 1_000, "{measured} measurements, {traced} traces with their state");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn a_read_error_mid_run_ends_it_with_safe_valves_and_the_boards_text() {
    fault("comedi", "daq-read-error", "[fault]\nkind = \"read_error\"\nafter_s = 1.0\n", &["comedi_data_read", "Input/output error", "valves are in the safe state"]);
}

#[test]
fn a_board_vanishing_mid_run_ends_it_with_the_boards_text() {
    fault("comedi", "daq-vanish", "[fault]\nkind = \"vanish\"\nafter_s = 1.0\n", &["No such device", "could not be set safe"]);
}

#[test]
fn a_stuck_sensor_holds_the_valves_safe() {
    fault("comedi", "daq-stuck", "[fault]\nkind = \"stuck\"\nafter_s = 1.0\nchannel = 1\nstuck_v = 10.0\n", &["daq.p1", "stuck or disconnected"]);
}

/// Starts the DAQ bridge with the example config and `overrides`, expecting it to refuse at once
/// with all of `expect` in its stderr.
fn refused(name: &'static str, overrides: &'static [&'static str], expect: &'static [&'static str]) {
    refused_on("comedi", name, overrides, expect);
}

fn refused_on(board: &'static str, name: &'static str, overrides: &'static [&'static str], expect: &'static [&'static str]) {
    with_watchdog(WATCHDOG, move || {
        let dir = temp_dir(name);
        let config_path = dir.join("config.toml");
        std::fs::write(&config_path, example_config(board, overrides).to_toml_string()).expect("config");
        let started = Instant::now();
        let out = Command::new(bin_dir().join(Role::Daq.binary())).arg("--config").arg(&config_path).arg("--domain").arg(domain(name)).output().expect("run daq");
        let stderr = String::from_utf8_lossy(&out.stderr);
        eprintln!("{name}: refused after {:.3} s: {stderr}", started.elapsed().as_secs_f64());
        assert!(!out.status.success(), "it must refuse");
        for e in expect {
            assert!(stderr.contains(e), "stderr should contain `{e}`: {stderr}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn without_libcomedi_up_plant_daq_names_the_library_and_its_package() {
    refused("daq-nolib", &["daq.library=\"libcomedi.so.0\""], &["libcomedi.so.0", "libcomedi0", "comedi backend"]);
}

#[test]
fn a_missing_device_is_named() {
    refused("daq-nodev", &["daq.device=\"/dev/comedi7\""], &["/dev/comedi7", "No such file or directory"]);
}

#[test]
fn a_channel_or_range_the_board_lacks_names_the_key() {
    refused("daq-badch", &["daq.p2.channel=16"], &["daq.p2.channel = 16: ", "channels 0 to 15"]);
    refused("daq-badrange", &["daq.valve1.range_v=[0.0, 2.0]"], &["daq.valve1.range_v", "[0, 5], [0, 10]"]);
}

/// `pneuservo rig check` against a simulated board whose `channel` is stuck at 10 V from the
/// start: its table names the channel with a RAIL flag and the check fails.
fn rig_check_flags_a_stuck_channel(board: &'static str, name: &'static str) {
    with_watchdog(WATCHDOG, move || {
        let dir = temp_dir(name);
        let config_path = dir.join("config.toml");
        // comedi: through one comedi_do_insnlist per cycle (the tracking and fault tests use comedi_data_read).
        let overrides: &[&str] = if board == "comedi" { &["daq.comedi_insnlist=true"] } else { &[] };
        std::fs::write(&config_path, example_config(board, overrides).to_toml_string()).expect("config");
        let run = |sim_board: &str, json: bool| {
            let sim_board_path = dir.join("sim-board.toml");
            std::fs::write(&sim_board_path, sim_board).expect("sim board config");
            let mut cmd = Command::new(bin_dir().join("pneuservo"));
            cmd.arg("rig").arg("check").arg("--config").arg(&config_path).arg("--seconds").arg("1").env("PNEUSERVO_SIM_BOARD", &sim_board_path);
            if json {
                cmd.arg("--json");
            }
            cmd.output().expect("run pneuservo rig check")
        };
        let healthy = run("", true);
        let text = String::from_utf8_lossy(&healthy.stdout);
        let report: serde_json::Value = serde_json::from_str(&text).expect("one JSON object");
        let flags: Vec<String> = report["channels"].as_array().expect("channels").iter().flat_map(|c| c["flags"].as_array().cloned().unwrap_or_default()).map(|f| f.to_string()).collect();
        assert!(!flags.iter().any(|f| f.contains("rail")), "a healthy board has no rail: {text}");
        // The timer is a warning only: a loaded machine's late wake-ups do not fail the wiring.
        assert!(healthy.status.success() && report["wiring_ok"] == true, "a healthy board passes whatever the timer says: {text}");
        assert!(report["timer_ok"].is_boolean(), "{text}");
        let stuck = run("[fault]\nkind = \"stuck\"\nafter_s = 0.0\nchannel = 1\nstuck_v = 10.0\n", false);
        let table = String::from_utf8_lossy(&stuck.stdout);
        eprintln!("{table}");
        assert!(!stuck.status.success(), "a stuck channel fails the check");
        let p1 = table.lines().find(|l| l.starts_with("daq.p1")).expect("a row for daq.p1");
        assert!(p1.contains("RAIL"), "daq.p1 is flagged: {p1}");
        assert!(table.contains("timer at 1160 µs"), "{table}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn rig_check_flags_a_stuck_channel_on_the_simulated_comedi_board() {
    rig_check_flags_a_stuck_channel("comedi", "rig-comedi");
}

#[test]
fn rig_check_flags_a_stuck_channel_on_the_simulated_usb4711a() {
    rig_check_flags_a_stuck_channel("usb4711a", "rig-usb4711a");
}
