//! A stage's side input: the sample of another topic that belongs to the same cycle as the main
//! input (the controller's friction estimate of the state's seq). It is waited for, but never
//! longer than the stage allows: a missing or late side input is `None`, and the stage falls back.

use std::time::{Duration, Instant};

use pneuservo_interfaces::ports::{self, Listener, Ports, PubSub, Subscriber};
use pneuservo_interfaces::topics::{Topic, STAGE_BUFFER};

use super::run::StageError;
use super::sample::Sample;
use crate::signals::POLL_SHUTDOWN;
use crate::stop::Stop;

/// How long to wait for the side input of a cycle once its main input is there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SideWait {
    /// Lockstep: as long as its publisher exists (the run must not depend on timing).
    WhilePublished,
    /// Real time: at most this long after the main input arrived.
    For(Duration),
}

/// The side input's ports, and a sample of a later cycle kept for the call that wants it.
#[derive(Debug)]
pub struct SideInput<T: Sample> {
    topic: &'static str,
    service: PubSub<T>,
    subscriber: Subscriber<T>,
    wake: Listener,
    pending: Option<T>,
    events: Vec<usize>,
}

impl<T: Sample> SideInput<T> {
    pub fn open(ports: &Ports, topic: &Topic<T>) -> Result<SideInput<T>, StageError> {
        let service = ports.service(topic)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(STAGE_BUFFER)
            .create()
            .map_err(|e| StageError::Port { topic: topic.name, why: e.to_string() })?;
        let wake = ports.wake_listener(topic)?;
        Ok(SideInput { topic: topic.name, service, subscriber, wake, pending: None, events: Vec::new() })
    }

    /// The sample of cycle `seq`, or None if it is missing: its publisher is not running, it was
    /// not in time, or it skipped the cycle (a later one is there already), or `stop` was set.
    pub fn fetch(&mut self, seq: u64, wait: SideWait, stop: &Stop) -> Result<Option<T>, StageError> {
        let started = Instant::now();
        loop {
            if let Some(p) = self.pending.take() {
                if p.header().seq == seq {
                    return Ok(Some(p));
                }
                if p.header().seq > seq {
                    self.pending = Some(p);
                    return Ok(None);
                }
            }
            while let Some(sample) = self.subscriber.receive().map_err(|e| StageError::Receive { topic: self.topic, why: e.to_string() })? {
                let s = *sample.payload();
                if s.header().seq == seq {
                    return Ok(Some(s));
                }
                if s.header().seq > seq {
                    self.pending = Some(s);
                    return Ok(None);
                }
            }
            if stop.requested() {
                return Ok(None);
            }
            let timeout = match wait {
                SideWait::WhilePublished => {
                    if ports::publisher_count(&self.service) == 0 {
                        return Ok(None);
                    }
                    POLL_SHUTDOWN
                }
                SideWait::For(limit) => match limit.checked_sub(started.elapsed()) {
                    Some(left) if !left.is_zero() => left.min(POLL_SHUTDOWN),
                    _ => return Ok(None),
                },
            };
            ports::wait_events(&self.wake, timeout, &mut self.events).map_err(|source| StageError::Wait { topic: self.topic, source })?;
        }
    }
}
