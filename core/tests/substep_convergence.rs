//! The default RK4 substep: halving it, or refining it 16x, moves no steady-state metric by
//! more than 1 % (docs/design.md §3). Checked on the scenarios whose steady state is a smooth motion;
//! where the loop settles into a saturated relay limit cycle (the 0.01 m step, the rig
//! stand-in) the metrics are those of a chaotic orbit and move by a few per cent with any change.

mod common;

use common::{config, run};
use pneuservo_core::config::{ControllerKind, GainProfile, SensorProfile};
use pneuservo_core::config::params::DEFAULT_SUBSTEPS;

fn close(a: f64, b: f64) -> bool {
    // 1 % relative, with a floor of 1 µm for errors that are essentially zero.
    (a - b).abs() <= 0.01 * a.abs().max(b.abs()) || (a - b).abs() < 1e-6
}

#[test]
fn default_substep_is_converged() {
    for spec in ["step:0.25", "step:0.1", "sine:0.15,0.1,0.1", "sine:0.15,0.1,0.5", "sine:0.15,0.1,1", "sine:0.15,0.01,0.1"] {
        for kind in [ControllerKind::Mss, ControllerKind::Lugre] {
            let metrics = |substeps: u32| {
                let mut c = config(kind, GainProfile::Tuned, SensorProfile::Paper);
                c.plant.substeps = substeps;
                run(&c, spec).metrics
            };
            let base = metrics(DEFAULT_SUBSTEPS);
            for finer in [2 * DEFAULT_SUBSTEPS, 16 * DEFAULT_SUBSTEPS] {
                let fine = metrics(finer);
                for (name, a, b) in [
                    ("ss_peak_error", base.ss_peak_error_m, fine.ss_peak_error_m),
                    ("ss_rms_error", base.ss_rms_error_m, fine.ss_rms_error_m),
                    ("rise_time", base.rise_time_s.unwrap_or(0.0), fine.rise_time_s.unwrap_or(0.0)),
                ] {
                    assert!(close(a, b), "{spec} {kind:?}: {name} {a} at {DEFAULT_SUBSTEPS} substeps vs {b} at {finer}");
                }
            }
        }
    }
}
