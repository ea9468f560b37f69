//! The state estimator process: `io/measurement` → `estimator/state`.
//!
//! Wakes on the measurement event, runs `Estimator::step` on every measurement in seq order (the
//! differentiator has state, so none may be skipped silently: a gap is logged) and publishes the
//! estimate of the same cycle.

use pneuservo_core::estimator::Estimator;
use pneuservo_core::params::Params;
use pneuservo_runtime::convert::{FromCore, MeasurementExt};
use pneuservo_interfaces::ports::{self, Ports};
use pneuservo_runtime::signals::shutdown_requested;
use pneuservo_interfaces::topics::{ESTIMATOR_STATE, MEASUREMENT, STAGE_BUFFER};
use pneuservo_interfaces::{EstimatorState, Role};

/// Runs until SIGTERM/SIGINT.
pub fn run(params: &Params, domain: &str, iceoryx2_config: Option<&std::path::Path>) -> anyhow::Result<()> {
    let ports = Ports::new(domain, Role::Estimator.name(), iceoryx2_config)?;
    let measurements = ports.subscriber(&MEASUREMENT, STAGE_BUFFER)?;
    let wake_in = ports.wake_listener(&MEASUREMENT)?;
    let publisher = ports.publisher(&ESTIMATOR_STATE)?;
    let wake_out = ports.wake_notifier(&ESTIMATOR_STATE)?;
    let lifecycle = ports.lifecycle_notifier()?;
    ports.announce_ready(&lifecycle, Role::Estimator);

    let ts = params.period.s;
    let mut estimator = Estimator::new(&params.estimator, &params.rig, ts);
    tracing::info!(kind = %estimator.kind(), domain, "estimator up");
    let mut last_seq: Option<u64> = None;
    let mut gaps = 0u64;
    let mut published = 0u64;
    let mut events = Vec::new();
    let mut waiter = pneuservo_runtime::wait::InputWaiter::new(params.period.ns);
    while !shutdown_requested() {
        waiter.wait(&wake_in, &mut events).map_err(|e| anyhow::anyhow!("measurement listener: {e}"))?;
        while let Some(sample) = measurements.receive().map_err(|e| anyhow::anyhow!("receive measurement: {e:?}"))? {
            let m = *sample.payload();
            drop(sample);
            match last_seq {
                Some(last) if m.header.seq <= last => {
                    // A new run of the clock master (seq restarted): start the filter afresh.
                    tracing::warn!(seq = m.header.seq, last, "measurement seq went back: estimator reset");
                    estimator = Estimator::new(&params.estimator, &params.rig, ts);
                }
                Some(last) if m.header.seq > last + 1 => {
                    gaps += m.header.seq - last - 1;
                    tracing::warn!(seq = m.header.seq, missing = m.header.seq - last - 1, "measurements lost");
                }
                _ => {}
            }
            last_seq = Some(m.header.seq);
            let estimate = estimator.step(&m.reading(), ts);
            published += 1;
            let sample = EstimatorState { publish_count: published, ..EstimatorState::from_core(m.header, &estimate) };
            publisher
                .send_copy(sample)
                .map_err(|e| anyhow::anyhow!("publish estimator/state: {e:?}"))?;
            ports::wake(&wake_out);
        }
    }
    tracing::info!(last_seq, lost_measurements = gaps, "estimator stopped");
    Ok(())
}
