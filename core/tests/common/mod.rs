//! Helpers shared by the scenario tests.
#![allow(dead_code)] // each test binary uses its own subset

use pneuservo_core::simulation::closed_loop::{simulate, Run};
use pneuservo_core::config::{Config, ControllerKind, GainProfile, SensorProfile};
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;

/// The trajectories of docs/design.md §8: step, steps, sines, amplitude and frequency sweeps.
pub fn paper_scenarios() -> Vec<String> {
    let mut specs = vec!["step:0.25".to_string()];
    specs.extend([0.01, 0.05, 0.1, 0.2].iter().map(|x| format!("step:{x}")));
    specs.extend([0.1, 0.5, 1.0].iter().map(|f| format!("sine:0.15,0.1,{f}")));
    specs.extend((1..=10).map(|i| format!("sine:0.15,{},0.1", f64::from(i) / 100.0)));
    specs.extend((1..=10).map(|i| format!("sine:0.15,0.1,{}", f64::from(i) / 10.0)));
    specs
}

pub fn config(kind: ControllerKind, profile: GainProfile, sensors: SensorProfile) -> Config {
    let mut c = Config::default();
    c.controller.kind = kind;
    c.controller.profile = profile;
    c.sensors.profile = sensors;
    c
}

pub fn run(config: &Config, spec: &str) -> Run {
    let params = Params::designed(config).expect("valid config");
    let trajectory = Trajectory::parse(spec).expect("valid trajectory");
    simulate(&params, &trajectory, None).expect("trajectory within the stroke")
}
