//! Topics tied to their payload type, and every QoS setting in one place.
//!
//! A [`Topic`] is a publish-subscribe service of one payload type plus, for the per-cycle chain,
//! an event service its consumers block on. Every process opens services only through
//! [`crate::Ports`], which applies the settings below, so all openers agree on them.

use std::marker::PhantomData;

use crate::change::OperatorChange;
use crate::samples::{
    ControllerTrace, EstimatorState, IoStatus, Measurement, ObserverFriction, OperatorTrajectory, PlantTruth, TrajectoryAck,
    ValveCommand,
};

/// Largest receive buffer a subscriber may ask for: the logger's, which drains every few
/// milliseconds. 4096 samples are 140 ms at 30 k cycles/s and 4 s at 1 kHz.
pub const LOGGER_BUFFER: usize = 4096;
/// Receive buffer of a pipeline stage: it only ever wants the newest sample, but keeps a few so
/// that a slow cycle shows up as a seq gap rather than a silent overwrite.
pub const STAGE_BUFFER: usize = 16;
/// Subscribers per topic: the stages (four follow `operator/trajectory`), the logger, the viewer,
/// the launcher and a spare for tools.
pub const MAX_SUBSCRIBERS: usize = 8;
/// Nodes per service.
pub const MAX_NODES: usize = 16;
/// Notifiers and listeners per event service.
pub const MAX_NOTIFIERS: usize = 8;
pub const MAX_LISTENERS: usize = 8;

/// A publish-subscribe topic of payload `T`.
#[derive(Debug)]
pub struct Topic<T> {
    /// The iceoryx2 service name.
    pub name: &'static str,
    /// The event service consumers wake on, if the topic is part of the per-cycle chain.
    pub wake: Option<&'static str>,
    /// At most this many publishers: a second one is refused by iceoryx2.
    pub max_publishers: usize,
    /// Samples a late subscriber receives on connecting.
    pub history: usize,
    _payload: PhantomData<fn() -> T>,
}

impl<T> Topic<T> {
    const fn new(name: &'static str, wake: Option<&'static str>, max_publishers: usize, history: usize) -> Topic<T> {
        Topic { name, wake, max_publishers, history, _payload: PhantomData }
    }

    /// The name without the `pneuservo/` prefix (`io/measurement`): how logs, reports and the
    /// viewer name a topic.
    pub fn short_name(&self) -> &'static str {
        self.name.strip_prefix("pneuservo/").unwrap_or(self.name)
    }
}

impl<T> Clone for Topic<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Topic<T> {}

/// Max 1 publisher: a simulator can never run against a live rig in the same domain.
pub const MEASUREMENT: Topic<Measurement> =
    Topic::new("pneuservo/io/measurement", Some("pneuservo/io/measurement/wake"), 1, 0);
pub const PLANT_TRUTH: Topic<PlantTruth> = Topic::new("pneuservo/plant/truth", None, 1, 0);
pub const ESTIMATOR_STATE: Topic<EstimatorState> =
    Topic::new("pneuservo/estimator/state", Some("pneuservo/estimator/state/wake"), 1, 0);
pub const OBSERVER_FRICTION: Topic<ObserverFriction> =
    Topic::new("pneuservo/observer/friction", Some("pneuservo/observer/friction/wake"), 1, 0);
/// Max 1 publisher: no second process can command the valves.
pub const CONTROLLER_COMMAND: Topic<ValveCommand> =
    Topic::new("pneuservo/controller/command", Some("pneuservo/controller/command/wake"), 1, 0);
pub const CONTROLLER_TRACE: Topic<ControllerTrace> = Topic::new("pneuservo/controller/trace", None, 1, 0);
/// History 1: a service that connects late still gets the current reference. Several
/// publishers: the launcher and a second `pneuservo` command changing the reference.
pub const OPERATOR_TRAJECTORY: Topic<OperatorTrajectory> =
    Topic::new("pneuservo/operator/trajectory", Some("pneuservo/operator/trajectory/wake"), 4, 1);
/// History 1 per publisher: each follower's last answer (see [`TrajectoryAck`]). Publishers: the
/// clock master, the observer and the controller, plus room for restarted ones whose dead
/// predecessors are not cleaned up yet.
pub const TRAJECTORY_ACK: Topic<TrajectoryAck> = Topic::new("pneuservo/operator/trajectory_ack", None, MAX_NODES, 1);
/// History 1: a live parameter change (`pneuservo set`). Several publishers, as the trajectory's.
pub const OPERATOR_CHANGE: Topic<OperatorChange> =
    Topic::new("pneuservo/operator/change", Some("pneuservo/operator/change/wake"), 4, 1);
/// History 1 per publisher: each follower's last answer to a change, in the trajectory's shape.
pub const CHANGE_ACK: Topic<TrajectoryAck> = Topic::new("pneuservo/operator/change_ack", None, MAX_NODES, 1);
/// Its wake-up rings once the cycle is over (command applied, status out): the loop is idle for
/// most of a period from then on, the time the viewer bridge works in.
pub const IO_STATUS: Topic<IoStatus> = Topic::new("pneuservo/io/status", Some("pneuservo/io/status/wake"), 1, 0);

/// Every service announces itself here once all its ports exist; the clock master also says
/// when it has run its cycles. The event id is a [`Lifecycle`] value.
pub const LIFECYCLE_EVENT: &str = "pneuservo/lifecycle";

/// The roles of the process set, as event ids on [`LIFECYCLE_EVENT`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(usize)]
pub enum Role {
    Plant = 1,
    Estimator = 2,
    Observer = 3,
    Controller = 4,
    Logger = 5,
    Daq = 6,
    Viewer = 7,
}

impl Role {
    pub const ALL: [Role; 7] =
        [Role::Plant, Role::Estimator, Role::Observer, Role::Controller, Role::Logger, Role::Daq, Role::Viewer];

    pub fn name(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Estimator => "estimator",
            Role::Observer => "observer",
            Role::Controller => "controller",
            Role::Logger => "logger",
            Role::Daq => "daq",
            Role::Viewer => "viewer",
        }
    }

    /// The binary beside `pneuservo`.
    pub fn binary(self) -> &'static str {
        match self {
            Role::Plant => "pneuservo-plant",
            Role::Estimator => "pneuservo-estimator",
            Role::Observer => "pneuservo-observer",
            Role::Controller => "pneuservo-controller",
            Role::Logger => "pneuservo-logger",
            Role::Daq => "pneuservo-daq",
            Role::Viewer => "pneuservo-viewer",
        }
    }

    /// The clock master and the stages a cycle's command goes through (not the logger, not the viewer bridge).
    pub fn in_chain(self) -> bool {
        matches!(self, Role::Plant | Role::Daq | Role::Estimator | Role::Observer | Role::Controller)
    }

    pub fn from_id(id: usize) -> Option<Role> {
        Role::ALL.into_iter().find(|r| *r as usize == id)
    }
}

/// Event ids on [`LIFECYCLE_EVENT`] beyond the roles' "ready".
pub mod lifecycle {
    /// The clock master has run all its cycles (lockstep or a fixed cycle count).
    pub const CLOCK_FINISHED: usize = 32;
    /// The watchdog put the valves into the safe state.
    pub const SAFE_STATE: usize = 33;
    /// Largest id used.
    pub const MAX_ID: usize = 63;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_names_drop_the_prefix() {
        assert_eq!(MEASUREMENT.short_name(), "io/measurement");
        assert_eq!(CONTROLLER_TRACE.short_name(), "controller/trace");
    }
}
