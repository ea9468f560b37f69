//! `pneuservo experiment friction` and `pneuservo identify friction` as a user runs them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use pneuservo_process_tests::{bin_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(300);

// `pneuservo` starts the other service binaries from its own directory, so it runs from the
// directory where they are all built (not from the package's own CARGO_BIN_EXE).
fn pneuservo(args: &[&str]) -> Output {
    Command::new(bin_dir().join("pneuservo")).args(args).output().expect("pneuservo runs")
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pneuservo-identify-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn logs_in(dir: &Path, count: usize) -> Vec<PathBuf> {
    let mut logs: Vec<PathBuf> = std::fs::read_dir(dir).expect("log dir").map(|e| e.expect("entry").path()).filter(|p| p.extension().is_some_and(|e| e == "pnlog")).collect();
    logs.sort();
    assert_eq!(logs.len(), count, "{logs:?}");
    logs
}

fn only_log(dir: &Path) -> PathBuf {
    logs_in(dir, 1).remove(0)
}

const TRUTH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../deploy/friction-truth.toml");

#[test]
fn experiment_then_identify_writes_a_section_the_config_accepts() {
    with_watchdog(WATCHDOG, experiment_then_identify);
}

fn experiment_then_identify() {
    let dir = temp_dir("ok");
    let logs = dir.join("runs");
    let domain = format!("idcli{}", std::process::id());
    // The whole cycle: two stages, two logs.
    let o = pneuservo(&["experiment", "friction", "--lockstep", "--quiet", "--sensors", "rig", "--config", TRUTH, "--log", s(&logs), "--domain", &domain]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("the whole cycle:") && out.contains("in lockstep") && out.contains("stage 2"), "{out}");
    let both = logs_in(&logs, 2);
    let (section, plot) = (dir.join("friction.toml"), dir.join("friction.png"));
    let o = pneuservo(&["identify", "friction", s(&both[0]), s(&both[1]), "--out", s(&section), "--plot", s(&plot)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    // Every parameter identified but σ1, which the runs cannot determine (kept, and said so).
    let kept: Vec<&str> = out.lines().filter(|l| l.contains("not determined by the runs: kept")).collect();
    assert!(out.contains("extend.static_force_n") && out.contains("break-away tests") && kept.len() == 1 && kept[0].starts_with("sigma1_n_s_per_m"), "{out}");
    let written = std::fs::read_to_string(&section).expect("section written");
    assert!(written.starts_with("# [friction] identified by `pneuservo identify friction` from"), "{written}");
    let config = pneuservo_core::config::Config::from_toml_str(&written).expect("a config");
    assert!((config.friction.extend.coulomb_force_n / 8.0 - 1.0).abs() < 0.1, "{:?}", config.friction);
    assert!((config.friction.extend.static_force_n / 40.0 - 1.0).abs() < 0.1, "{:?}", config.friction);
    assert!(std::fs::metadata(&plot).expect("plot written").len() > 10_000);
    // `--config` takes it as it is.
    let o = pneuservo(&["sim", "--config", s(&section), "--trajectory", "step:0.1", "--duration", "0.3", "--json"]);
    assert!(o.status.success(), "{}", text(&o).1);
    // And JSON names every parameter with its error and the config's value.
    let o = pneuservo(&["identify", "friction", s(&both[0]), s(&both[1]), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["friction"]["retract.viscous_n_s_per_m"]["determined"], true);
    assert_eq!(v["friction"]["extend.static_force_n"]["determined"], true);
    assert_eq!(v["breakaway_tests"].as_array().map(Vec::len), Some(2 * pneuservo_core::trajectory::breakaway_plan::DEFAULT_RATES_N_S.len()));
    assert_eq!(v["friction"]["sigma0_n_per_m"]["config"], 8000.0);
}

#[test]
fn bad_logs_say_what_is_missing_and_write_nothing() {
    with_watchdog(WATCHDOG, bad_logs);
}

fn bad_logs() {
    let dir = temp_dir("bad");
    let section = dir.join("friction.toml");
    let refused = |args: &[&str], says: &str| {
        let o = pneuservo(&[&["identify", "friction"], args, &["--out", s(&section)]].concat());
        let (_, err) = text(&o);
        assert!(!o.status.success() && err.contains(says), "{args:?}: {err}");
        assert!(!section.exists(), "{args:?}: wrote a section");
    };
    let o = pneuservo(&["experiment", "friction", "--lockstep", "--quiet", "--velocities", "0.1,-0.2"]);
    assert!(!o.status.success() && text(&o).1.contains("invalid --velocities: -0.2"), "{}", text(&o).1);
    let o = pneuservo(&["experiment", "friction", "--lockstep", "--quiet", "--rates", "2,0"]);
    assert!(!o.status.success() && text(&o).1.contains("invalid --rates: 0"), "{}", text(&o).1);
    let o = pneuservo(&["experiment", "friction", "--lockstep", "--quiet", "--to", "0.35"]);
    assert!(!o.status.success() && text(&o).1.contains("X1 = 0.35 m"), "{}", text(&o).1);
    let not_a_log = dir.join("notes.pnlog");
    std::fs::write(&not_a_log, "hello").expect("write");
    refused(&[s(&not_a_log)], "notes.pnlog");
    refused(&[s(&dir.join("missing.pnlog"))], "missing.pnlog");
    // A run of another experiment: a step has no break-away test.
    let logs = dir.join("runs");
    let domain = format!("idbad{}", std::process::id());
    let o = pneuservo(&["up", "--lockstep", "--trajectory", "step:0.1", "--duration", "0.5", "--log", s(&logs), "--domain", &domain]);
    assert!(o.status.success(), "{}", text(&o).1);
    let step_log = only_log(&logs);
    refused(&[s(&step_log)], "no force-controlled break-away tests");
    // Ramps without passes: no steady constant-velocity segment.
    let logs = dir.join("ramps");
    let o = pneuservo(&[
        "up", "--lockstep", "--sensors", "rig", "--config", TRUTH, "--controller", "mss", "--trajectory", "friction:0.05,0.25,1@0.4/45@32", "--log", s(&logs), "--domain", &format!("{domain}r"),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    refused(&[s(&only_log(&logs))], "0 steady constant-velocity segments, at least 3 needed");
    // A truncated experiment log: stage 1 cut within its passes, before the ramps.
    let logs = dir.join("runs2");
    let o = pneuservo(&[
        "up", "--lockstep", "--sensors", "rig", "--config", TRUTH, "--controller", "mss", "--trajectory", "friction:0.05,0.25,2@0.1,0.2,0.4/45@32", "--log", s(&logs), "--domain", &format!("{domain}b"),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let full = std::fs::read(only_log(&logs)).expect("log");
    let cut = dir.join("cut.pnlog");
    std::fs::write(&cut, &full[..full.len() / 3 + 7]).expect("write");
    refused(&[s(&cut)], "no force-controlled break-away tests");
    refused(&[s(&cut)], "truncated record");
}
