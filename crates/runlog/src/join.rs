//! The one join of the samples of a control cycle by `seq`: [`Log::cycles`] over a log's
//! records, [`CycleJoin`] for the live viewer, which hands out a cycle once it is complete. The
//! CSV of `log export`, the launcher's reports and the viewer's cycles are projections of a
//! [`JoinedCycle`] (see `projection.rs`).

use std::collections::{btree_map, BTreeMap};

use pneuservo_interfaces::{ControllerTrace, EstimatorState, IoStatus, Measurement, ObserverFriction, PlantTruth, ValveCommand};

use crate::reader::Log;
use crate::record::Record;
use crate::topics::Topics;

/// The samples of one cycle; `None` where the log (or the live bridge) has none of a topic. A
/// topic sent twice for a cycle keeps its last sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JoinedCycle {
    pub seq: u64,
    pub measurement: Option<Measurement>,
    pub truth: Option<PlantTruth>,
    pub state: Option<EstimatorState>,
    pub friction: Option<ObserverFriction>,
    pub command: Option<ValveCommand>,
    pub trace: Option<ControllerTrace>,
    pub status: Option<IoStatus>,
}

impl JoinedCycle {
    pub fn new(seq: u64) -> JoinedCycle {
        JoinedCycle { seq, ..JoinedCycle::default() }
    }

    /// The topics this cycle has a sample of.
    pub fn present(&self) -> Topics {
        let has = |present: bool, t: Topics| if present { t } else { Topics::NONE };
        has(self.measurement.is_some(), Topics::MEASUREMENT)
            | has(self.truth.is_some(), Topics::TRUTH)
            | has(self.state.is_some(), Topics::STATE)
            | has(self.friction.is_some(), Topics::FRICTION)
            | has(self.command.is_some(), Topics::COMMAND)
            | has(self.trace.is_some(), Topics::TRACE)
            | has(self.status.is_some(), Topics::STATUS)
    }

    /// The topics this cycle has no sample of.
    pub fn missing(&self) -> Topics {
        Topics::ALL.minus(self.present())
    }
}

/// A sample of one of the per-cycle topics.
pub trait CycleSample: Copy {
    /// The clock master's io/status: the last sample of a cycle it publishes.
    const IS_STATUS: bool = false;
    fn seq(&self) -> u64;
    fn store(self, cycle: &mut JoinedCycle);
}

macro_rules! cycle_sample {
    ($($ty:ty => $field:ident),* $(,)?) => {$(
        impl CycleSample for $ty {
            fn seq(&self) -> u64 {
                self.header.seq
            }
            fn store(self, cycle: &mut JoinedCycle) {
                cycle.$field = Some(self);
            }
        }
    )*};
}

cycle_sample!(
    Measurement => measurement,
    PlantTruth => truth,
    EstimatorState => state,
    ObserverFriction => friction,
    ValveCommand => command,
    ControllerTrace => trace,
);

impl CycleSample for IoStatus {
    const IS_STATUS: bool = true;
    fn seq(&self) -> u64 {
        self.header.seq
    }
    fn store(self, cycle: &mut JoinedCycle) {
        cycle.status = Some(self);
    }
}

/// Cycles being joined, by `seq`.
#[derive(Debug, Default)]
pub struct CycleJoin {
    open: BTreeMap<u64, JoinedCycle>,
    /// Newest `seq` the clock master has reported on io/status.
    newest_status: Option<u64>,
    /// Highest `seq` already handed out: later samples of it are too late and dropped.
    emitted_up_to: Option<u64>,
    late: u64,
}

/// Joined cycles in `seq` order.
#[derive(Debug)]
pub struct Cycles(btree_map::IntoValues<u64, JoinedCycle>);

impl Iterator for Cycles {
    type Item = JoinedCycle;
    fn next(&mut self) -> Option<JoinedCycle> {
        self.0.next()
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        self.0.size_hint()
    }
}

impl ExactSizeIterator for Cycles {}

impl CycleJoin {
    pub fn new() -> CycleJoin {
        CycleJoin::default()
    }

    /// Adds a sample to its cycle; a sample of a cycle already handed out is counted as late.
    pub fn push<S: CycleSample>(&mut self, sample: &S) {
        let seq = sample.seq();
        if S::IS_STATUS {
            self.newest_status = Some(self.newest_status.map_or(seq, |n| n.max(seq)));
        }
        if self.emitted_up_to.is_some_and(|e| seq <= e) {
            self.late += 1;
            return;
        }
        sample.store(self.open.entry(seq).or_insert_with(|| JoinedCycle::new(seq)));
    }

    /// Adds a logged sample (records of no cycle, trajectories and stats, are passed over).
    pub fn push_record(&mut self, record: &Record) {
        match record {
            Record::Measurement(s) => self.push(s),
            Record::Truth(s) => self.push(s),
            Record::State(s) => self.push(s),
            Record::Friction(s) => self.push(s),
            Record::Command(s) => self.push(s),
            Record::Trace(s) => self.push(s),
            Record::Status(s) => self.push(s),
            Record::Trajectory(_) | Record::Stats(_) | Record::Change(_) => {}
        }
    }

    /// Cycles that are done: the clock master reports a cycle's status only after its command
    /// came (or its deadline passed), so a cycle `lag` cycles older than the newest status has
    /// all its samples, whatever order the subscribers were drained in.
    pub fn ready(&mut self, lag: u64) -> Cycles {
        let Some(limit) = self.newest_status.and_then(|n| n.checked_sub(lag)) else { return Cycles(BTreeMap::new().into_values()) };
        let rest = self.open.split_off(&limit.saturating_add(1));
        let done = std::mem::replace(&mut self.open, rest);
        self.hand_out(done)
    }

    /// Every cycle still open (at the end of a run or of a log).
    pub fn drain_all(&mut self) -> Cycles {
        let done = std::mem::take(&mut self.open);
        self.hand_out(done)
    }

    fn hand_out(&mut self, done: BTreeMap<u64, JoinedCycle>) -> Cycles {
        if let Some((&last, _)) = done.last_key_value() {
            self.emitted_up_to = Some(self.emitted_up_to.map_or(last, |e| e.max(last)));
        }
        Cycles(done.into_values())
    }

    /// Cycles being joined.
    pub fn open_cycles(&self) -> usize {
        self.open.len()
    }

    /// Samples that came after their cycle had been handed out.
    pub fn late(&self) -> u64 {
        self.late
    }
}

impl Log {
    /// The log's samples joined into cycles, in `seq` order, whatever order the logger wrote
    /// the topics in.
    pub fn cycles(&self) -> Cycles {
        let mut join = CycleJoin::new();
        for record in &self.records {
            join.push_record(record);
        }
        join.drain_all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_interfaces::CycleHeader;

    #[test]
    fn joins_by_seq_and_waits_for_the_status_lag() {
        let mut join = CycleJoin::new();
        for seq in 0..10u64 {
            let header = CycleHeader::new(seq, 1_000_000);
            join.push(&Measurement { header, position_m: seq as f64, ..Default::default() });
            join.push(&ValveCommand { header, u_v: 1.0, ..Default::default() });
            join.push(&IoStatus { header, command_latency_ns: 20_000, ..Default::default() });
        }
        let done: Vec<JoinedCycle> = join.ready(2).collect();
        assert_eq!(done.iter().map(|c| c.seq).collect::<Vec<_>>(), (0..=7).collect::<Vec<_>>());
        assert_eq!(done[3].measurement.map(|m| m.position_m), Some(3.0));
        assert_eq!(done[3].missing(), Topics::TRUTH | Topics::STATE | Topics::FRICTION | Topics::TRACE);
        // A sample of a cycle already handed out is counted, not reopened.
        join.push(&Measurement { header: CycleHeader::new(5, 1_000_000), ..Default::default() });
        assert_eq!(join.late(), 1);
        assert_eq!(join.drain_all().len(), 2);
    }

    #[test]
    fn a_log_joins_whatever_order_its_topics_were_written_in() {
        let header = |seq| CycleHeader::new(seq, 1_000);
        let records = vec![
            Record::Command(ValveCommand { header: header(1), ..Default::default() }),
            Record::Measurement(Measurement { header: header(0), ..Default::default() }),
            Record::Measurement(Measurement { header: header(1), ..Default::default() }),
            Record::Stats(crate::LoggerStats { records: 3, topics: Vec::new() }),
        ];
        let log = Log { header: crate::header::tests::header(), records, end: crate::LogEnd::Clean };
        let cycles: Vec<JoinedCycle> = log.cycles().collect();
        assert_eq!(cycles.len(), 2);
        assert_eq!(cycles[0].present(), Topics::MEASUREMENT);
        assert_eq!(cycles[1].present(), Topics::MEASUREMENT | Topics::COMMAND);
    }
}
