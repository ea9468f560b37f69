//! Opening services and ports: the one place where the QoS of [`crate::topics`] is applied.

use std::fmt::Debug;
use std::path::Path;
use std::time::Duration;

use iceoryx2::node::{Node, NodeBuilder};
use iceoryx2::prelude::{EventId, NodeName, ServiceName, SignalHandlingMode, ZeroCopySend};
use iceoryx2::service::port_factory::event::PortFactory as EventService;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubService;

use crate::domain::{self, DomainError};
use crate::topics::{self, lifecycle, Role, Topic, LIFECYCLE_EVENT};
use crate::variant::Svc;

pub type Publisher<T> = iceoryx2::port::publisher::Publisher<Svc, T, ()>;
pub type Subscriber<T> = iceoryx2::port::subscriber::Subscriber<Svc, T, ()>;
pub type Listener = iceoryx2::port::listener::Listener<Svc>;
pub type Notifier = iceoryx2::port::notifier::Notifier<Svc>;
pub type PubSub<T> = PubSubService<Svc, T, ()>;
pub type Event = EventService<Svc>;

/// Opening a service or port failed; the message names the service.
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    #[error(transparent)]
    Domain(#[from] DomainError),
    #[error("iceoryx2 node `{name}` in domain `{domain}`: {why}")]
    Node { name: String, domain: String, why: String },
    #[error("service `{service}`: {why}")]
    Service { service: String, why: String },
    #[error("waiting on an event listener: {0}")]
    Wait(#[source] iceoryx2::port::listener::ListenerWaitError),
    #[error("a second publisher on `{service}` was refused: at most {max} may publish there ({why}); is another {what} already running in this domain?")]
    PublisherTaken { service: String, max: usize, what: String, why: String },
}

fn service_err(service: &str, why: impl Debug) -> PortError {
    PortError::Service { service: service.to_string(), why: format!("{why:?}") }
}

/// A process's iceoryx2 node in its domain; every service is opened through it.
#[derive(Debug)]
pub struct Ports {
    node: Node<Svc>,
    domain: String,
}

impl Ports {
    /// Creates the node `role` in `domain`. Signal handling is left to `pneuservo-runtime`.
    pub fn new(domain: &str, node_name: &str, iceoryx2_config: Option<&Path>) -> Result<Ports, PortError> {
        let config = domain::iceoryx2_config(domain, iceoryx2_config)?;
        let node_err = |why: String| PortError::Node { name: node_name.to_string(), domain: domain.to_string(), why };
        let name = NodeName::new(node_name).map_err(|e| node_err(format!("{e:?}")))?;
        let node = NodeBuilder::new()
            .config(&config)
            .name(&name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()
            .map_err(|e| node_err(format!("{e:?}")))?;
        Ok(Ports { node, domain: domain.to_string() })
    }

    pub fn domain(&self) -> &str {
        &self.domain
    }

    pub fn node(&self) -> &Node<Svc> {
        &self.node
    }

    /// The publish-subscribe service of a topic, created with the topic's QoS if it is the first.
    pub fn service<T: Debug + ZeroCopySend + 'static>(&self, topic: &Topic<T>) -> Result<PubSub<T>, PortError> {
        let name = ServiceName::new(topic.name).map_err(|e| service_err(topic.name, e))?;
        self.node
            .service_builder(&name)
            .publish_subscribe::<T>()
            .max_publishers(topic.max_publishers)
            .max_subscribers(topics::MAX_SUBSCRIBERS)
            .max_nodes(topics::MAX_NODES)
            .history_size(topic.history)
            .subscriber_max_buffer_size(topics::LOGGER_BUFFER)
            .subscriber_max_borrowed_samples(2)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|e| service_err(topic.name, e))
    }

    pub fn publisher<T: Debug + ZeroCopySend + 'static>(&self, topic: &Topic<T>) -> Result<Publisher<T>, PortError> {
        self.service(topic)?.publisher_builder().create().map_err(|e| {
            let why = format!("{e:?}");
            if why.contains("ExceedsMaxSupportedPublishers") {
                PortError::PublisherTaken { service: topic.name.to_string(), max: topic.max_publishers, what: producer(topic.name).into(), why }
            } else {
                service_err(topic.name, why)
            }
        })
    }

    /// A subscriber with `buffer` samples of receive buffer (at most [`topics::LOGGER_BUFFER`]).
    pub fn subscriber<T: Debug + ZeroCopySend + 'static>(&self, topic: &Topic<T>, buffer: usize) -> Result<Subscriber<T>, PortError> {
        self.service(topic)?
            .subscriber_builder()
            .buffer_size(buffer.clamp(1, topics::LOGGER_BUFFER))
            .create()
            .map_err(|e| service_err(topic.name, e))
    }

    fn event_service(&self, name: &str) -> Result<Event, PortError> {
        let service_name = ServiceName::new(name).map_err(|e| service_err(name, e))?;
        self.node
            .service_builder(&service_name)
            .event()
            .max_notifiers(topics::MAX_NOTIFIERS)
            .max_listeners(topics::MAX_LISTENERS)
            .max_nodes(topics::MAX_NODES)
            .event_id_max_value(lifecycle::MAX_ID)
            .open_or_create()
            .map_err(|e| service_err(name, e))
    }

    fn wake_name<T>(topic: &Topic<T>) -> Result<&'static str, PortError> {
        topic.wake.ok_or_else(|| service_err(topic.name, "the topic has no wake-up event"))
    }

    /// The notifier a topic's publisher rings after each sample.
    pub fn wake_notifier<T>(&self, topic: &Topic<T>) -> Result<Notifier, PortError> {
        let name = Self::wake_name(topic)?;
        self.event_service(name)?.notifier_builder().create().map_err(|e| service_err(name, e))
    }

    /// The listener a consumer of a topic blocks on.
    pub fn wake_listener<T>(&self, topic: &Topic<T>) -> Result<Listener, PortError> {
        let name = Self::wake_name(topic)?;
        self.event_service(name)?.listener_builder().create().map_err(|e| service_err(name, e))
    }

    pub fn lifecycle_notifier(&self) -> Result<Notifier, PortError> {
        self.event_service(LIFECYCLE_EVENT)?.notifier_builder().create().map_err(|e| service_err(LIFECYCLE_EVENT, e))
    }

    pub fn lifecycle_listener(&self) -> Result<Listener, PortError> {
        self.event_service(LIFECYCLE_EVENT)?.listener_builder().create().map_err(|e| service_err(LIFECYCLE_EVENT, e))
    }

    /// Announces on [`LIFECYCLE_EVENT`] that `role` has all its ports.
    pub fn announce_ready(&self, notifier: &Notifier, role: Role) {
        notify(notifier, role as usize);
    }
}

/// The process that publishes on a topic, for "is another ... already running".
fn producer(topic: &str) -> &'static str {
    match topic {
        t if t == topics::MEASUREMENT.name || t == topics::IO_STATUS.name => "plant or DAQ bridge",
        t if t == topics::PLANT_TRUTH.name => "plant",
        t if t == topics::ESTIMATOR_STATE.name => "estimator",
        t if t == topics::OBSERVER_FRICTION.name => "observer",
        t if t == topics::CONTROLLER_COMMAND.name || t == topics::CONTROLLER_TRACE.name => "controller",
        _ => "publisher of this topic",
    }
}

/// Rings `notifier` with event `id`; a failure (no listener yet) is not an error.
pub fn notify(notifier: &Notifier, id: usize) {
    let _ = notifier.notify_with_custom_event_id(EventId::new(id));
}

/// Rings a wake-up notifier.
pub fn wake(notifier: &Notifier) {
    let _ = notifier.notify();
}

/// Blocks on `listener` for at most `timeout`; returns the ids of the events that arrived
/// (empty on timeout, and when a signal interrupted the wait: the caller then looks at the
/// shutdown flag).
pub fn wait_events(listener: &Listener, timeout: Duration, ids: &mut Vec<usize>) -> Result<(), PortError> {
    ids.clear();
    match listener.timed_wait(|activation| ids.push(activation.id.as_value()), timeout) {
        Ok(_) | Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(PortError::Wait(e)),
    }
}

/// Blocks on `listener` until an event arrives or a signal interrupts the wait (a real
/// `sem_wait`, no spinning); returns the ids of the events that arrived (empty when interrupted:
/// the caller then looks at its shutdown flag).
pub fn wait_events_blocking(listener: &Listener, ids: &mut Vec<usize>) -> Result<(), PortError> {
    ids.clear();
    match listener.blocking_wait(|activation| ids.push(activation.id.as_value())) {
        Ok(_) | Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(PortError::Wait(e)),
    }
}

/// Takes the events that are pending, without waiting; for coarse waits (start-up, idle) a
/// caller sleeps between polls, since [`wait_events`] spins through `sched_yield` first.
pub fn poll_events(listener: &Listener, ids: &mut Vec<usize>) -> Result<(), PortError> {
    ids.clear();
    match listener.try_wait(|activation| ids.push(activation.id.as_value())) {
        Ok(_) | Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(PortError::Wait(e)),
    }
}

/// Consumes pending events without blocking.
pub fn drain_events(listener: &Listener) {
    let _ = listener.try_wait(|_| {});
}

/// Connects `publisher` to subscribers that came since and hands them its history.
pub fn update_connections<T: Debug + ZeroCopySend + 'static>(publisher: &Publisher<T>) {
    use iceoryx2::port::update_connections::UpdateConnections;
    // A failure here only delays a late subscriber's history to the next call.
    let _ = publisher.update_connections();
}

/// Subscribers currently connected to a topic's service.
pub fn subscriber_count<T: Debug + ZeroCopySend + 'static>(service: &PubSub<T>) -> usize {
    use iceoryx2::prelude::PortFactory;
    service.dynamic_config().number_of_subscribers()
}

/// Publishers currently connected to a topic's service.
pub fn publisher_count<T: Debug + ZeroCopySend + 'static>(service: &PubSub<T>) -> usize {
    use iceoryx2::prelude::PortFactory;
    service.dynamic_config().number_of_publishers()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refused_publisher_names_the_process_that_owns_the_topic() {
        assert_eq!(producer(topics::ESTIMATOR_STATE.name), "estimator");
        assert_eq!(producer(topics::OBSERVER_FRICTION.name), "observer");
        assert_eq!(producer(topics::CONTROLLER_COMMAND.name), "controller");
        assert_eq!(producer(topics::MEASUREMENT.name), "plant or DAQ bridge");
    }
}
