//! The MSS controller process: `estimator/state` + `observer/friction` → `controller/command`
//! and `controller/trace`.
//!
//! The logic (stale states, the reference, the friction estimate of the same seq or the plain MSS
//! fallback, the neutral command instead of a non-finite one) is [`stage::ControllerStage`]; the
//! loop, and the wait for the friction estimate, is `pneuservo_runtime::stage::run_stage`.

pub mod stage;

use std::time::Duration;

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_runtime::stage::run_stage;
use pneuservo_runtime::stop::Stop;

#[derive(Debug, Clone)]
pub struct ControllerOptions {
    /// Lockstep: wait for the observer's estimate as long as the observer is running.
    pub lockstep: bool,
    /// Real time: how long to wait for the friction estimate of a cycle after its state arrived.
    pub friction_wait: Duration,
}

impl ControllerOptions {
    pub fn new(params: &Params, lockstep: bool) -> ControllerOptions {
        ControllerOptions { lockstep, friction_wait: Duration::from_nanos(params.period.ns / 2) }
    }
}

/// Counters reported when the controller stops.
#[derive(Debug, Default, Clone, Copy)]
pub struct ControllerStats {
    pub commands: u64,
    /// States superseded by a newer one, or older than the newest measurement.
    pub stale_states: u64,
    pub fallback_cycles: u64,
    pub non_finite: u64,
    pub without_reference: u64,
    /// States lost on the way (seq gaps).
    pub lost_states: u64,
    pub resets: u64,
}

/// Runs until `stop` is set (by SIGTERM/SIGINT in the service).
/// `config` is what `params` were resolved from: the stage follows its live changes.
pub fn run(params: &Params, config: &Config, opts: &ControllerOptions, domain: &str, iceoryx2_config: Option<&std::path::Path>, stop: &Stop) -> anyhow::Result<ControllerStats> {
    pneuservo_runtime::realtime::apply(&params.realtime, pneuservo_core::config::realtime::ChainStage::Controller)?;
    let mut stage = stage::ControllerStage::new(params, opts).following(config);
    let run = run_stage(&mut stage, params, domain, iceoryx2_config, stop)?;
    let own = stage.counters();
    let stats = ControllerStats {
        commands: run.published,
        stale_states: run.superseded + run.stale,
        fallback_cycles: own.fallback_cycles,
        non_finite: own.non_finite,
        without_reference: run.without_reference,
        lost_states: run.gaps,
        resets: run.resets,
    };
    tracing::info!(?stats, "controller stopped");
    Ok(stats)
}
