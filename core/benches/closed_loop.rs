//! Speed of the offline loop: a 30 s sine at Ts = 1.16 ms (25,862 cycles), median of 9 runs,
//! for each controller and sensor profile. `cargo bench -p pneuservo-core --bench closed_loop`

use std::time::Instant;

use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::{Config, ControllerKind, SensorProfile};
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;

fn main() {
    let trajectory = Trajectory::parse("sine:0.15,0.1,0.1").expect("valid");
    for sensors in [SensorProfile::Paper, SensorProfile::Rig] {
        for kind in [ControllerKind::Mss, ControllerKind::Lugre] {
            let mut config = Config::default();
            config.controller.kind = kind;
            config.sensors.profile = sensors;
            let params = Params::designed(&config).expect("valid");
            let mut walls: Vec<f64> = (0..9)
                .map(|_| {
                    let t = Instant::now();
                    let run = simulate(&params, &trajectory, Some(30.0)).expect("within stroke");
                    std::hint::black_box(&run.metrics);
                    t.elapsed().as_secs_f64()
                })
                .collect();
            walls.sort_by(f64::total_cmp);
            let median = walls[walls.len() / 2];
            let cycles = 25_862.0;
            println!(
                "sim 30 s sine, {kind:?}, {sensors:?} sensors, {} substeps: median {:.4} s wall (min {:.4}, max {:.4}), {:.0} cycles/s, {:.0}x real time",
                params.plant.substeps,
                median,
                walls[0],
                walls[walls.len() - 1],
                cycles / median,
                30.0 / median
            );
        }
    }
}
