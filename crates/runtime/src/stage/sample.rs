//! What the runtime needs to know of a sample it moves for a stage: the cycle it belongs to and
//! how its `publish_count` is stamped.

use std::fmt::Debug;

use pneuservo_interfaces::samples::{ControllerTrace, CycleHeader, EstimatorState, Measurement, ObserverFriction, ValveCommand};
use pneuservo_interfaces::ZeroCopySend;

/// A per-cycle sample a stage takes in or puts out.
pub trait Sample: Copy + Debug + ZeroCopySend + 'static {
    fn header(&self) -> CycleHeader;

    /// Stamps the publisher's count. `published_before` is how many main outputs this stage
    /// published before this one; each sample type documents whether it counts itself.
    fn set_publish_count(&mut self, published_before: u64) {
        let _ = published_before;
    }

    /// The first cycle of a clock master started again mid-run: the cycles before it were never
    /// run, so a stage's state from before says nothing of the plant now.
    fn resumed(&self) -> bool {
        false
    }
}

impl Sample for Measurement {
    fn header(&self) -> CycleHeader {
        self.header
    }

    fn resumed(&self) -> bool {
        self.status.contains(pneuservo_interfaces::samples::CycleFlags::RESUMED)
    }
}

impl Sample for EstimatorState {
    fn header(&self) -> CycleHeader {
        self.header
    }
    /// This one included.
    fn set_publish_count(&mut self, published_before: u64) {
        self.publish_count = published_before + 1;
    }
}

impl Sample for ObserverFriction {
    fn header(&self) -> CycleHeader {
        self.header
    }
    /// This one included.
    fn set_publish_count(&mut self, published_before: u64) {
        self.publish_count = published_before + 1;
    }
}

impl Sample for ValveCommand {
    fn header(&self) -> CycleHeader {
        self.header
    }
    /// Before this one.
    fn set_publish_count(&mut self, published_before: u64) {
        self.publish_count = published_before;
    }
}

impl Sample for ControllerTrace {
    fn header(&self) -> CycleHeader {
        self.header
    }
    /// Before this one (the trace goes out with its command).
    fn set_publish_count(&mut self, published_before: u64) {
        self.publish_count = published_before;
    }
}

/// The side input or trace of a stage that has none: no value of it exists, so no port of it is
/// ever opened and no code path carrying one can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Never {}

// SAFETY: an uninhabited type is never written to or read from shared memory.
unsafe impl ZeroCopySend for Never {}

impl Sample for Never {
    fn header(&self) -> CycleHeader {
        match *self {}
    }
}
