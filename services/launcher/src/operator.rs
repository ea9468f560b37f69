//! Changing the reference of a running set from a second `pneuservo` command: a new trajectory
//! on `pneuservo/operator/trajectory` with the next generation and a start cycle a little in the
//! future, so that every service has it before that cycle comes.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use pneuservo_core::params::Period;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_interfaces::ports::{self, Ports};
use pneuservo_interfaces::topics::{CONTROLLER_TRACE, IO_STATUS, OPERATOR_TRAJECTORY};
use pneuservo_interfaces::OperatorTrajectory;

/// What was published.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Retarget {
    pub generation: u64,
    /// The cycle at which the new trajectory's t = 0 lies.
    pub start_seq: u64,
    /// The cycle the set was at when we looked.
    pub current_seq: u64,
}

/// Publishes `trajectory` to the set running in `domain`, to start `lead` after the cycle the
/// clock master last reported. Fails if no set answers within `timeout`.
pub fn set_trajectory(
    domain: &str,
    iceoryx2_config: Option<&Path>,
    trajectory: &Trajectory,
    period: Period,
    lead: Duration,
    timeout: Duration,
) -> anyhow::Result<Retarget> {
    let ports = Ports::new(domain, "operator", iceoryx2_config).with_context(|| format!("cannot join domain `{domain}`"))?;
    let current = ports.subscriber(&OPERATOR_TRAJECTORY, 4)?;
    // For its port counts (an idle set against one still starting).
    let trajectory_service = ports.service(&OPERATOR_TRAJECTORY)?;
    let status = ports.subscriber(&IO_STATUS, 64)?;
    // The controller reports the generation it runs in every trace; the history of the
    // trajectory topic may be gone with the process that published it.
    let trace = ports.subscriber(&CONTROLLER_TRACE, 64)?;
    let publisher = ports.publisher(&OPERATOR_TRAJECTORY)?;
    let wake = ports.wake_notifier(&OPERATOR_TRAJECTORY)?;
    let started = Instant::now();
    let mut last_generation: Option<u64> = None;
    let mut current_seq = None;
    // The status subscriber only sees samples published after it connected: wait for one. A set
    // that has no trajectory yet does not cycle, so history (the current trajectory) is only
    // waited for briefly.
    while (current_seq.is_none() || last_generation.is_none()) && started.elapsed() < timeout {
        while let Ok(Some(sample)) = current.receive() {
            let g = sample.payload().generation;
            last_generation = Some(last_generation.map_or(g, |l| l.max(g)));
        }
        while let Ok(Some(sample)) = status.receive() {
            current_seq = Some(sample.payload().header.seq);
        }
        while let Ok(Some(sample)) = trace.receive() {
            let g = u64::from(sample.payload().trajectory_generation);
            last_generation = Some(last_generation.map_or(g, |l| l.max(g)));
        }
        if last_generation.is_none() && current_seq.is_none() && started.elapsed() > timeout / 4 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let retarget = match (last_generation, current_seq) {
        (None, None) => {
            // Idle only if the set's services are there (they subscribe to the trajectory) and no
            // launcher is about to send them one (`up` holds its publisher from before it starts
            // them): else a set still starting would take this as its first trajectory.
            let (subscribers, publishers) = (ports::subscriber_count(&trajectory_service).saturating_sub(1), ports::publisher_count(&trajectory_service).saturating_sub(1));
            if subscribers == 0 {
                bail!("no process set in domain `{domain}`: nothing subscribes to {}", OPERATOR_TRAJECTORY.name);
            }
            if publishers > 0 {
                bail!("the set in domain `{domain}` is still starting (its launcher has not sent its trajectory yet): try again");
            }
            // An idle set waits for its first trajectory: it starts at cycle 0.
            Retarget { generation: 1, start_seq: 0, current_seq: 0 }
        }
        (None, Some(_)) => bail!("the set in domain `{domain}` is cycling but reported no trajectory generation within {timeout:?}"),
        (Some(g), Some(k)) => {
            let lead_cycles = lead.as_nanos().div_ceil(u128::from(period.ns)) as u64;
            Retarget { generation: g + 1, start_seq: k + lead_cycles.max(1), current_seq: k }
        }
        (Some(_), None) => bail!(
            "the set in domain `{domain}` has a trajectory but reported no cycle within {timeout:?} (is its clock master running, and not in lockstep?)"
        ),
    };
    let sample = OperatorTrajectory::new(&trajectory.to_string(), retarget.generation, retarget.start_seq, period.ns)?;
    publisher.send_copy(sample).map_err(|e| anyhow::anyhow!("publish the trajectory: {e:?}"))?;
    ports::wake(&wake);
    // Stay connected a moment so every service has taken the sample before this publisher goes.
    std::thread::sleep(LINGER);
    Ok(retarget)
}

/// How long the publisher stays after sending.
const LINGER: Duration = Duration::from_millis(200);
