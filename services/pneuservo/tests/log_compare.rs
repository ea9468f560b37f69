//! `pneuservo log compare` and `pneuservo log export --parquet` as a user runs them, on real
//! lockstep runs of the process set (each in its own iceoryx2 domain), one of them with its
//! trajectory changed while it runs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use arrow_array::{Array, Float64Array, UInt64Array};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use pneuservo_process_tests::{bin_dir, domain, temp_dir, with_watchdog};

const WATCHDOG: Duration = Duration::from_secs(400);
const SINE: &str = "sine:0.15,0.1,0.5";

// `pneuservo up` starts the service binaries from its own directory, so it runs from the
// directory where they are all built.
fn pneuservo(args: &[&str]) -> Output {
    Command::new(bin_dir().join("pneuservo")).args(args).output().expect("pneuservo runs")
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "exit {:?}: {}", o.status, String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A lockstep run of the 0.5 Hz sine: its log and what `up --json` reported.
#[derive(Debug)]
struct Run {
    log: PathBuf,
    up: serde_json::Value,
}

fn lockstep(controller: &str, duration_s: &str) -> Run {
    let dir = temp_dir(&format!("compare-{controller}"));
    let d = domain(&format!("cmp{controller}"));
    let up = ok(&pneuservo(&["up", "--lockstep", "--controller", controller, "--trajectory", SINE, "--duration", duration_s, "--log", s(&dir), "--domain", &d, "--json"]));
    let up: serde_json::Value = serde_json::from_str(&up).expect("up --json");
    Run { log: PathBuf::from(up["log"]["path"].as_str().expect("log path")), up }
}

/// An MSS and a LuGre run, made once for the tests of this file.
fn runs() -> &'static (Run, Run) {
    static RUNS: OnceLock<(Run, Run)> = OnceLock::new();
    RUNS.get_or_init(|| (lockstep("mss", "6"), lockstep("lugre", "60")))
}

#[test]
fn compare_prints_the_metrics_up_reported_for_each_run_and_plots_them() {
    with_watchdog(WATCHDOG, || {
        let (mss, lugre) = runs();
        let dir = temp_dir("compare-out");
        let png = dir.join("compare.png");
        let table = ok(&pneuservo(&["log", "compare", s(&mss.log), s(&lugre.log), "--plot", s(&png)]));
        let row = |label: &str| table.lines().find(|l| l.starts_with(label)).unwrap_or_else(|| panic!("no row {label} in\n{table}")).to_string();
        let stem = |r: &Run| r.log.file_stem().expect("stem").to_string_lossy().into_owned();
        assert!(row("run").contains(&stem(mss)) && row("run").contains(&stem(lugre)), "{table}");
        let controller_row = row("controller");
        let controllers: Vec<&str> = controller_row.split_whitespace().skip(1).collect();
        assert_eq!(controllers, ["mss", "lugre"], "{table}");
        for key in ["ss_peak_error_mm", "ss_rms_error_mm"] {
            let label = if key == "ss_peak_error_mm" { "ss peak error [mm]" } else { "ss RMS error [mm]" };
            for r in [mss, lugre] {
                let v = format!("{:.3}", r.up[key].as_f64().expect("number"));
                assert!(row(label).contains(&v), "{label}: {v} of up not in\n{table}");
            }
        }
        assert!(table.contains(&format!("wrote {}", png.display())), "{table}");
        let bytes = std::fs::read(&png).expect("the plot is written");
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 20_000, "not a drawn PNG: {} bytes", bytes.len());

        // JSON: the same figures as `up --json`, to the bit.
        let json = ok(&pneuservo(&["log", "compare", s(&mss.log), s(&lugre.log), "--json"]));
        let v: serde_json::Value = serde_json::from_str(&json).expect("one JSON object");
        for (i, r) in [mss, lugre].iter().enumerate() {
            let c = &v["runs"][i];
            for key in ["rise_time_s", "ss_peak_error_mm", "ss_rms_error_mm", "mean_abs_du_v", "saturated_fraction", "cycles", "missed_cycles"] {
                assert_eq!(c[key], r.up[key], "{key} of run {i}");
            }
            assert_eq!(c["lost"], r.up["log"]["lost"]);
            assert_eq!(c["lost"], 0);
            assert_eq!(c["trajectory"], SINE);
            assert_eq!(c["segments"].as_array().map(Vec::len), Some(0), "one trajectory: no segments");
        }
        assert_eq!((v["runs"][0]["controller"].as_str(), v["runs"][1]["controller"].as_str()), (Some("mss"), Some("lugre")));
        // What the paper claims, and this loop shows: the compensator wins.
        assert!(v["runs"][1]["ss_peak_error_mm"].as_f64() < v["runs"][0]["ss_peak_error_mm"].as_f64(), "{v}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn compare_refuses_a_run_given_twice_and_a_plot_that_is_not_a_png() {
    with_watchdog(WATCHDOG, || {
        let (mss, lugre) = runs();
        let other_spelling = mss.log.parent().expect("dir").join(".").join(mss.log.file_name().expect("name"));
        let o = pneuservo(&["log", "compare", s(&mss.log), s(&lugre.log), s(&other_spelling)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("given twice") && err.contains(s(&other_spelling)), "{err}");
        let o = pneuservo(&["log", "compare", s(&mss.log), "--plot", "/tmp/compare.svg"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(".png"), "{err}");
    });
}

/// `f64`s of a CSV field, bit for bit (`NaN` is the one NaN the export writes).
fn csv_float(field: &str) -> u64 {
    field.parse::<f64>().unwrap_or_else(|_| panic!("{field} is not a float")).to_bits()
}

#[test]
fn parquet_export_of_a_60_s_run_holds_the_csv_values_and_the_run_as_metadata() {
    with_watchdog(WATCHDOG, || {
        let (_, lugre) = runs();
        let dir = temp_dir("parquet");
        let (csv, pq) = (dir.join("run.csv"), dir.join("run.parquet"));
        let out = ok(&pneuservo(&["log", "export", s(&lugre.log), "--csv", s(&csv), "--parquet", s(&pq)]));
        assert!(out.contains(s(&csv)) && out.contains(s(&pq)), "{out}");
        let text = std::fs::read_to_string(&csv).expect("csv");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        let rows: Vec<Vec<u64>> = lines.map(|l| l.split(',').map(csv_float).collect()).collect();
        assert_eq!(rows.len() as u64, lugre.up["cycles"].as_u64().expect("cycles"), "a lockstep run has a row per cycle");

        let file = std::fs::File::open(&pq).expect("parquet written");
        let builder = ParquetRecordBatchReaderBuilder::try_new(file).expect("a parquet file");
        let schema = builder.schema().clone();
        let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        assert_eq!(names[0], "seq");
        assert_eq!(&names[1..], &header[..], "the CSV's columns, in its order");
        let kv = builder.metadata().file_metadata().key_value_metadata().cloned().unwrap_or_default();
        let meta = |key: &str| kv.iter().find(|k| k.key == key).and_then(|k| k.value.clone()).unwrap_or_else(|| panic!("no metadata {key}"));
        let mut seqs = Vec::new();
        let mut columns: Vec<Vec<u64>> = vec![Vec::new(); header.len()];
        for batch in builder.build().expect("reader") {
            let batch = batch.expect("batch");
            let seq = batch.column(0).as_any().downcast_ref::<UInt64Array>().expect("seq is UInt64");
            seqs.extend(seq.values().iter().copied());
            for (i, col) in columns.iter_mut().enumerate() {
                let c = batch.column(i + 1).as_any().downcast_ref::<Float64Array>().unwrap_or_else(|| panic!("{} is Float64", header[i]));
                assert_eq!(c.null_count(), 0);
                col.extend(c.values().iter().map(|v| v.to_bits()));
            }
        }
        assert_eq!(seqs, (0..rows.len() as u64).collect::<Vec<_>>());
        for (i, name) in header.iter().enumerate() {
            let from_csv: Vec<u64> = rows.iter().map(|r| r[i]).collect();
            assert!(columns[i] == from_csv, "column {name} differs from the CSV");
        }

        let config = pneuservo_core::config::Config::from_toml_str(&meta("pneuservo.config")).expect("the resolved config parses");
        assert_eq!(config.controller.kind, pneuservo_core::config::ControllerKind::Lugre);
        assert!(meta("pneuservo.config_logged").contains("lugre"));
        let events: serde_json::Value = serde_json::from_str(&meta("pneuservo.events")).expect("events JSON");
        assert_eq!(events[0]["kind"], "trajectory");
        assert_eq!((events[0]["spec"].as_str(), events[0]["start_seq"].as_u64()), (Some(SINE), Some(0)));
        let run: serde_json::Value = serde_json::from_str(&meta("pneuservo.run")).expect("run JSON");
        assert_eq!(run["rows"].as_u64(), Some(rows.len() as u64));
        assert_eq!(run["lost"], 0);

        // The log itself is never the output.
        let o = pneuservo(&["log", "export", s(&lugre.log), "--parquet", s(&lugre.log)]);
        assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("itself"), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(pneuservo_launcher::compare_runs(&[lugre.log.clone()]).is_ok(), "the log is intact");
        let _ = std::fs::remove_dir_all(&dir);
    });
}

#[test]
fn compare_measures_each_trajectory_of_a_run_that_changed_it_on_its_own() {
    with_watchdog(WATCHDOG, || {
        let dir = temp_dir("compare-segments");
        let d = domain("cmpseg");
        let up = Command::new(bin_dir().join("pneuservo"))
            .args(["up", "--lockstep", "--controller", "lugre", "--trajectory", "step:0.05", "--duration", "60", "--log", s(&dir), "--domain", &d, "--json"])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("up starts");
        // Retry until the set is up and answers. Lockstep runs at several thousand cycles/s, so
        // the new step starts 3 s of run time (2586 cycles) after the cycle the set reported,
        // well before the 60 s run ends.
        let started = Instant::now();
        loop {
            let o = pneuservo(&["trajectory", "--domain", &d, "--lead-ms", "3000", "step:0.2"]);
            if o.status.success() {
                break;
            }
            assert!(started.elapsed() < Duration::from_secs(60), "the running set never answered: {}", String::from_utf8_lossy(&o.stderr));
            std::thread::sleep(Duration::from_millis(100));
        }
        let up = up.wait_with_output().expect("up ends");
        let up: serde_json::Value = serde_json::from_str(&ok(&up)).expect("up --json");
        let log = up["log"]["path"].as_str().expect("log path").to_string();
        let v: serde_json::Value = serde_json::from_str(&ok(&pneuservo(&["log", "compare", &log, "--json"]))).expect("JSON");
        let run = &v["runs"][0];
        // The whole run against the trajectory in force at its end, as `up` reported it.
        assert_eq!(run["ss_peak_error_mm"], up["ss_peak_error_mm"]);
        let segments = run["segments"].as_array().expect("segments");
        assert_eq!(segments.len(), 2, "{run}");
        assert_eq!((segments[0]["trajectory"].as_str(), segments[1]["trajectory"].as_str()), (Some("step:0.05"), Some("step:0.2")));
        assert_eq!(segments[0]["to_s"], segments[1]["from_s"]);
        assert!(segments[1]["start_seq"].as_u64() > Some(0));
        // Each trajectory against itself: each step is reached and held (MSS + LuGre holds a
        // step to well under a millimetre with ideal sensors).
        for segment in segments {
            assert!(segment["rise_time_s"].as_f64().is_some_and(|r| r > 0.0 && r < 1.0), "{segment}");
            assert!(segment["ss_peak_error_mm"].as_f64().is_some_and(|e| e < 1.0), "{segment}");
        }
        assert_eq!(segments[0]["cycles"].as_u64().zip(segments[1]["cycles"].as_u64()).map(|(a, b)| a + b), up["cycles"].as_u64());
        assert!(run["ss_peak_error_mm"].as_f64().is_some_and(|e| e < 1.0), "{run}");
        let table = ok(&pneuservo(&["log", "compare", &log]));
        assert!(table.contains("step:0.2") && table.contains(" #2"), "{table}");
        let _ = std::fs::remove_dir_all(&dir);
    });
}
