//! Helpers shared by the recorder tests.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};

use pneuservo_viewer::ViewerCycle;

/// A fresh file path in a directory of its own.
pub fn temp_path(name: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!("pneuservo-viewer-test-{}-{}", std::process::id(), N.fetch_add(1, Ordering::Relaxed)));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// `n` cycles at 1 kHz with every series filled, except: the truth only on even cycles, the
/// friction truth never (as on a rig).
pub fn synthetic(n: u64) -> Vec<ViewerCycle> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            ViewerCycle {
                x_ref_m: 0.15 + 0.1 * (std::f64::consts::TAU * 0.5 * t).sin(),
                x_m: 0.15 + 0.1 * (std::f64::consts::TAU * 0.5 * (t - 0.01)).sin(),
                // The truth only on even cycles, friction truth never (a rig).
                x_true_m: if k % 2 == 0 { 0.15 } else { f64::NAN },
                p1_pa: 3.0e5,
                p2_pa: 2.0e5,
                u_v: 1.0,
                u1_v: 3.5,
                u2_v: 1.5,
                friction_hat_n: 6.0,
                s1_m: 1e-3,
                s2_m_s: 0.01,
                s3_n: 2.0,
                latency_us: 20.0 + (k % 13) as f64,
                missed_cycles: k / 500,
                ..ViewerCycle::empty(k, k * 1_000_000)
            }
        })
        .collect()
}
