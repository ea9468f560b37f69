//! `spawn` without a `rerun` binary saves to the fallback file and says why. Its own test binary:
//! it empties PATH for the whole process.

use std::time::Duration;

use pneuservo_viewer::rrd::read_rrd;
use pneuservo_viewer::{Destination, Recorder, RecorderOptions, ViewerCycle, ViewerMode};

#[test]
fn spawn_without_a_viewer_falls_back_to_saving() {
    let dir = std::env::temp_dir().join(format!("pneuservo-viewer-spawn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::env::set_var("PATH", &dir); // an empty directory: no `rerun` here
    // A port nobody listens on, so that no already running viewer is reused.
    let port = std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("free port");
    let mut options = RecorderOptions::new("test-spawn");
    options.spawn_port = port;
    options.spawn_fallback = dir.join("fallback.rrd");
    let mut rec = Recorder::open(&ViewerMode::Spawn, &options).expect("open");
    match rec.destination() {
        Destination::FallbackFile { path, reason } => {
            assert_eq!(path, &dir.join("fallback.rrd"));
            assert!(reason.contains("no `rerun` binary on PATH"), "{reason}");
            assert!(reason.contains("pip install rerun-sdk==0.36.3"), "{reason}");
            assert!(rec.destination().to_string().contains("saving the recording to"));
        }
        other => panic!("expected the fallback, got {other:?}"),
    }
    for k in 0..50 {
        rec.push(&ViewerCycle { u_v: 1.0, ..ViewerCycle::empty(k, k * 1_000_000) }).expect("push");
    }
    rec.finish(Duration::from_secs(10)).expect("finish");
    let contents = read_rrd(&dir.join("fallback.rrd")).expect("decode");
    assert_eq!(contents.series.get("valve/u").map(|s| s.len()), Some(50));
}
