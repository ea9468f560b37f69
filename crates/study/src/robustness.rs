//! The robustness family of the reproduction: the default design (planned for the model) run on
//! plants that differ from it, as every real rig does.

use anyhow::Result;
use pneuservo_core::simulation::closed_loop::simulate;
use pneuservo_core::config::{Config, ControllerKind};
use pneuservo_core::simulation::metrics::Metrics;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

/// The reference of the family: the paper's 0.1 Hz sine.
pub const REFERENCE: &str = "sine:0.15,0.1,0.1";

/// One plant of the family: a name and the `--set` overrides that make it.
pub const FAMILY: [(&str, &[&str]); 6] = [
    ("as designed", &[]),
    ("mass 1.0 kg", &["truth.rig.mass_kg=1.0"]),
    ("valve time constant 5 ms", &["truth.sensors.valve_time_constant_s=0.005"]),
    ("dead time 2 periods", &["truth.sensors.valve_dead_time_s=0.00232"]),
    (
        "static friction +30 %",
        &["truth.friction.extend.static_force_n=39.0", "truth.friction.retract.static_force_n=32.5"],
    ),
    ("supply 4 bar", &["truth.rig.supply_pressure_pa=400000.0"]),
];

/// `config` with the gains designed for its model written in explicit: a changed sensor key
/// (valve lag, dead time) then changes the plant, not the controller, as on a real rig.
pub fn pinned(config: &Config, trajectory: &Trajectory) -> Result<Config> {
    let designed = Params::designed(config)?;
    let law = pneuservo_core::control::controller_for(&designed, trajectory);
    let g = law.gains();
    let mut config = config.clone();
    config.controller.tau1_m_s = Some(g.tau1_m_s);
    config.controller.tau2_n = Some(g.tau2_n);
    config.controller.tau3_n_per_s = Some(g.tau3_n_per_s);
    config.observer.tau_z_per_s = Some(designed.tau_z_per_s);
    Ok(config)
}

#[derive(Debug, Clone)]
pub struct RobustRow {
    pub plant: &'static str,
    pub overrides: String,
    pub lugre: Metrics,
    pub mss: Metrics,
}

/// Runs the family on the rig stand-in with `base` (the default config unless the user gave one).
pub fn run(base: &Config) -> Result<Vec<RobustRow>> {
    let trajectory = Trajectory::parse(REFERENCE)?;
    FAMILY
        .par_iter()
        .map(|(plant, sets)| {
            let overrides: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            let metrics = |kind: ControllerKind| -> Result<Metrics> {
                let config = pinned(&crate::rig_study::rig(base, kind), &trajectory)?.with_overrides(&overrides)?;
                Ok(simulate(&Params::designed(&config)?, &trajectory, None)?.metrics)
            };
            Ok(RobustRow { plant, overrides: overrides.join(" "), lugre: metrics(ControllerKind::Lugre)?, mss: metrics(ControllerKind::Mss)? })
        })
        .collect()
}
