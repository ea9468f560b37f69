//! The friction observer process: `estimator/state` + the reference → `observer/friction`.
//!
//! Runs `closed_loop::Compensator::step` (the LuGre observer for `controller.kind = "lugre"`,
//! nothing for `mss`) on every state estimate in seq order, with the reference of the same cycle
//! evaluated from `operator/trajectory` at t = `Period::cycle_time_s(k)`.

use pneuservo_core::closed_loop::Compensator;
use pneuservo_core::params::Params;
use pneuservo_runtime::convert::{EstimatorStateExt, FromCore};
use pneuservo_interfaces::ports::{self, Ports};
use pneuservo_runtime::signals::shutdown_requested;
use pneuservo_interfaces::topics::{ESTIMATOR_STATE, OBSERVER_FRICTION, STAGE_BUFFER};
use pneuservo_runtime::trajectory::TrajectoryFollower;
use pneuservo_interfaces::{ObserverFriction, Role};

/// Runs until SIGTERM/SIGINT.
pub fn run(params: &Params, domain: &str, iceoryx2_config: Option<&std::path::Path>) -> anyhow::Result<()> {
    let ports = Ports::new(domain, Role::Observer.name(), iceoryx2_config)?;
    let states = ports.subscriber(&ESTIMATOR_STATE, STAGE_BUFFER)?;
    let wake_in = ports.wake_listener(&ESTIMATOR_STATE)?;
    let mut follower = TrajectoryFollower::new(&ports, params.rig.stroke_m, params.period)?;
    let publisher = ports.publisher(&OBSERVER_FRICTION)?;
    let wake_out = ports.wake_notifier(&OBSERVER_FRICTION)?;
    let lifecycle = ports.lifecycle_notifier()?;
    ports.announce_ready(&lifecycle, Role::Observer);

    let ts = params.period.s;
    let mut compensator = Compensator::new(params);
    tracing::info!(kind = ?params.controller.kind, tau_z_per_s = params.tau_z_per_s, domain, "observer up");
    let mut last_seq: Option<u64> = None;
    let mut without_reference = 0u64;
    let mut published = 0u64;
    let mut events = Vec::new();
    let mut waiter = pneuservo_runtime::wait::InputWaiter::new(params.period.ns);
    while !shutdown_requested() {
        waiter.wait(&wake_in, &mut events).map_err(|e| anyhow::anyhow!("state listener: {e}"))?;
        follower.poll();
        while let Some(sample) = states.receive().map_err(|e| anyhow::anyhow!("receive estimator/state: {e:?}"))? {
            let s = *sample.payload();
            drop(sample);
            if let Some(last) = last_seq {
                if s.header.seq <= last {
                    tracing::warn!(seq = s.header.seq, last, "state seq went back: observer reset");
                    compensator = Compensator::new(params);
                } else if s.header.seq > last + 1 {
                    tracing::warn!(seq = s.header.seq, missing = s.header.seq - last - 1, "state estimates lost");
                }
            }
            last_seq = Some(s.header.seq);
            let Some((reference, _)) = follower.reference_at(s.header.seq) else {
                without_reference += 1;
                continue;
            };
            let friction = compensator.step(&s.estimate(), &reference, ts);
            published += 1;
            let sample = ObserverFriction { publish_count: published, ..ObserverFriction::from_core(s.header, &friction) };
            publisher
                .send_copy(sample)
                .map_err(|e| anyhow::anyhow!("publish observer/friction: {e:?}"))?;
            ports::wake(&wake_out);
            follower.prune(s.header.seq);
        }
    }
    tracing::info!(last_seq, without_reference, "observer stopped");
    Ok(())
}
