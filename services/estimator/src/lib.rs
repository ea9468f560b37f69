//! The state estimator process: `io/measurement` → `estimator/state`.
//!
//! Wakes on the measurement event, runs `Estimator::step` on every measurement in seq order (a
//! gap is logged and counted by the runtime) and publishes the estimate of the same cycle. The
//! logic is [`stage::EstimatorStage`]; the loop is `pneuservo_runtime::stage::run_stage`.

pub mod stage;

use pneuservo_core::config::params::Params;
use pneuservo_runtime::stage::{run_stage, StageStats};
use pneuservo_runtime::stop::Stop;

/// Runs until `stop` is set (by SIGTERM/SIGINT in the service).
pub fn run(params: &Params, domain: &str, iceoryx2_config: Option<&std::path::Path>, stop: &Stop) -> anyhow::Result<StageStats> {
    pneuservo_runtime::realtime::apply(&params.realtime, pneuservo_core::config::realtime::ChainStage::Estimator)?;
    let mut stage = stage::EstimatorStage::new(params);
    let stats = run_stage(&mut stage, params, domain, iceoryx2_config, stop)?;
    tracing::info!(last_seq = stats.last_seq, lost_measurements = stats.gaps, resets = stats.resets, "estimator stopped");
    Ok(stats)
}
