//! Gains pinned for robustness studies: the design made for the model, written in explicit, so
//! that a changed sensor key changes the plant and not the controller (`pneuservo tune` judges
//! its candidates on plants that differ from the model this way).

use anyhow::Result;
use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;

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
