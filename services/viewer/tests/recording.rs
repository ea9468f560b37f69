//! Real recordings: runs saved to .rrd by the Recorder, decoded back, checked series by series.

use std::collections::BTreeSet;
use std::time::Duration;

mod common;

use common::{synthetic, temp_path};
use pneuservo_core::simulation::closed_loop::{simulate, CycleRecord};
use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_viewer::rrd::{read_rrd, RrdContents};
use pneuservo_viewer::{
    series::series, BlueprintPolicy, Destination, Recorder, RecorderOptions, ViewerCycle, ViewerError, ViewerMode, SERIES,
};

fn sine_run() -> (Vec<CycleRecord>, u64) {
    let params = Params::designed(&Config::default()).expect("default params");
    let trajectory = Trajectory::parse("sine:0.15,0.1,0.5").expect("trajectory");
    let run = simulate(&params, &trajectory, None).expect("simulate");
    (run.records, params.period.ns)
}

fn save(path: &std::path::Path, options: &RecorderOptions, cycles: &[ViewerCycle]) -> Result<Destination, ViewerError> {
    let mut rec = Recorder::open(&ViewerMode::Save(path.to_path_buf()), options)?;
    let destination = rec.destination().clone();
    for c in cycles {
        rec.push(c)?;
    }
    rec.finish(Duration::from_secs(10))?;
    Ok(destination)
}

fn values(contents: &RrdContents, path: &str) -> Vec<f64> {
    contents.series.get(path).map(|s| s.values.clone()).unwrap_or_default()
}

const OFFLINE_SERIES: &[&str] = &[
    "adaptation/friction_scale",
    "adaptation/mass_hat",
    "adaptation/supply_hat",
    "error/measured",
    "error/true",
    "friction/disturbance",
    "friction/estimated",
    "friction/true",
    "position/measured",
    "position/reference",
    "position/true",
    "pressure/p1",
    "pressure/p2",
    "surface/s1",
    "surface/s2",
    "surface/s3",
    "timing/missed_cycles",
    "valve/u",
    "valve/u1",
    "valve/u2",
    "velocity/estimated",
    "velocity/true",
];

#[test]
fn a_sine_run_saved_to_rrd_has_every_series_with_one_sample_per_cycle() {
    let (records, period_ns) = sine_run();
    let cycles: Vec<ViewerCycle> = records.iter().map(|r| ViewerCycle::from_record(r, period_ns)).collect();
    assert!(cycles.len() > 5000, "a sine run of three periods at 1.16 ms: {}", cycles.len());
    let path = temp_path("sine.rrd");
    let options = RecorderOptions::new("test-sine");
    assert_eq!(save(&path, &options, &cycles).expect("save"), Destination::File(path.clone()));

    let contents = read_rrd(&path).expect("decode");
    assert_eq!(contents.recording_ids, BTreeSet::from(["test-sine".to_owned()]));
    assert!(contents.application_ids.contains("pneuservo"));
    let paths: Vec<&str> = contents.series.keys().map(String::as_str).collect();
    // An offline run has no loop latency, and with ideal sensors no bristle-state filter: those
    // series get no samples at all.
    assert_eq!(paths, OFFLINE_SERIES);
    assert_eq!(contents.rows_without_timelines, 0);
    let n = cycles.len();
    for (path, data) in &contents.series {
        assert_eq!(data.len(), n, "{path}");
        assert_eq!(data.seq, (0..n as i64).collect::<Vec<_>>(), "{path}: seq timeline");
        assert_eq!(data.t_ns, (0..n as i64).map(|k| k * period_ns as i64).collect::<Vec<_>>(), "{path}: time timeline");
        let spec = series(path).expect("known series");
        let expected: Vec<f64> = cycles.iter().map(spec.value).collect();
        assert_eq!(data.values, expected, "{path}: values");
        assert_eq!(contents.series_names.get(path).map(String::as_str), Some(spec.name), "{path}: name");
    }
    // Spot checks in engineering units.
    let x_ref = values(&contents, "position/reference");
    assert_eq!(x_ref.first().copied(), Some(records[0].reference.x_m * 1e3));
    let p1 = values(&contents, "pressure/p1");
    assert!(p1.iter().all(|p| (0.5..=5.5).contains(p)), "bar absolute");
}

#[test]
fn the_recording_carries_the_default_blueprint() {
    let (records, period_ns) = sine_run();
    let cycles: Vec<ViewerCycle> = records.iter().take(100).map(|r| ViewerCycle::from_record(r, period_ns)).collect();
    let path = temp_path("blueprint.rrd");
    save(&path, &RecorderOptions::new("test-blueprint"), &cycles).expect("save");
    let contents = read_rrd(&path).expect("decode");
    assert_eq!(contents.blueprint_stores.len(), 1);
    assert_eq!(contents.blueprint_activations, vec![(true, true)]);
    let mut views = contents.views.get("TimeSeries").cloned().unwrap_or_default();
    views.sort();
    assert_eq!(
        views,
        [
            "Adaptation: friction scale of F_st, F_cl",
            "Adaptation: mass M of the law [kg]",
            "Adaptation: supply p_s for B [bar abs]",
            "Chamber pressures [bar abs]",
            "Friction [N]",
            "Loop latency [us]",
            "Missed cycles",
            "Position [mm]",
            "Sliding surface s1 [mm]",
            "Sliding surface s2 [m/s]",
            "Sliding surface s3 [N]",
            "Tracking error x - x_ref [mm]",
            "Valve commands [V]",
            "Velocity [m/s]",
        ]
    );
    let mut containers = contents.containers.clone();
    containers.sort();
    assert_eq!(containers, ["Actuator", "Controller", "Loop timing", "Tracking"]);

    assert!(contents.view_properties.is_empty(), "a file shows the whole run: {:?}", contents.view_properties);

    let path = temp_path("default-only.rrd");
    let mut options = RecorderOptions::new("test-blueprint-default");
    options.blueprint = BlueprintPolicy::DefaultOnly;
    save(&path, &options, &cycles).expect("save");
    assert_eq!(read_rrd(&path).expect("decode").blueprint_activations, vec![(false, true)]);

    let path = temp_path("no-blueprint.rrd");
    options.blueprint = BlueprintPolicy::None;
    save(&path, &options, &cycles).expect("save");
    let contents = read_rrd(&path).expect("decode");
    assert!(contents.blueprint_stores.is_empty());
    assert!(contents.blueprint_activations.is_empty());
}

#[test]
fn decimation_keeps_every_nth_cycle_and_the_latency_peak_of_each_window() {
    let cycles = synthetic(2000);
    let path = temp_path("decimated.rrd");
    let mut options = RecorderOptions::new("test-decimated");
    options.decimation = 7;
    options.batch_cycles = 50;
    save(&path, &options, &cycles).expect("save");
    let contents = read_rrd(&path).expect("decode");
    let kept: Vec<i64> = (0..2000).filter(|k| k % 7 == 0).collect();
    assert_eq!(kept.len(), 286);
    assert!(!contents.series.contains_key("friction/true"), "no sample, no series");
    for (path, data) in &contents.series {
        match path.as_str() {
            "position/true" | "error/true" => {
                assert_eq!(data.seq, kept.iter().copied().filter(|k| k % 2 == 0).collect::<Vec<_>>(), "{path}")
            }
            _ => assert_eq!(data.seq, kept, "{path}"),
        }
    }
    // Latency: the largest of the cycles since the previous kept one (seq k-6..=k), not cycle k's.
    let latency = values(&contents, "timing/latency");
    let expected: Vec<f64> = kept
        .iter()
        .map(|&k| {
            let from = if k == 0 { 0 } else { k - 6 };
            (from..=k).map(|j| 20.0 + (j % 13) as f64).fold(f64::NAN, f64::max)
        })
        .collect();
    assert_eq!(latency, expected);
    let missed = values(&contents, "timing/missed_cycles");
    assert_eq!(missed.last().copied(), Some(((1995 / 500) as u64) as f64));
}

#[test]
fn a_restarted_bridge_continues_the_same_recording_without_overwriting() {
    let cycles = synthetic(1000);
    let path = temp_path("restart.rrd");
    let options = RecorderOptions::new("test-restart");
    let (first, second) = cycles.split_at(400);
    assert_eq!(save(&path, &options, first).expect("first"), Destination::File(path.clone()));
    let second_path = path.with_file_name("restart-1.rrd");
    assert_eq!(save(&path, &options, second).expect("second"), Destination::File(second_path.clone()));
    let a = read_rrd(&path).expect("first file");
    let b = read_rrd(&second_path).expect("second file");
    assert_eq!(a.recording_ids, b.recording_ids);
    assert_eq!(a.series.get("valve/u").map(|s| s.seq.clone()), Some((0..400).collect()));
    assert_eq!(b.series.get("valve/u").map(|s| s.seq.clone()), Some((400..1000).collect()));
}

#[test]
fn stale_and_repeated_cycles_are_counted_and_ignored() {
    let cycles = synthetic(10);
    let path = temp_path("stale.rrd");
    let mut rec = Recorder::open(&ViewerMode::Save(path.clone()), &RecorderOptions::new("test-stale")).expect("open");
    for c in cycles.iter().chain(&cycles[3..6]) {
        rec.push(c).expect("push");
    }
    let stats = rec.finish(Duration::from_secs(10)).expect("finish");
    assert_eq!((stats.pushed, stats.kept, stats.stale), (13, 10, 3));
    assert_eq!(read_rrd(&path).expect("decode").series.get("valve/u").map(|s| s.len()), Some(10));
}

#[test]
fn off_records_nothing() {
    let mut rec = Recorder::open(&ViewerMode::Off, &RecorderOptions::new("test-off")).expect("open");
    assert_eq!(rec.destination(), &Destination::Off);
    for c in &synthetic(300) {
        rec.push(c).expect("push");
    }
    assert_eq!(rec.pending(), 0);
    assert_eq!(rec.finish(Duration::from_secs(1)).expect("finish").kept, 0);
}

#[test]
fn every_series_has_a_unique_path_and_a_name_with_its_unit() {
    let paths: BTreeSet<&str> = SERIES.iter().map(|s| s.path).collect();
    assert_eq!(paths.len(), SERIES.len());
    for s in SERIES {
        assert!(s.name.contains(s.unit) || s.unit == "cycles", "{}: {}", s.path, s.name);
    }
}

#[test]
fn a_live_blueprint_gives_every_time_series_view_a_trailing_window() {
    use pneuservo_viewer::blueprint::{send_default_blueprint, trailing_window};
    use rerun::blueprint::BlueprintActivation;
    let path = temp_path("live-blueprint.rrd");
    let stream = rerun::RecordingStreamBuilder::new("pneuservo").recording_id("test-live-blueprint").save(&path).expect("save");
    send_default_blueprint(&stream, true, Some(Duration::from_secs(10)), BlueprintActivation { make_active: true, make_default: true })
        .expect("blueprint");
    stream.flush_blocking().expect("flush");
    drop(stream);
    let contents = read_rrd(&path).expect("decode");
    assert_eq!(contents.blueprint_stores.len(), 1, "properties go into the layout's own blueprint store");
    assert_eq!(contents.blueprint_activations, vec![(true, true)]);
    assert_eq!(contents.views.get("TimeSeries").map(Vec::len), Some(14));
    assert_eq!(contents.view_properties.get("VisibleTimeRanges"), Some(&14));
    let window = trailing_window(Duration::from_millis(2500));
    assert_eq!(window.0.timeline.as_str(), "cycle_time");
}

#[test]
fn connect_without_a_viewer_drops_and_counts_and_still_finishes() {
    // A port nobody listens on.
    let port = std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("free port");
    let mode: ViewerMode = format!("connect=127.0.0.1:{port}").parse().expect("mode");
    let mut rec = Recorder::open(&mode, &RecorderOptions::new("test-no-viewer")).expect("open");
    assert!(matches!(rec.destination(), Destination::Viewer { spawned: false, .. }));
    for c in &synthetic(3000) {
        rec.push(c).expect("push never blocks on a missing viewer");
    }
    assert!(!rec.viewer_connected());
    let stats = rec.finish(Duration::from_secs(10)).expect("finish");
    assert_eq!((stats.kept, stats.dropped, stats.samples), (3000, 3000, 0));
}

#[test]
fn events_are_recorded_at_their_cycle_and_the_layout_shows_them() {
    let path = temp_path("events.rrd");
    let mut rec = Recorder::open(&ViewerMode::Save(path.clone()), &RecorderOptions::new("test-events")).expect("open");
    for c in &synthetic(300) {
        rec.push(c).expect("push");
    }
    rec.event(0, 0, "reference step:0.2 from cycle 0").expect("event");
    rec.event(250, 250_000_000, "reference sine:0.15,0.1,0.5 from cycle 250").expect("event");
    assert_eq!(rec.finish(Duration::from_secs(10)).expect("finish").events, 2);
    let contents = read_rrd(&path).expect("decode");
    assert_eq!(
        contents.events,
        [(0, "reference step:0.2 from cycle 0".to_owned()), (250, "reference sine:0.15,0.1,0.5 from cycle 250".to_owned())]
    );
    assert_eq!(contents.views.get("TextLog").cloned().unwrap_or_default(), ["Events"]);
    assert_eq!(contents.rows_without_timelines, 0);
}
