//! Reading a format-6 log: its records as the current [`Record`]s. Version 6 differs in two
//! samples: its `Measurement` and its `EstimatorState` had no `supply_pa` (no supply channel
//! was read then; the field reads as NaN, "not measured"). Versions 2 to 5 share this
//! measurement ([`MeasurementV6`]).

use crate::format_v7::StateV7;
use pneuservo_interfaces::samples::CycleFlags;
use pneuservo_interfaces::{ControllerTrace, CycleHeader, EstimatorState, Measurement};
use serde::{Deserialize, Serialize};


/// The version this module reads.
pub const VERSION: u32 = 6;

/// Versions 2 to 6's `Measurement`, field by field.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct MeasurementV6 {
    pub header: CycleHeader,
    pub position_m: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub velocity_m_s: f64,
    pub status: CycleFlags,
    pub reserved: u32,
}

impl From<MeasurementV6> for Measurement {
    fn from(m: MeasurementV6) -> Measurement {
        Measurement {
            header: m.header,
            position_m: m.position_m,
            p1_pa: m.p1_pa,
            p2_pa: m.p2_pa,
            velocity_m_s: m.velocity_m_s,
            supply_pa: f64::NAN,
            status: m.status,
            reserved: m.reserved,
        }
    }
}

/// Version 6's `EstimatorState`, field by field.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct StateV6 {
    pub header: CycleHeader,
    pub x1_m: f64,
    pub x2_m_s: f64,
    pub x3_n: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub disturbance_hat_n: f64,
    pub friction_scale_hat: f64,
    pub mass_hat_kg: f64,
    pub publish_count: u64,
}

impl From<StateV6> for EstimatorState {
    fn from(s: StateV6) -> EstimatorState {
        StateV7 {
            header: s.header,
            x1_m: s.x1_m,
            x2_m_s: s.x2_m_s,
            x3_n: s.x3_n,
            p1_pa: s.p1_pa,
            p2_pa: s.p2_pa,
            disturbance_hat_n: s.disturbance_hat_n,
            friction_scale_hat: s.friction_scale_hat,
            mass_hat_kg: s.mass_hat_kg,
            supply_pa: f64::NAN,
            publish_count: s.publish_count,
        }
        .into()
    }
}

crate::old_record::old_record!(RecordV6 { Measurement: MeasurementV6, State: StateV6, Trace: ControllerTrace });

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Record;
    use pneuservo_interfaces::PlantTruth;

    #[derive(Serialize)]
    enum WrittenV6 {
        Measurement(MeasurementV6),
        _Truth(PlantTruth),
        State(StateV6),
    }

    #[test]
    fn a_version_6_measurement_and_state_read_with_the_supply_not_measured() {
        let m = MeasurementV6 { header: CycleHeader::new(4, 2), position_m: 0.1, p1_pa: 3e5, status: CycleFlags::SIMULATED, ..MeasurementV6::default() };
        let bytes = postcard::to_stdvec(&WrittenV6::Measurement(m)).expect("encode");
        let Ok(Record::Measurement(read)) = decode(&bytes) else { panic!("a measurement") };
        assert_eq!((read.header, read.position_m, read.p1_pa, read.status), (m.header, 0.1, 3e5, CycleFlags::SIMULATED));
        assert!(read.supply_pa.is_nan());
        // The current measurement is one f64 longer: version 6 bytes are not a current record.
        assert!(crate::reader::decode_exact::<Record>(&bytes).is_err());

        let state = StateV6 { header: CycleHeader::new(9, 5), x2_m_s: 0.25, mass_hat_kg: 2.0, publish_count: 8, ..StateV6::default() };
        let bytes = postcard::to_stdvec(&WrittenV6::State(state)).expect("encode");
        let Ok(Record::State(s)) = decode(&bytes) else { panic!("a state") };
        assert_eq!((s.header, s.x2_m_s, s.mass_hat_kg, s.publish_count), (state.header, 0.25, 2.0, 8));
        assert!(s.supply_pa.is_nan());
    }
}
