//! Reading a format-4 log: its records as the current [`Record`]s. Version 4 differs in one
//! sample: its `EstimatorState` had no `friction_scale_hat` (the LuGre models then always ran
//! the model's F_st and F_cl, which the header's config names; the field reads as NaN, "not
//! recorded"). Versions 2 and 3 share this state ([`StateV4`]).

use crate::format_v7::StateV7;
use pneuservo_interfaces::{ControllerTrace, CycleHeader, EstimatorState};
use serde::{Deserialize, Serialize};

use crate::format_v6::MeasurementV6;

/// The version this module reads.
pub const VERSION: u32 = 4;

/// Versions 2 to 4's `EstimatorState`, field by field.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct StateV4 {
    pub header: CycleHeader,
    pub x1_m: f64,
    pub x2_m_s: f64,
    pub x3_n: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub disturbance_hat_n: f64,
    pub publish_count: u64,
}

impl From<StateV4> for EstimatorState {
    fn from(s: StateV4) -> EstimatorState {
        StateV7 {
            header: s.header,
            x1_m: s.x1_m,
            x2_m_s: s.x2_m_s,
            x3_n: s.x3_n,
            p1_pa: s.p1_pa,
            p2_pa: s.p2_pa,
            disturbance_hat_n: s.disturbance_hat_n,
            friction_scale_hat: f64::NAN,
            mass_hat_kg: f64::NAN,
            supply_pa: f64::NAN,
            publish_count: s.publish_count,
        }
        .into()
    }
}

crate::old_record::old_record!(RecordV4 { Measurement: MeasurementV6, State: StateV4, Trace: ControllerTrace });

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Record;
    use pneuservo_interfaces::PlantTruth;

    #[derive(Serialize)]
    enum WrittenV4 {
        _Measurement(MeasurementV6),
        _Truth(PlantTruth),
        State(StateV4),
    }

    #[test]
    fn a_version_4_state_reads_with_the_friction_scale_not_recorded() {
        let state = StateV4 { header: CycleHeader::new(9, 5), x2_m_s: 0.25, disturbance_hat_n: -3.0, publish_count: 8, ..StateV4::default() };
        let bytes = postcard::to_stdvec(&WrittenV4::State(state)).expect("encode");
        let Ok(Record::State(s)) = decode(&bytes) else { panic!("a state") };
        assert_eq!((s.header, s.x2_m_s, s.disturbance_hat_n, s.publish_count), (state.header, 0.25, -3.0, 8));
        assert!(s.friction_scale_hat.is_nan());
        // The current state is one f64 longer: version 4 bytes are not a current record.
        assert!(crate::reader::decode_exact::<Record>(&bytes).is_err());
    }
}
