//! Targets within 1 mm of a stroke end on the rig stand-in: the Kalman filter lets the end stop
//! carry what pushes into it, so its d̂ does not read the stop's reaction as a disturbance (the
//! law then pushed harder into the stop and bounced off it, 19 mm on seeds 2, 4 and 5).

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::trajectory::Trajectory;

#[test]
fn a_target_next_to_either_end_is_held() {
    for (spec, seed) in [("step:0.001", 2), ("step:0.001", 4), ("steps:0.1,0.299@3", 1), ("steps:0.1,0.001@3", 5)] {
        let config = Config::default().with_overrides(&["sensors.profile=rig".to_string(), format!("sensors.seed={seed}")]).expect("valid");
        let p = Params::designed(&config).expect("valid params");
        let m = simulate(&p, &Trajectory::parse(spec).expect("valid"), None).expect("runs").metrics;
        // Means over seeds 1-6: 0.40, 0.25 and 0.18 mm, none saturated.
        assert!(m.ss_peak_error_m < 0.5e-3 && m.saturated_fraction < 0.05, "{spec} seed {seed}: {} mm, {} saturated", m.ss_peak_error_m * 1e3, m.saturated_fraction);
    }
}
