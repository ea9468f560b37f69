//! `pneuservo sim --viewer ...` in this process (the sim command starts no other): the recording
//! it writes holds every series of the run, sample for sample, and a bad `--viewer` value is
//! refused with the value and what is allowed.

use clap::Parser as _;
use pneuservo::cli::{Cli, Command};
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_viewer::rrd::read_rrd;
use pneuservo_viewer::{ViewerCycle, SERIES};

fn sim(args: &[&str]) -> anyhow::Result<String> {
    let cli = Cli::try_parse_from([&["pneuservo", "sim"], args].concat())?;
    let mut out = Vec::new();
    pneuservo::run(cli, &mut out)?;
    Ok(String::from_utf8(out)?)
}

/// The table without the line that changes from run to run (wall time).
fn without_wall(text: &str) -> Vec<&str> {
    text.lines().filter(|l| !l.trim_start().starts_with("wall")).collect()
}

#[test]
fn sim_viewer_save_writes_every_series_of_the_run_to_the_file() {
    let dir = std::env::temp_dir().join(format!("pneuservo-sim-viewer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("run.rrd");
    let run_args = ["--trajectory", "sine:0.15,0.05,2", "--duration", "0.6", "--sensors", "rig"];
    let save = format!("save={}", file.display());
    let text = sim(&[&run_args[..], &["--viewer", &save]].concat()).expect("sim --viewer save=FILE");
    assert!(text.contains(&format!("viewer           saving the recording to {}", file.display())), "{text}");

    // The same model as the command resolved, simulated again: what the file must hold.
    let Command::Sim(args) = Cli::try_parse_from([&["pneuservo", "sim"], &run_args[..]].concat()).expect("parses").command else {
        panic!("not sim")
    };
    let model = pneuservo::model::resolve(&args.model).expect("model");
    let run = simulate(&model.params, &model.trajectory, Some(model.duration_s)).expect("simulate");
    let cycles: Vec<ViewerCycle> = run.records.iter().map(|r| ViewerCycle::from_record(r, model.params.period.ns)).collect();
    assert!(text.contains(&format!(": {} cycles", cycles.len())), "{text}");

    let contents = read_rrd(&file).expect("the recording reads back");
    assert_eq!(contents.rows_without_timelines, 0);
    assert_eq!(contents.events.len(), 1, "the reference as the run's one event");
    assert!(contents.events[0].1.contains("sine:0.15,0.05,2"), "{:?}", contents.events);
    let mut shown = 0;
    for series in SERIES {
        let expected: Vec<(i64, f64)> =
            cycles.iter().map(|c| (c.seq as i64, (series.value)(c))).filter(|(_, v)| v.is_finite()).collect();
        match contents.series.get(series.path) {
            None => assert!(expected.is_empty(), "{} missing from the file", series.path),
            Some(data) => {
                shown += 1;
                let stored: Vec<(i64, f64)> = data.seq.iter().copied().zip(data.values.iter().copied()).collect();
                assert_eq!(stored, expected, "{}", series.path);
                assert!(contents.series_names.contains_key(series.path), "{}: styled", series.path);
            }
        }
    }
    assert_eq!(shown, contents.series.len(), "no series beyond the viewer's");
    assert!(shown >= 18, "every series an offline run has (all but the latency): {shown}");

    // The metrics are the run's, with or without the viewer.
    let plain = sim(&run_args).expect("sim");
    let with_viewer: Vec<&str> = without_wall(&text).into_iter().filter(|l| !l.trim_start().starts_with("viewer")).collect();
    assert_eq!(with_viewer, without_wall(&plain));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sim_viewer_off_shows_nothing_and_prints_what_sim_prints() {
    let run_args = ["--trajectory", "step:0.1", "--duration", "0.2"];
    let off = sim(&[&run_args[..], &["--viewer", "off"]].concat()).expect("sim --viewer off");
    assert_eq!(without_wall(&off), without_wall(&sim(&run_args).expect("sim")));
}

#[test]
fn a_bad_viewer_value_names_the_value_and_what_is_allowed() {
    let cases: &[(&str, &[&str])] = &[
        ("web", &["'web'", "expected spawn, connect[=URL], save=FILE or off"]),
        ("save", &["'save'", "needs a file: save=FILE"]),
        ("save=", &["'save='", "needs a file: save=FILE"]),
        ("connect=", &["'connect='", "connect=HOST[:PORT]"]),
        ("connect=rerun+http://x:9/catalog", &["/catalog", "must end in /proxy"]),
        ("spawn=now", &["'spawn=now'", "`spawn` takes no value"]),
    ];
    for (value, expected) in cases {
        for command in ["sim", "up"] {
            let error = match Cli::try_parse_from(["pneuservo", command, "--viewer", value]) {
                Ok(_) => panic!("{command} --viewer {value} was accepted"),
                Err(e) => e.to_string(),
            };
            assert!(error.contains("--viewer"), "{command} --viewer {value}: {error}");
            for part in *expected {
                assert!(error.contains(part), "{command} --viewer {value}: {error:?} lacks {part:?}");
            }
        }
    }
    let error = sim(&["--viewer", "save=x.rrd", "--viewer-window", "-2"]).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(error.contains("-2") && error.contains("seconds ≥ 0"), "{error}");
    let error = sim(&["--viewer-window", "4"]).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(error.contains("--viewer"), "a window needs a viewer: {error}");
}
