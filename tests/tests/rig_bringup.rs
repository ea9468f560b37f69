//! Bringing a rig up, against the simulated boards: `rig check --move` finds the valve polarity
//! (and a reversed position sensor), a channel map with two channels on one board channel is
//! refused everywhere it is loaded, errors name the key and where the value came from, and the
//! DAQ bridge has the valves in the safe state from the first sample after the board opens.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use pneuservo_interfaces::topics::lifecycle;
use pneuservo_interfaces::Role;
use pneuservo_process_tests::{bin_dir, domain, repo_root, sim_board_library, temp_dir, with_watchdog, Harness};

const WATCHDOG: Duration = Duration::from_secs(240);

/// The rig checks and bridge runs one at a time: each paces its reads in real time.
static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `deploy/examples/sim-BOARD.toml` with this build's board library and `overrides`, written to
/// `dir/config.toml`.
fn example_config(dir: &Path, board: &str, overrides: &[&str]) -> PathBuf {
    let path = repo_root().join(format!("deploy/examples/sim-{board}.toml"));
    let (config, _) = pneuservo_launcher::load_config_file(&path).expect("the example config loads");
    let library = sim_board_library(if board == "comedi" { "comedi" } else { "daqnavi" });
    let mut sets = vec![format!("daq.library=\"{}\"", library.display())];
    sets.extend(overrides.iter().map(|s| s.to_string()));
    let out = dir.join("config.toml");
    std::fs::write(&out, config.with_overrides(&sets).expect("overrides").to_toml_string()).expect("write config");
    out
}

fn pneuservo(args: &[&str], config: &Path, sim_board: Option<&Path>) -> Output {
    let mut cmd = Command::new(bin_dir().join("pneuservo"));
    cmd.args(args).arg("--config").arg(config).env("NO_COLOR", "1");
    match sim_board {
        Some(p) => cmd.env("PNEUSERVO_SIM_BOARD", p),
        None => cmd.env_remove("PNEUSERVO_SIM_BOARD"),
    };
    cmd.output().expect("run pneuservo")
}

/// `rig check --move --json` with `sets`: the exit status and the report.
fn rig_check_move(config: &Path, sets: &[&str]) -> (bool, serde_json::Value) {
    let mut args = vec!["rig", "check", "--move", "--json", "--seconds", "1"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let out = pneuservo(&args, config, None);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("one JSON object ({e}): {stdout} {}", String::from_utf8_lossy(&out.stderr)));
    (out.status.success(), report)
}

fn polarity_on(board: &'static str, name: &'static str) {
    with_watchdog(WATCHDOG, move || {
        let _one_at_a_time = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let dir = temp_dir(name);
        let config = example_config(&dir, board, &[]);
        let (ok, report) = rig_check_move(&config, &[]);
        let p = &report["polarity"];
        eprintln!("{name} correct: {p}");
        assert_eq!(p["verdict"], "ok", "a correctly wired board: {report}");
        assert!(ok && report["wiring_ok"] == true, "the check passes: {report}");
        let extend = p["extend_motion_m"].as_f64().expect("extend motion");
        let retract = p["retract_motion_m"].as_f64().expect("retract motion");
        assert!(extend > 0.0 && retract < 0.0, "extend moves out, retract in: {p}");
        // Bounded motion: a few millimetres per pulse, not a run to the stop.
        for q in p["pulses"].as_array().expect("pulses") {
            assert!(q["motion_m"].as_f64().expect("motion").abs() < 0.05, "a pulse moved too far: {q}");
        }
        // The same board with the position sensor read the wrong way round: it starts at the end
        // stop x = 0, which reads as the far end 0.3 m.
        let (ok, report) = rig_check_move(&config, &["daq.position.gain=-0.03", "daq.position.offset=0.3"]);
        let p = &report["polarity"];
        eprintln!("{name} reversed: {p}");
        assert_eq!(p["verdict"], "reversed", "a reversed position sensor: {report}");
        assert!(!ok && report["wiring_ok"] == false, "a reversed sensor fails the check: {report}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn rig_check_move_finds_the_polarity_and_a_reversed_sensor_on_the_simulated_comedi_board() {
    polarity_on("comedi", "pol-comedi");
}

#[test]
fn rig_check_move_finds_the_polarity_and_a_reversed_sensor_on_the_simulated_usb4711a() {
    polarity_on("usb4711a", "pol-usb4711a");
}

#[test]
fn two_channels_on_one_board_channel_are_refused_by_every_command_that_loads_the_config() {
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("dup-channels");
        let config = example_config(&dir, "comedi", &[]);
        let cases: [(&str, &[&str]); 2] = [
            ("daq.valve2.channel=0", &["daq.valve2.channel = 0", "daq.valve1.channel", "analog output channel 0"]),
            ("daq.p1.channel=0", &["daq.p1.channel = 0", "daq.position.channel", "analog input channel 0"]),
        ];
        for (set, needles) in cases {
            let file = config.to_str().expect("utf-8");
            for args in [
                vec!["rig", "check", "--config", file, "--seconds", "0.2", "--set", set],
                vec!["config", "check", file, "--set", set],
                vec!["up", "--plant", "daq", "--config", file, "--duration", "1", "--viewer", "off", "--set", set],
            ] {
                let out = Command::new(bin_dir().join("pneuservo")).args(&args).env_remove("PNEUSERVO_SIM_BOARD").output().expect("run pneuservo");
                let stderr = String::from_utf8_lossy(&out.stderr);
                assert!(!out.status.success(), "{args:?} must refuse");
                for n in needles {
                    assert!(stderr.contains(n), "{args:?}: stderr should contain `{n}`: {stderr}");
                }
            }
        }
        // The DAQ bridge itself, started as its systemd unit starts it.
        let bad = example_config(&dir, "comedi", &["daq.valve2.channel=0"]);
        let out = Command::new(bin_dir().join(Role::Daq.binary())).arg("--config").arg(&bad).arg("--domain").arg(domain("dup-channels")).output().expect("run daq");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains("daq.valve2.channel = 0") && stderr.contains("daq.valve1.channel"), "{stderr}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn channel_and_range_errors_name_the_key_the_value_what_is_allowed_and_where_it_came_from() {
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("rig-errors");
        let config = example_config(&dir, "comedi", &[]);
        let out = pneuservo(&["rig", "check", "--seconds", "0.2", "--set", "daq.position.channel=99"], &config, None);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{stderr}");
        assert!(stderr.contains("daq.position.channel = 99: ") && stderr.contains("allowed: 0 to 15"), "{stderr}");
        assert!(!stderr.contains(": = "), "{stderr}");
        let out = pneuservo(&["rig", "check", "--seconds", "0.2", "--set", "daq.position.range_v=[10.0,-10.0]"], &config, None);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{stderr}");
        assert!(stderr.contains("--set daq.position.range_v=[10.0,-10.0]") && stderr.contains("finite min < max"), "{stderr}");
        assert!(!stderr.contains("config file"), "the value came from --set, not the file: {stderr}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

/// One line of the simulated board's io log: `t_ns op channel volts AO0 AO1`.
#[derive(Debug)]
struct IoLine {
    op: String,
    channel: u32,
    volts: f64,
    outputs: [f64; 2],
}

fn io_log(path: &Path) -> Vec<IoLine> {
    let text = std::fs::read_to_string(path).expect("the board's io log");
    text.lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f.len(), 6, "io log line: {l}");
            let num = |s: &str| s.parse::<f64>().unwrap_or_else(|e| panic!("{s}: {e} in {l}"));
            IoLine { op: f[1].to_string(), channel: f[2].parse().expect("channel"), volts: num(f[3]), outputs: [num(f[4]), num(f[5])] }
        })
        .collect()
}

/// Runs the DAQ bridge on the simulated comedi board, whose outputs power up at 5 V / 0 V (a full
/// extend), with `safety.safe_state = "venting"` and `chain` (the other stages, or none), for
/// `cycles` after a trajectory starts; returns the board's io log.
fn bridge_io(name: &'static str, with_chain: bool, cycles: &str) -> Vec<IoLine> {
    let dir = temp_dir(name);
    let config = example_config(&dir, "comedi", &["safety.safe_state=\"venting\""]);
    let io_log_path = dir.join("board-io.log");
    let sim_board = dir.join("sim-board.toml");
    std::fs::write(&sim_board, format!("power_on_v = [5.0, 0.0]\nio_log = \"{}\"\n", io_log_path.display())).expect("sim board config");
    let mut h = Harness::new(&domain(name), &dir, &std::fs::read_to_string(&config).expect("config"));
    let mut roles = vec![Role::Daq];
    if with_chain {
        for r in [Role::Estimator, Role::Observer, Role::Controller] {
            h.spawn(r, &[]);
            roles.push(r);
        }
    }
    h.spawn_captured(Role::Daq, &["--cycles", cycles], &[("PNEUSERVO_SIM_BOARD", &sim_board)]);
    h.wait_ready(&roles, Duration::from_secs(60));
    // Idle before the trajectory: the outputs must already be safe.
    std::thread::sleep(Duration::from_millis(300));
    h.start("step:0.1", 1_160_000);
    h.wait_event(lifecycle::CLOCK_FINISHED, Duration::from_secs(60));
    h.stop(&[Role::Daq, Role::Controller, Role::Observer, Role::Estimator]);
    let lines = io_log(&io_log_path);
    let _ = std::fs::remove_dir_all(&dir);
    lines
}

fn is_safe(v: f64) -> bool {
    v.abs() < 0.01
}

#[test]
fn the_daq_bridge_holds_the_valves_safe_from_the_first_sample_until_the_first_command() {
    with_watchdog(WATCHDOG, || {
        let _one_at_a_time = REAL_TIME.lock().unwrap_or_else(|e| e.into_inner());
        // No controller: no command ever comes, so every cycle (the first ones held, the rest in
        // the safe state) must find the outputs safe.
        let lines = bridge_io("safe-nocmd", false, "300");
        assert_eq!((lines[0].op.as_str(), lines[0].outputs), ("open", [5.0, 0.0]), "the board powers up extending: {:?}", lines[0]);
        let first_read = lines.iter().position(|l| l.op == "read").expect("the bridge sampled");
        let safe_writes = lines[..first_read].iter().filter(|l| l.op == "write" && is_safe(l.volts)).map(|l| l.channel).collect::<Vec<_>>();
        assert!(safe_writes.contains(&0) && safe_writes.contains(&1), "both valves written safe before the first sample: {:?}", &lines[..first_read]);
        let reads = lines.iter().filter(|l| l.op == "read").count();
        assert!(reads >= 3 * 300, "every cycle sampled: {reads} reads");
        for l in &lines[first_read..] {
            assert!(l.outputs.iter().all(|v| is_safe(*v)), "without a command the outputs stay safe: {l:?}");
        }
        // With the chain: safe up to the first command, which then reaches the outputs.
        let lines = bridge_io("safe-cmd", true, "600");
        let first_read = lines.iter().position(|l| l.op == "read").expect("the bridge sampled");
        let first_command = lines.iter().position(|l| l.op == "write" && !is_safe(l.volts)).expect("the controller's commands reached the board");
        assert!(first_command > first_read, "a command before the first sample: {:?}", &lines[..first_command + 1]);
        for l in &lines[1..first_command] {
            assert!(l.outputs.iter().all(|v| is_safe(*v)), "before the first command the outputs are safe: {l:?}");
        }
    });
}
