//! What a user bringing up a rig meets first: the shipped config is stable, an unstable design
//! is refused where it would reach a valve, and the config files a user layers are accepted.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn pneuservo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pneuservo")).args(args).output().expect("pneuservo runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("not one JSON object ({e}): {}", String::from_utf8_lossy(&o.stdout)))
}

fn repo(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(path).display().to_string()
}

fn temp_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pneuservo-bring-up-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

#[test]
fn the_shipped_rig_config_is_stable_and_tracks_a_small_sine() {
    let rig = repo("deploy/pneuservo.toml");
    let o = pneuservo(&["design", "--config", &rig, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let d = json(&o);
    assert_eq!(d["stable"], true, "{d}");
    assert!(d["max_pole_radius"].as_f64().expect("number") < 1.0, "{d}");
    // The bring-up's first closed loop: 10 mm amplitude at 0.1 Hz on the rig stand-in, as a mean
    // over 6 noise seeds (one seed's peak varies by ±25 %).
    let o = pneuservo(&["sim", "--config", &rig, "--sensors", "rig", "--trajectory", "sine:0.15,0.01,0.1", "--seeds", "6", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = json(&o);
    let (peak, saturated) = (m["ss_peak_error_mm_mean"].as_f64().expect("number"), m["saturated_fraction_max"].as_f64().expect("number"));
    assert!(peak <= 2.0 && saturated < 0.05, "peak {peak} mm, {:.1} % saturated", saturated * 100.0);
    let o = pneuservo(&["config", "check", &rig]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("valid; design stable"), "{}", String::from_utf8_lossy(&o.stdout));
}

#[test]
fn an_unstable_design_is_refused_where_it_would_reach_a_valve() {
    let o = pneuservo(&["design", "--profile", "tuned", "--sensors", "rig"]);
    assert!(!o.status.success(), "design exits non-zero on an unstable design");
    assert!(String::from_utf8_lossy(&o.stdout).contains("verdict      UNSTABLE"), "the report is still printed");

    let tuned = temp_file("tuned.toml", "[controller]\nprofile = \"tuned\"\n[sensors]\nprofile = \"rig\"\n");
    let tuned = tuned.to_str().expect("utf-8 path");
    let o = pneuservo(&["config", "check", tuned]);
    assert!(!o.status.success(), "config check refuses an unstable design");
    assert!(stderr(&o).contains("--allow-unstable") && stderr(&o).contains("UNSTABLE"), "{}", stderr(&o));
    let o = pneuservo(&["config", "check", tuned, "--allow-unstable"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("design UNSTABLE"));

    // On the rig it is refused before any process starts (no board is needed to see it).
    let o = pneuservo(&["up", "--plant", "daq", "--config", tuned, "--domain", &format!("bring_up_{}", std::process::id()), "--log", &std::env::temp_dir().display().to_string()]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("refusing to run it on the rig") && e.contains("--allow-unstable"), "{e}");
}

#[test]
fn config_check_warns_of_implausible_values() {
    let slip = temp_file("slip.toml", "[rig]\nstroke_m = 300.0\ntemperature_k = 22.0\narea1_m2 = 4.12e-4\narea2_m2 = 4.9e-4\n");
    let o = pneuservo(&["config", "check", slip.to_str().expect("utf-8 path"), "--set", "plant.initial_position_m=0.0"]);
    let e = stderr(&o);
    for key in ["rig.stroke_m = 300", "rig.temperature_k = 22", "rig.area2_m2 = 0.00049"] {
        assert!(e.contains(&format!("warning: {key}")), "no warning for {key}: {e}");
    }
}

#[test]
fn config_files_layer_and_a_partial_section_keeps_the_rest() {
    let rig = temp_file("rig.toml", "[rig]\nmass_kg = 0.8\n[sensors]\nprofile = \"rig\"\n");
    let friction = temp_file("friction.toml", "[friction.extend]\nstatic_force_n = 28.0\n");
    let (rig, friction) = (rig.to_str().expect("utf-8 path"), friction.to_str().expect("utf-8 path"));
    let o = pneuservo(&["config", "check", friction]);
    assert!(o.status.success(), "a partial [friction] section is valid: {}", stderr(&o));
    let resolved = String::from_utf8_lossy(&o.stdout).into_owned();
    let config = pneuservo_core::config::Config::from_toml_str(&resolved[resolved.find("\n\n").expect("the resolved config")..]).expect("parses");
    assert_eq!(config.friction.extend.static_force_n, 28.0);
    assert_eq!(config.friction.extend.coulomb_force_n, pneuservo_core::config::Config::default().friction.extend.coulomb_force_n);

    let run = |configs: &[&str]| -> serde_json::Value {
        let mut args = vec!["sim", "--trajectory", "sine:0.15,0.05,0.5", "--json"];
        for c in configs {
            args.extend(["--config", c]);
        }
        let o = pneuservo(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        json(&o)
    };
    let layered = run(&[rig, friction]);
    let merged = temp_file("merged.toml", "[rig]\nmass_kg = 0.8\n[sensors]\nprofile = \"rig\"\n[friction.extend]\nstatic_force_n = 28.0\n");
    let by_hand = run(&[merged.to_str().expect("utf-8 path")]);
    assert_eq!(layered["ss_rms_error_mm"], by_hand["ss_rms_error_mm"], "two files are the one merged by hand");
    assert_ne!(layered["ss_rms_error_mm"], run(&[rig])["ss_rms_error_mm"], "the second file counts");

    let bad = temp_file("bad.toml", "[friction.extend]\nstatic_forc_n = 28.0\n");
    let o = pneuservo(&["sim", "--config", rig, "--config", bad.to_str().expect("utf-8 path")]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("bad.toml") && stderr(&o).contains("static_forc_n"), "{}", stderr(&o));
}
