//! Reading a format-5 log: its records as the current [`Record`]s. Version 5 differs in one
//! sample: its `EstimatorState` had no `mass_hat_kg` (the Kalman filter then always ran the
//! model's mass, and the law's M̂ is in the controller's trace; the field reads as NaN, "not
//! recorded").

use crate::format_v7::StateV7;
use pneuservo_interfaces::{ControllerTrace, CycleHeader, EstimatorState};
use serde::{Deserialize, Serialize};

use crate::format_v6::MeasurementV6;

/// The version this module reads.
pub const VERSION: u32 = 5;

/// Version 5's `EstimatorState`, field by field.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct StateV5 {
    pub header: CycleHeader,
    pub x1_m: f64,
    pub x2_m_s: f64,
    pub x3_n: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub disturbance_hat_n: f64,
    pub friction_scale_hat: f64,
    pub publish_count: u64,
}

impl From<StateV5> for EstimatorState {
    fn from(s: StateV5) -> EstimatorState {
        StateV7 {
            header: s.header,
            x1_m: s.x1_m,
            x2_m_s: s.x2_m_s,
            x3_n: s.x3_n,
            p1_pa: s.p1_pa,
            p2_pa: s.p2_pa,
            disturbance_hat_n: s.disturbance_hat_n,
            friction_scale_hat: s.friction_scale_hat,
            mass_hat_kg: f64::NAN,
            supply_pa: f64::NAN,
            publish_count: s.publish_count,
        }
        .into()
    }
}

crate::old_record::old_record!(RecordV5 { Measurement: MeasurementV6, State: StateV5, Trace: ControllerTrace });

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Record;
    use pneuservo_interfaces::PlantTruth;

    #[derive(Serialize)]
    enum WrittenV5 {
        _Measurement(MeasurementV6),
        _Truth(PlantTruth),
        State(StateV5),
    }

    #[test]
    fn a_version_5_state_reads_with_the_mass_not_recorded() {
        let state = StateV5 { header: CycleHeader::new(9, 5), x2_m_s: 0.25, disturbance_hat_n: -3.0, friction_scale_hat: 1.5, publish_count: 8, ..StateV5::default() };
        let bytes = postcard::to_stdvec(&WrittenV5::State(state)).expect("encode");
        let Ok(Record::State(s)) = decode(&bytes) else { panic!("a state") };
        assert_eq!((s.header, s.x2_m_s, s.disturbance_hat_n, s.friction_scale_hat, s.publish_count), (state.header, 0.25, -3.0, 1.5, 8));
        assert!(s.mass_hat_kg.is_nan());
        // The current state is one f64 longer: version 5 bytes are not a current record.
        assert!(crate::reader::decode_exact::<Record>(&bytes).is_err());
    }
}
