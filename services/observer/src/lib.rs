//! The friction observer process: `estimator/state` + the reference → `observer/friction`.
//!
//! Runs `compensator::Compensator::step` (the LuGre observer for `controller.kind = "lugre"`,
//! nothing for `mss`) on every state estimate in seq order, with the reference of the same cycle
//! evaluated from `operator/trajectory` at t = `Period::cycle_time_s(k)`. The logic is
//! [`stage::ObserverStage`]; the loop is `pneuservo_runtime::stage::run_stage`.

pub mod stage;

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_runtime::stage::{run_stage, StageStats};
use pneuservo_runtime::stop::Stop;

/// Runs until `stop` is set (by SIGTERM/SIGINT in the service). `config` is what `params` were
/// resolved from: the stage follows its live changes.
pub fn run(params: &Params, config: &Config, domain: &str, iceoryx2_config: Option<&std::path::Path>, stop: &Stop) -> anyhow::Result<StageStats> {
    pneuservo_runtime::realtime::apply(&params.realtime, pneuservo_core::config::realtime::ChainStage::Observer)?;
    let mut stage = stage::ObserverStage::new(params).following(config);
    let stats = run_stage(&mut stage, params, domain, iceoryx2_config, stop)?;
    tracing::info!(
        last_seq = stats.last_seq,
        lost_states = stats.gaps,
        resets = stats.resets,
        without_reference = stats.without_reference,
        "observer stopped"
    );
    Ok(stats)
}
