//! The live bridge's paced sending: sealed batches go out a series per call of `send_sealed`,
//! and the recording is the same as when everything goes out at once.

mod common;

use std::time::{Duration, Instant};

use common::{synthetic, temp_path};
use pneuservo_viewer::rrd::read_rrd;
use pneuservo_viewer::{Recorder, RecorderOptions, ViewerCycle, ViewerMode};

/// Series of `synthetic` cycles with data: all but the friction truth.
const FILLED_SERIES: u64 = 16;

fn options(id: &str, paced: bool) -> RecorderOptions {
    let mut o = RecorderOptions::new(id);
    o.batch_cycles = 100;
    o.paced = paced;
    // Batches are sealed by size only: the test must not depend on how fast it runs.
    o.max_delay = Duration::from_secs(3600);
    o
}

fn save_at_once(path: &std::path::Path, cycles: &[ViewerCycle]) {
    let mut rec = Recorder::open(&ViewerMode::Save(path.to_path_buf()), &options("test-at-once", false)).expect("open");
    for c in cycles {
        rec.push(c).expect("push");
    }
    rec.finish(Duration::from_secs(10)).expect("finish");
}

#[test]
fn paced_batches_go_out_a_series_per_call_and_record_the_same_data() {
    let cycles = synthetic(250);
    let path = temp_path("paced.rrd");
    let mut rec = Recorder::open(&ViewerMode::Save(path.clone()), &options("test-paced", true)).expect("open");
    for c in &cycles {
        rec.push(c).expect("push");
    }
    assert_eq!(rec.stats().samples, 0, "paced: pushing sends nothing");
    assert!(rec.has_sealed());
    assert_eq!(rec.pending(), 250, "two sealed batches and 50 cycles still open");

    let mut calls = 0;
    while rec.has_sealed() {
        let before = rec.stats().samples;
        // A deadline already passed: exactly one series (the minimum) per call.
        rec.send_sealed(Some(Instant::now())).expect("send");
        assert!(rec.stats().samples > before, "call {calls} sent nothing");
        calls += 1;
        assert!(calls <= 2 * FILLED_SERIES, "more calls than series");
    }
    assert_eq!(calls, 2 * FILLED_SERIES);
    assert_eq!(rec.stats().flushes, 2);
    assert_eq!(rec.pending(), 50);
    let stats = rec.finish(Duration::from_secs(10)).expect("finish");
    assert_eq!((stats.kept, stats.flushes, stats.behind), (250, 3, 0));

    let reference = temp_path("at-once.rrd");
    save_at_once(&reference, &cycles);
    let paced = read_rrd(&path).expect("decode paced");
    let at_once = read_rrd(&reference).expect("decode at once");
    assert_eq!(paced.series.len() as u64, FILLED_SERIES);
    assert_eq!(paced.series.keys().collect::<Vec<_>>(), at_once.series.keys().collect::<Vec<_>>());
    for (name, data) in &paced.series {
        let other = &at_once.series[name];
        assert_eq!((&data.seq, &data.t_ns, &data.values), (&other.seq, &other.t_ns, &other.values), "{name}");
    }
    assert_eq!(paced.series["valve/u"].len(), 250);
    assert_eq!(paced.series["position/true"].len(), 125, "the truth of even cycles only");
}

#[test]
fn a_paced_recorder_that_never_gets_time_drops_the_oldest_batches_and_counts_them() {
    let cycles = synthetic(500);
    let path = temp_path("behind.rrd");
    let mut o = options("test-behind", true);
    o.max_sealed_batches = 2;
    let mut rec = Recorder::open(&ViewerMode::Save(path.clone()), &o).expect("open");
    for c in &cycles {
        rec.push(c).expect("push");
    }
    assert_eq!(rec.stats().behind, 300, "five batches sealed, two may wait");
    assert_eq!(rec.pending(), 200);
    let stats = rec.finish(Duration::from_secs(10)).expect("finish");
    assert_eq!((stats.kept, stats.behind), (500, 300));
    let contents = read_rrd(&path).expect("decode");
    assert_eq!(contents.series["valve/u"].seq, (300..500).collect::<Vec<i64>>());
}
