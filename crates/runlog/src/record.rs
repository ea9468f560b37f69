//! What a log holds after its header: one record per logged sample, and the logger's own.

use pneuservo_interfaces::topics::{CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, IO_STATUS, MEASUREMENT, OBSERVER_FRICTION, PLANT_TRUTH};
use pneuservo_interfaces::{
    ControllerTrace, EstimatorState, IoStatus, Measurement, ObserverFriction, OperatorChange, OperatorTrajectory, PlantTruth, ValveCommand,
};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryRecord {
    pub generation: u64,
    pub start_seq: u64,
    pub spec: String,
}

impl From<&OperatorTrajectory> for TrajectoryRecord {
    fn from(t: &OperatorTrajectory) -> Self {
        TrajectoryRecord { generation: t.generation, start_seq: t.header.seq, spec: t.spec_str().to_string() }
    }
}

/// A live parameter change published to the set (`pneuservo set`): its generation, the cycle it
/// is in force from, and its document (`pneuservo_core::config::live::ChangeDocument` as TOML:
/// the changed keys as a config layer and the design resolved for the result).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChangeRecord {
    pub generation: u64,
    pub start_seq: u64,
    pub text: String,
}

impl From<&OperatorChange> for ChangeRecord {
    fn from(c: &OperatorChange) -> Self {
        ChangeRecord { generation: c.generation, start_seq: c.header.seq, text: c.text_str().to_string() }
    }
}

/// Samples lost on one topic, as the logger counted them from seq gaps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicLoss {
    pub topic: String,
    pub received: u64,
    pub lost: u64,
}

/// Written by the logger when it stops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoggerStats {
    pub records: u64,
    pub topics: Vec<TopicLoss>,
}

/// One logged sample. The order of the variants is part of the format (postcard writes the
/// index): append, never reorder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Record {
    Measurement(Measurement),
    Truth(PlantTruth),
    State(EstimatorState),
    Friction(ObserverFriction),
    Command(ValveCommand),
    Trace(ControllerTrace),
    Status(IoStatus),
    Trajectory(TrajectoryRecord),
    Stats(LoggerStats),
    Change(ChangeRecord),
}

impl Record {
    /// The topic's short name and the sample's sequence number: `seq` for the clock master's
    /// topics (published every cycle), the publish count for the stages' (a stage can skip a cycle
    /// it never received, which is no loss of the log).
    pub fn topic_seq(&self) -> Option<(&'static str, u64)> {
        Some(match self {
            Record::Measurement(s) => (MEASUREMENT.short_name(), s.header.seq),
            Record::Truth(s) => (PLANT_TRUTH.short_name(), s.header.seq),
            Record::State(s) => (ESTIMATOR_STATE.short_name(), s.publish_count),
            Record::Friction(s) => (OBSERVER_FRICTION.short_name(), s.publish_count),
            Record::Command(s) => (CONTROLLER_COMMAND.short_name(), s.publish_count),
            Record::Trace(s) => (CONTROLLER_TRACE.short_name(), s.publish_count),
            Record::Status(s) => (IO_STATUS.short_name(), s.header.seq),
            Record::Trajectory(_) | Record::Stats(_) | Record::Change(_) => return None,
        })
    }
}
