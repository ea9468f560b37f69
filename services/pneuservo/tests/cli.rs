//! The `pneuservo` binary as a user runs it: outputs, files and error messages.

use std::path::PathBuf;
use std::process::{Command, Output};

fn pneuservo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pneuservo")).args(args).output().expect("pneuservo runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pneuservo-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn write_config(name: &str, text: &str) -> PathBuf {
    let path = temp_dir(name).join("pneuservo.toml");
    std::fs::write(&path, text).expect("write config");
    path
}

#[test]
fn config_default_prints_a_complete_valid_config() {
    let o = pneuservo(&["config", "default"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).expect("utf-8");
    let parsed = pneuservo_core::config::Config::from_toml_str(&text).expect("parses");
    assert_eq!(parsed, pneuservo_core::config::Config::default());
    assert!(text.contains("mass_kg = 0.5") && text.contains("# tau_z_per_s"));
    let path = write_config("default", &text);
    let o = pneuservo(&["config", "check", path.to_str().expect("utf-8 path")]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn sim_json_has_the_documented_keys() {
    let o = pneuservo(&["sim", "--controller", "lugre", "--trajectory", "sine:0.15,0.1,0.5", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    for key in ["rise_time_s", "ss_peak_error_mm", "ss_rms_error_mm", "mean_abs_du_v", "saturated_fraction", "cycles", "wall_s", "supply_hat_final_pa", "mass_hat_final_kg", "friction_scale_hat_final"] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert!(v["rise_time_s"].is_null(), "sines have no rise time");
    assert_eq!(v["cycles"], 5172, "6 s of 1.16 ms cycles");
    assert!(v["ss_peak_error_mm"].as_f64().expect("number") < 1.0);

    let o = pneuservo(&["sim", "--controller", "mss", "--trajectory", "step:0.25", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert!(v["rise_time_s"].as_f64().expect("a step rises") > 0.0);
}

#[test]
fn sim_csv_has_one_row_per_cycle_and_the_documented_columns() {
    let dir = temp_dir("csv");
    let csv = dir.join("run.csv");
    let o = pneuservo(&["sim", "--trajectory", "step:0.1", "--duration", "0.5", "--period-us", "1000", "--csv", csv.to_str().expect("utf-8")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).expect("csv written");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    for col in ["t_s", "x_ref_m", "x_m", "v_m_s", "p1_pa", "p2_pa", "u_v", "friction_hat_n", "x_true_m", "v_true_m_s", "friction_true_n"] {
        assert!(header.contains(&col), "missing column {col}");
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 500);
    let second: Vec<f64> = rows[1].split(',').map(|f| f.parse().expect("float")).collect();
    assert_eq!(second[0], 0.001, "t = k Ts");
    assert_eq!(second[1], 0.1, "x_ref");
}

#[test]
fn rig_sensors_default_to_kalman_with_auto_and_to_the_differentiator_with_tuned() {
    let o = pneuservo(&["sim", "--sensors", "rig", "--trajectory", "step:0.1", "--duration", "0.2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("kalman estimator"));
    let o = pneuservo(&["sim", "--sensors", "rig", "--profile", "tuned", "--trajectory", "step:0.1", "--duration", "0.2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("differentiator estimator"));
}

#[test]
fn design_says_yes_to_the_default_and_no_to_tuned_on_the_rig() {
    let json = |args: &[&str]| -> serde_json::Value {
        let o = pneuservo(args);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice(&o.stdout).expect("one JSON object")
    };
    let auto = json(&["design", "--sensors", "rig", "--json"]);
    assert_eq!(auto["stable"], true, "{auto}");
    assert!(auto["max_pole_radius"].as_f64().expect("number") < 1.0);
    for key in ["tau1_m_s", "tau2_n", "tau3_n_per_s", "tau_z_per_s"] {
        assert!(auto["gains"][key].as_f64().expect("number") > 0.0, "{key}: {auto}");
    }
    assert_eq!(auto["positions"].as_array().expect("list").len(), 10);
    let o = pneuservo(&["design", "--sensors", "rig", "--profile", "tuned", "--json"]);
    assert!(!o.status.success(), "an unstable design exits non-zero");
    assert!(stderr(&o).contains("UNSTABLE"), "{}", stderr(&o));
    let tuned: serde_json::Value = serde_json::from_slice(&o.stdout).expect("the report still printed, one JSON object");
    assert_eq!(tuned["stable"], false, "{tuned}");
    assert!(tuned["max_pole_radius"].as_f64().expect("number") > 1.0);
    assert!(tuned["max_loop_gain"].as_f64().expect("number") > 2.0);
    let sim = json(&["sim", "--sensors", "rig", "--trajectory", "step:0.1", "--duration", "0.2", "--json"]);
    assert_eq!(sim["gains"]["tau1_m_s"], auto["gains"]["tau1_m_s"], "sim --json shows the designed gains");
    // The box figures: the fast modes' margin moves with the loop's speed, the box is judged, and a
    // box no loop of this kind can hold is named with its worst vertex.
    assert_eq!(auto["box_stable"], true, "the default box, held: {auto}");
    let fast = auto["fast_pole_radius"].as_f64().expect("number");
    assert!(fast < 1.0 && fast < auto["max_pole_radius"].as_f64().expect("number"), "{auto}");
    for key in ["box_stable", "box_max_pole_radius", "box_fast_pole_radius", "box_plants", "box_worst_vertex", "box_given_up"] {
        assert!(auto.get(key).is_some(), "missing {key}: {auto}");
    }
    // Without the mass estimate: with it the filter and the law follow the mass, and ×100 is no
    // longer the worst vertex.
    let heavy = json(&["design", "--sensors", "rig", "--json", "--set", "design.uncertainty.mass_scale_max=100", "--set", "controller.adapt_mass=false"]);
    assert_eq!(heavy["box_stable"], false, "{heavy}");
    assert_eq!(heavy["box_worst_vertex"]["mass_scale"], 100.0, "{heavy}");
    let gave_up = heavy["box_given_up"].as_array().expect("list");
    assert!(gave_up.iter().any(|l| l.as_str().is_some_and(|l| l.starts_with("mass above"))), "{heavy}");
}

#[test]
fn bad_input_fails_and_names_what_was_wrong() {
    let unknown = write_config("unknown", "[rig]\nmass_kgg = 0.5\n");
    let negative = write_config("negative", "[rig]\nmass_kg = -0.5\n");
    let nan = write_config("nan", "[friction]\nsigma0_n_per_m = nan\n");
    let volt = write_config("volt", "[controller]\nu_limit_v = 6.0\n");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["sim".into(), "--config".into(), unknown.display().to_string()], "mass_kgg"),
        (vec!["sim".into(), "--config".into(), negative.display().to_string()], "rig.mass_kg"),
        (vec!["sim".into(), "--config".into(), nan.display().to_string()], "friction.sigma0_n_per_m"),
        (vec!["sim".into(), "--config".into(), volt.display().to_string()], "controller.u_limit_v"),
        (vec!["sim".into(), "--config".into(), "/nonexistent/pneuservo.toml".into()], "/nonexistent/pneuservo.toml"),
        (vec!["sim".into(), "--period-us".into(), "0".into()], "timing.period_us"),
        (vec!["sim".into(), "--trajectory".into(), "step:0.4".into()], "outside [0, 0.3]"),
        (vec!["sim".into(), "--trajectory".into(), "ramp:0.1".into()], "unknown kind `ramp`"),
        (vec!["sim".into(), "--duration".into(), "-1".into()], "--duration"),
        (vec!["sim".into(), "--controller".into(), "pid".into()], "pid"),
        (vec!["sim".into(), "--sensors".into(), "rig".into(), "--estimator".into(), "measured".into()], "estimator.kind"),
        (vec!["up".into(), "--config".into(), negative.display().to_string()], "rig.mass_kg"),
        (vec!["up".into(), "--config".into(), unknown.display().to_string()], "mass_kgg"),
        (vec!["up".into(), "--trajectory".into(), "sine:0.15,0.2,0.5".into()], "outside [0, 0.3]"),
        (vec!["log".into(), "export".into(), "/nonexistent/run.pnlog".into(), "--csv".into(), "/tmp/x.csv".into()], "/nonexistent/run.pnlog"),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = pneuservo(&args);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(stderr(&o).contains(needle), "{args:?}: stderr does not name `{needle}`: {}", stderr(&o));
        assert!(o.stdout.is_empty(), "{args:?}: nothing on stdout on error");
    }
}

#[test]
fn reproduce_writes_the_report_and_figures() {
    let dir = temp_dir("reproduce");
    let o = pneuservo(&["reproduce", "--out", dir.to_str().expect("utf-8")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = std::fs::read_to_string(dir.join("report.md")).expect("report written");
    for needle in ["## Tuned gains, ideal sensors", "## Where the paper's literal gains fail", "## Amplitude sweep", "## Frequency sweep", "0.26 / 0.5", "4.8 / 8.4"] {
        assert!(report.contains(needle), "report lacks {needle}");
    }
    assert!(report.contains("MSS + LuGre has the lower steady-state peak error in every scenario"));
    for fig in ["fig3_step.png", "fig4_steps.png", "fig5_sine_0.1hz.png", "fig6_sine_0.5hz.png", "fig7_sine_1hz.png", "fig13_amplitude.png", "fig14_frequency.png", "fig_paper_gains.png"] {
        let bytes = std::fs::read(dir.join(fig)).unwrap_or_else(|e| panic!("{fig}: {e}"));
        assert!(bytes.starts_with(b"\x89PNG"), "{fig} is a PNG");
        assert!(report.contains(fig), "report links {fig}");
    }
}

/// The metrics of `sim --json` without the wall time, for comparing runs.
fn sim_metrics(args: &[&str]) -> serde_json::Value {
    let o = pneuservo(&[&["sim", "--json"], args].concat());
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    v.as_object_mut().expect("an object").remove("wall_s");
    v
}

#[test]
fn set_and_truth_reach_the_plant_and_not_the_controller() {
    let run = ["--trajectory", "step:0.1", "--duration", "1"];
    let model = sim_metrics(&run);
    let heavy = sim_metrics(&[&run[..], &["--set", "truth.rig.mass_kg=1.0"]].concat());
    assert_ne!(heavy, model, "a plant twice as heavy gives other metrics");
    // The same plant from a [truth] section in the file.
    let file = write_config("truth", "[truth.rig]\nmass_kg = 1.0\n");
    let from_file = sim_metrics(&[&run[..], &["--config", file.to_str().expect("utf-8")]].concat());
    assert_eq!(from_file, heavy, "--set truth.rig.mass_kg and [truth.rig] mass_kg are the same plant");
    // The controller keeps the model: the trace's true position differs, the first cycles'
    // commands (from the same measured initial state and the model's gains) do not.
    let dir = temp_dir("truth-csv");
    let (a, b) = (dir.join("model.csv"), dir.join("heavy.csv"));
    for (csv, extra) in [(&a, &[][..]), (&b, &["--set", "truth.rig.mass_kg=1.0"][..])] {
        let o = pneuservo(&[&["sim"], &run[..], &["--csv", csv.to_str().expect("utf-8")], extra].concat());
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let column = |path: &PathBuf, name: &str| -> Vec<f64> {
        let text = std::fs::read_to_string(path).expect("csv written");
        let mut lines = text.lines();
        let i = lines.next().expect("header").split(',').position(|c| c == name).expect("column");
        lines.map(|l| l.split(',').nth(i).expect("field").parse().expect("float")).collect()
    };
    let (xa, xb) = (column(&a, "x_true_m"), column(&b, "x_true_m"));
    let max_diff = xa.iter().zip(&xb).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    assert!(max_diff > 1e-4, "the heavier plant moves differently: {max_diff}");
    assert_eq!(column(&a, "u_v")[0], column(&b, "u_v")[0], "same controller, same first command");
}

#[test]
fn set_is_applied_after_the_file_and_the_flags() {
    let run = ["--trajectory", "step:0.1", "--duration", "0.5"];
    let lugre = sim_metrics(&[&run[..], &["--controller", "lugre"]].concat());
    let mss = sim_metrics(&[&run[..], &["--controller", "mss"]].concat());
    assert_ne!(lugre, mss);
    assert_eq!(sim_metrics(&[&run[..], &["--controller", "mss", "--set", "controller.kind=lugre"]].concat()), lugre, "--set beats the flag");
    let file = write_config("kind", "[controller]\nkind = \"mss\"\n");
    let file = file.to_str().expect("utf-8");
    assert_eq!(sim_metrics(&[&run[..], &["--config", file]].concat()), mss);
    assert_eq!(sim_metrics(&[&run[..], &["--config", file, "--set", "controller.kind=\"lugre\""]].concat()), lugre, "--set beats the file");
    // Repeatable, the last one wins; an unset Option key can be set.
    assert_eq!(sim_metrics(&[&run[..], &["--set", "controller.kind=mss", "--set", "controller.kind=lugre"]].concat()), lugre);
    let lagged = sim_metrics(&[&run[..], &["--set", "sensors.valve_time_constant_s=0.005", "--set", "observer.tau_z_per_s=20"]].concat());
    assert_ne!(lagged, lugre);
}

#[test]
fn config_check_shows_the_overrides() {
    let file = write_config("check-set", "[rig]\nmass_kg = 0.6\n");
    let o = pneuservo(&["config", "check", file.to_str().expect("utf-8"), "--set", "truth.rig.mass_kg=1.0", "--set", "sensors.profile=rig"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).expect("utf-8");
    let resolved = text.split_once("\n\n").map(|(_, t)| t).expect("the resolved config after a blank line");
    let c = pneuservo_core::config::Config::from_toml_str(resolved).expect("the resolved config parses");
    assert_eq!((c.rig.mass_kg, c.truth.rig.mass_kg), (0.6, Some(1.0)));
    assert_eq!(c.sensors.profile, pneuservo_core::config::SensorProfile::Rig);
}

#[test]
fn bad_set_arguments_fail_and_name_the_key() {
    let file = write_config("check-bad-set", "");
    let file = file.to_str().expect("utf-8");
    let out = temp_dir("reproduce-bad-set");
    let out = out.to_str().expect("utf-8");
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (vec!["sim", "--set", "rig.mass_kgg=1"], &["invalid --set rig.mass_kgg=1", "unknown key `mass_kgg`", "`mass_kg`"]),
        (vec!["sim", "--set", "rig.mass_kg=abc"], &["invalid --set rig.mass_kg=abc", "expected a number"]),
        (vec!["sim", "--set", "foo"], &["invalid --set foo: expected KEY=VALUE"]),
        (vec!["sim", "--set", "controller.kind=pid"], &["controller.kind=pid", "`mss`"]),
        (vec!["sim", "--set", "rig.mass_kg=-1"], &["invalid config: rig.mass_kg = -1: must be > 0"]),
        (vec!["sim", "--set", "truth.rig.mass_kg=-1"], &["invalid config: truth.rig.mass_kg = -1: must be > 0"]),
        (vec!["sim", "--set", "truth.friction.extend.static_force_n=1"], &["truth.friction.extend.static_force_n"]),
        (vec!["up", "--set", "rig.mass_kgg=1"], &["rig.mass_kgg"]),
        (vec!["reproduce", "--out", out, "--set", "rig.mass_kgg=1"], &["rig.mass_kgg"]),
        (vec!["reproduce", "--out", out, "--set", "truth.rig.mass_kg=0"], &["truth.rig.mass_kg = 0"]),
        (vec!["config", "check", file, "--set", "truth.rig.stroke_m=-0.3"], &["truth.rig.stroke_m"]),
        (vec!["trajectory", "step:0.1", "--set", "timing.period_us=0"], &["timing.period_us"]),
    ];
    for (args, needles) in cases {
        let o = pneuservo(&args);
        assert!(!o.status.success(), "{args:?} should fail");
        for needle in needles {
            assert!(stderr(&o).contains(needle), "{args:?}: stderr does not say `{needle}`: {}", stderr(&o));
        }
        assert!(o.stdout.is_empty(), "{args:?}: nothing on stdout on error");
    }
}

#[test]
fn tune_writes_a_fragment_that_config_accepts_and_prints_both_worst_errors() {
    let dir = temp_dir("tune");
    let out = dir.join("tuned.toml");
    let o = pneuservo(&[
        "tune",
        "--model-only",
        "--scenarios",
        "step:0.1=0.5",
        "--evaluations",
        "3",
        "--json",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    for key in ["default_worst_mm", "tuned_worst_mm", "evaluations", "default", "tuned"] {
        assert!(json.get(key).is_some(), "no `{key}` in {json}");
    }
    assert_eq!(json["evaluations"], 3, "--evaluations 3 evaluates 3 shapes: {json}");
    let default_mm = json["default_worst_mm"].as_f64().expect("a number");
    let tuned_mm = json["tuned_worst_mm"].as_f64().expect("a number");
    assert!(default_mm.is_finite() && tuned_mm.is_finite() && default_mm > 0.0, "{default_mm} {tuned_mm}");
    let o = pneuservo(&["config", "check", out.to_str().expect("utf-8 path")]);
    assert!(o.status.success(), "the fragment is not a valid config: {}", stderr(&o));
    let never = dir.join("never.toml");
    let o = pneuservo(&["tune", "--scenarios", "wave:1=2", "--out", never.to_str().expect("utf-8 path")]);
    assert!(!o.status.success() && stderr(&o).contains("wave:1"), "{}", stderr(&o));
    assert!(!never.exists(), "a refused tune wrote its fragment");
}

#[test]
fn a_run_log_is_never_written_over() {
    let dir = temp_dir("overwrite");
    let run = dir.join("RUN.pnlog");
    let content = b"pneuservo run log stand-in: the refusal comes before any read".to_vec();
    std::fs::write(&run, &content).expect("write");
    std::os::unix::fs::symlink(&run, dir.join("link.pnlog")).expect("symlink");
    let run_s = run.display().to_string();
    let names = [run_s.clone(), format!("{}/./RUN.pnlog", dir.display()), dir.join("link.pnlog").display().to_string()];
    for output in &names {
        for args in [vec!["log", "export", run_s.as_str(), "--csv", output.as_str()], vec!["log", "to-rrd", run_s.as_str(), output.as_str()]] {
            let o = pneuservo(&args);
            assert!(!o.status.success(), "{args:?} must refuse");
            assert!(stderr(&o).contains("it is the input"), "{args:?}: {}", stderr(&o));
            assert_eq!(std::fs::read(&run).expect("read"), content, "{args:?} changed the log");
        }
    }
    // The same log twice would count its segments twice.
    let o = pneuservo(&["identify", "friction", &run_s, &names[1]]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("given a second time"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_short_run_says_it_has_no_steady_state() {
    let short = sim_metrics(&["--trajectory", "sine:0.15,0.1,0.1", "--duration", "20"]);
    assert_eq!(short["steady_state_valid"], false, "{short}");
    assert!(short["steady_state_warning"].as_str().is_some_and(|w| w.contains("30.000 s")), "{short}");
    let full = sim_metrics(&["--trajectory", "sine:0.15,0.1,0.5", "--duration", "6"]);
    assert_eq!((full["steady_state_valid"].clone(), full["steady_state_warning"].clone()), (serde_json::Value::Bool(true), serde_json::Value::Null));
    let o = pneuservo(&["sim", "--trajectory", "step:0.1", "--duration", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("warning          not a steady state"));
}

#[test]
fn errors_are_said_once_without_colour_and_a_closed_pipe_is_quiet() {
    let o = pneuservo(&["sim", "--period-us", "0"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert_eq!(err.matches("timing.period_us").count(), 1, "said more than once: {err}");
    assert!(!err.contains('\u{1b}'), "colour codes in piped stderr: {err:?}");
    let o = pneuservo(&["log", "export", "--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("runs/*.pnlog"));
    // A reader that stops early (`| head`): no "Broken pipe" error.
    let mut child = Command::new(env!("CARGO_BIN_EXE_pneuservo"))
        .args(["config", "default"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("wait");
    assert!(o.status.success() && o.stderr.is_empty(), "{:?}: {}", o.status, stderr(&o));
}

#[test]
fn up_checks_the_recording_path_before_it_starts_and_notes_a_new_log_dir() {
    let dir = temp_dir("save-path");
    let logs = dir.join("logs");
    let o = pneuservo(&["up", "--viewer", "save=/nonexistent/dir/live.rrd", "--log", logs.to_str().expect("utf-8"), "--domain", "cli-save-path"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("--viewer save=/nonexistent/dir/live.rrd") && !err.contains("backtrace"), "{err}");
    assert!(!logs.exists(), "no run, no log directory: {err}");
    // `--plant daq` without a board fails after the note, before anything is made.
    let o = pneuservo(&["up", "--plant", "daq", "--log", logs.to_str().expect("utf-8"), "--domain", "cli-save-path"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains(&format!("the log directory {} does not exist: creating it", logs.display())), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sim_seeds_prints_mean_min_max_over_the_noise_seeds() {
    let run = ["sim", "--sensors", "rig", "--trajectory", "step:0.1", "--duration", "1.5"];
    let o = pneuservo(&[&run[..], &["--seeds", "3", "--json"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["seeds"], 3);
    assert_eq!(v["first_seed"], 1);
    for key in ["rise_time_s", "ss_peak_error_mm", "ss_rms_error_mm", "mean_abs_du_v", "saturated_fraction", "cycles", "wall_s"] {
        for suffix in ["mean", "min", "max"] {
            assert!(v[format!("{key}_{suffix}")].is_number(), "missing {key}_{suffix} in {v}");
        }
    }
    // The runs are the single runs of seeds 1, 2 and 3: their peaks' mean, min and max.
    let peaks: Vec<f64> = (1..=3)
        .map(|seed| {
            let o = pneuservo(&[&run[..], &["--json", "--set", &format!("sensors.seed={seed}")]].concat());
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
            v["ss_peak_error_mm"].as_f64().expect("a number")
        })
        .collect();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    assert!(peaks.iter().any(|&p| p != peaks[0]), "the noise seeds give different runs: {peaks:?}");
    assert!(close(v["ss_peak_error_mm_mean"].as_f64().expect("number"), peaks.iter().sum::<f64>() / 3.0), "{v} vs {peaks:?}");
    assert!(close(v["ss_peak_error_mm_min"].as_f64().expect("number"), peaks.iter().copied().fold(f64::INFINITY, f64::min)));
    assert!(close(v["ss_peak_error_mm_max"].as_f64().expect("number"), peaks.iter().copied().fold(0.0, f64::max)));

    let o = pneuservo(&[&run[..], &["--seeds", "2"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("noise seeds 1 to 2") && text.contains("mean") && text.contains("ss peak error"), "{text}");
    let o = pneuservo(&[&run[..], &["--seeds", "0"]].concat());
    assert!(!o.status.success(), "zero seeds is refused");
}
