//! A cycle of the offline simulation as the samples the process set would have published for
//! it: the offline run then goes through the same projections as a logged one.

use pneuservo_core::simulation::closed_loop::CycleRecord;
use pneuservo_interfaces::{CommandMode, ControllerTrace, CycleFlags, CycleHeader, EstimatorState, Measurement, ObserverFriction, PlantTruth, ValveCommand};
use pneuservo_runtime::convert::{ControllerTraceExt, FromCore, MeasurementExt, ValveCommandExt};

use crate::join::JoinedCycle;

impl JoinedCycle {
    /// The samples of `record` (the same field copies as the stages make). It has no io/status:
    /// an offline run has no loop latency and never misses a cycle. The modes (MSS), the status
    /// flags (none) and the trajectory generation (0) are what no projection reads.
    pub fn from_record(record: &CycleRecord, period_ns: u64) -> JoinedCycle {
        let header = CycleHeader::new(record.seq, period_ns);
        JoinedCycle {
            seq: record.seq,
            measurement: Some(Measurement::from_reading(header, &record.reading, CycleFlags::empty())),
            truth: Some(PlantTruth::from_core(header, &record.truth)),
            state: Some(EstimatorState::from_core(header, &record.estimate)),
            friction: Some(ObserverFriction::from_core(header, &record.friction)),
            command: Some(ValveCommand::from_control(header, &record.control, CommandMode::Mss)),
            trace: Some(ControllerTrace::from_control(header, &record.reference, &record.control, record.friction.friction_hat_n, CommandMode::Mss, 0)),
            status: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_core::config::Config;
    use pneuservo_core::config::params::Params;
    use pneuservo_core::trajectory::Trajectory;

    /// The offline run's own row (core) and the projection of its joined cycle agree bit for bit:
    /// the CSV of `log export` and of `sim --csv` are one projection.
    #[test]
    fn an_offline_cycle_projects_to_the_row_core_writes() {
        let params = Params::designed(&Config::default()).expect("params");
        let trajectory = Trajectory::parse("sine:0.15,0.1,0.5").expect("trajectory");
        let run = pneuservo_core::simulation::closed_loop::simulate(&params, &trajectory, Some(0.2)).expect("run");
        for record in &run.records {
            let joined = JoinedCycle::from_record(record, params.period.ns);
            let row = joined.trace_row(&params.period).expect("a whole chain");
            assert_eq!(pneuservo_core::simulation::trace::to_csv(&[row]), pneuservo_core::simulation::trace::to_csv(&[record.trace_row()]), "seq {}", record.seq);
            assert_eq!(joined.metric_sample(&params.period), Ok(record.metric_sample()), "seq {}", record.seq);
        }
    }
}
