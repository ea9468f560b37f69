//! One shape for the per-cycle stages (estimator, observer, controller), after copper-rs's split
//! of a pure task from its runtime (docs/design.md §6): a [`Stage`] declares its topics and implements a
//! pure [`Stage::step`] with no IPC; [`run_stage`] owns the ports, the waiting, seq tracking and
//! gap counting, the side input, publish counts, wake-ups, the lifecycle announcement and the
//! shutdown. A stage is tested by calling `step` with a hand-made [`Cycle`].

mod run;
mod sample;
mod seq;
mod side;

pub use run::{run_stage, StageError, StageStats};
pub use sample::{Never, Sample};
pub use seq::{SeqEvent, SeqTracker};
pub use side::{SideInput, SideWait};

use pneuservo_interfaces::samples::CycleHeader;
use pneuservo_interfaces::topics::{Role, Topic};

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;

use crate::trajectory::TrajectorySchedule;

/// Which of the inputs that queued up since the last wake-up a stage steps on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputPolicy {
    /// Every one, in seq order: the stage has state that must see each cycle.
    Every,
    /// Only the newest: the older ones are superseded (a command for them would be late anyway).
    Newest,
}

/// What the runtime knows of the cycle besides the input itself.
#[derive(Debug, Clone, Copy)]
pub struct Cycle<'a> {
    /// The input's header: the cycle the output belongs to.
    pub header: CycleHeader,
    /// The operator's trajectories; empty unless the stage sets [`Stage::FOLLOWS_TRAJECTORY`].
    pub trajectory: &'a TrajectorySchedule,
    /// Seq of the newest measurement of the clock master (None unless the stage sets
    /// [`Stage::WATCHES_MEASUREMENT`], or none came yet): an input older than it is stale.
    pub newest_measurement: Option<u64>,
}

/// Why a stage publishes nothing for a cycle; the runtime counts each reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Skip {
    /// A newer cycle has begun, or this one was answered already.
    Stale,
    /// No trajectory applies at this cycle yet.
    NoReference,
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutput<O, T> {
    /// `output` goes to [`Stage::OUTPUT`] (and wakes its consumers), `trace` first to
    /// [`Stage::TRACE`] (dropped if the stage declares none).
    Publish { output: O, trace: Option<T> },
    Skip(Skip),
}

/// A per-cycle stage: input topic → output topic(s), with no IPC of its own.
pub trait Stage {
    type Input: Sample;
    type Output: Sample;
    /// A second output without wake-up ([`Never`] if none).
    type Trace: Sample;
    /// The side input of the same cycle ([`Never`] if none).
    type Side: Sample;

    /// The node name and the lifecycle id.
    const ROLE: Role;
    const INPUT: Topic<Self::Input>;
    const OUTPUT: Topic<Self::Output>;
    const TRACE: Option<Topic<Self::Trace>> = None;
    const SIDE: Option<Topic<Self::Side>> = None;
    const INPUT_POLICY: InputPolicy = InputPolicy::Every;
    /// Follow `operator/trajectory` into [`Cycle::trajectory`].
    const FOLLOWS_TRAJECTORY: bool = false;
    /// Watch `io/measurement` for [`Cycle::newest_measurement`].
    const WATCHES_MEASUREMENT: bool = false;

    /// One cycle. `side` is the side input of this very cycle, None when it is missing or late
    /// (or [`Stage::side_wait`] did not ask for it).
    fn step(&mut self, cycle: &Cycle<'_>, input: &Self::Input, side: Option<&Self::Side>) -> StepOutput<Self::Output, Self::Trace>;

    /// The input's seq went back (a new run of the clock master): start afresh.
    fn reset(&mut self);

    /// Whether, and how long, the runtime waits for this cycle's side input before `step`. Asked
    /// only if [`Stage::SIDE`] is set; None: `step` gets no side input (the cycle will be
    /// skipped, or the stage does not use one in this configuration).
    fn side_wait(&self, cycle: &Cycle<'_>, input: &Self::Input) -> Option<SideWait> {
        let _ = (cycle, input);
        None
    }

    /// The config this stage runs, if it follows the live changes of `operator/change`
    /// (`pneuservo set`); None (the default): it follows none.
    fn live_config(&self) -> Option<&Config> {
        None
    }

    /// A live change is in force from this cycle, `seq`: called before the cycle's
    /// [`Stage::side_wait`] and [`Stage::step`] with the new config and its parameters.
    fn retune(&mut self, config: &Config, params: &Params, seq: u64) {
        let _ = (config, params, seq);
    }

    /// Called once the ports exist and the stage has announced itself (to log its start).
    fn started(&self, domain: &str) {
        let _ = domain;
    }
}
