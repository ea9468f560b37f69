//! Reading a format-7 log: its records as the current [`Record`]s. Version 7 differs in one
//! sample: its `EstimatorState` had no bristle-state filter's friction (the estimator did not
//! publish it; the fields read as NaN, "no such filter"). Versions 4 to 6 convert through it.

use pneuservo_interfaces::{ControllerTrace, CycleHeader, EstimatorState, Measurement};
use serde::{Deserialize, Serialize};

/// The version this module reads.
pub const VERSION: u32 = 7;

/// Version 7's `EstimatorState`, field by field.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct StateV7 {
    pub header: CycleHeader,
    pub x1_m: f64,
    pub x2_m_s: f64,
    pub x3_n: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub disturbance_hat_n: f64,
    pub friction_scale_hat: f64,
    pub mass_hat_kg: f64,
    pub supply_pa: f64,
    pub publish_count: u64,
}

impl From<StateV7> for EstimatorState {
    fn from(s: StateV7) -> EstimatorState {
        EstimatorState {
            header: s.header,
            x1_m: s.x1_m,
            x2_m_s: s.x2_m_s,
            x3_n: s.x3_n,
            p1_pa: s.p1_pa,
            p2_pa: s.p2_pa,
            disturbance_hat_n: s.disturbance_hat_n,
            friction_scale_hat: s.friction_scale_hat,
            mass_hat_kg: s.mass_hat_kg,
            supply_pa: s.supply_pa,
            filter_friction_hat_n: f64::NAN,
            filter_bristle_hat_m: f64::NAN,
            filter_bristle_rate_hat_m_s: f64::NAN,
            publish_count: s.publish_count,
        }
    }
}

crate::old_record::old_record!(RecordV7 { Measurement: Measurement, State: StateV7, Trace: ControllerTrace });

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Record;

    #[derive(Serialize)]
    enum WrittenV7 {
        _Measurement(Measurement),
        _Truth(pneuservo_interfaces::PlantTruth),
        State(StateV7),
    }

    #[test]
    fn a_version_7_state_reads_without_a_bristle_state_filter() {
        let state = StateV7 { header: CycleHeader::new(9, 5), x2_m_s: 0.25, mass_hat_kg: 2.0, supply_pa: 6e5, publish_count: 8, ..StateV7::default() };
        let bytes = postcard::to_stdvec(&WrittenV7::State(state)).expect("encode");
        let Ok(Record::State(s)) = decode(&bytes) else { panic!("a state") };
        assert_eq!((s.header, s.x2_m_s, s.mass_hat_kg, s.supply_pa, s.publish_count), (state.header, 0.25, 2.0, 6e5, 8));
        assert!(s.filter_friction_hat_n.is_nan() && s.filter_bristle_hat_m.is_nan() && s.filter_bristle_rate_hat_m_s.is_nan());
        // The current state is three f64 longer: version 7 bytes are not a current record.
        assert!(crate::reader::decode_exact::<Record>(&bytes).is_err());
    }
}
