//! Reading a format-3 log: its records as the current [`Record`]s. Version 3 differs in one
//! sample: its `ControllerTrace` had no `supply_hat_pa` and `mass_hat_kg` (the law then always
//! used the model's supply and mass, which the header's config names; the fields read as NaN,
//! "not recorded").
//! Version 2's trace is the same as version 3's ([`crate::format_v2`] uses [`TraceV3`]); both
//! have version 4's `EstimatorState` ([`StateV4`]).

use pneuservo_interfaces::{ControllerTrace, CycleHeader};
use serde::{Deserialize, Serialize};

use crate::format_v4::StateV4;
use crate::format_v6::MeasurementV6;

/// The version this module reads.
pub const VERSION: u32 = 3;

/// Versions 2 and 3's `ControllerTrace`, field by field.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct TraceV3 {
    pub header: CycleHeader,
    pub x1d_m: f64,
    pub x1d_dot_m_s: f64,
    pub x1d_ddot_m_s2: f64,
    pub x1d_dddot_m_s3: f64,
    pub s1_m: f64,
    pub s2_m_s: f64,
    pub s3_n: f64,
    pub x2d_m_s: f64,
    pub x2d_dot_m_s2: f64,
    pub x3d_n: f64,
    pub x3d1_dot_n_per_s: f64,
    pub p_term_n_per_s: f64,
    pub u_unsat_v: f64,
    pub friction_hat_n: f64,
    pub mode: u32,
    pub trajectory_generation: u32,
    pub publish_count: u64,
}

impl From<TraceV3> for ControllerTrace {
    fn from(t: TraceV3) -> ControllerTrace {
        ControllerTrace {
            header: t.header,
            x1d_m: t.x1d_m,
            x1d_dot_m_s: t.x1d_dot_m_s,
            x1d_ddot_m_s2: t.x1d_ddot_m_s2,
            x1d_dddot_m_s3: t.x1d_dddot_m_s3,
            s1_m: t.s1_m,
            s2_m_s: t.s2_m_s,
            s3_n: t.s3_n,
            x2d_m_s: t.x2d_m_s,
            x2d_dot_m_s2: t.x2d_dot_m_s2,
            x3d_n: t.x3d_n,
            x3d1_dot_n_per_s: t.x3d1_dot_n_per_s,
            p_term_n_per_s: t.p_term_n_per_s,
            u_unsat_v: t.u_unsat_v,
            friction_hat_n: t.friction_hat_n,
            supply_hat_pa: f64::NAN,
            mass_hat_kg: f64::NAN,
            mode: t.mode,
            trajectory_generation: t.trajectory_generation,
            publish_count: t.publish_count,
        }
    }
}

crate::old_record::old_record!(RecordV3 { Measurement: MeasurementV6, State: StateV4, Trace: TraceV3 });

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Record;
    use pneuservo_interfaces::{ObserverFriction, PlantTruth, ValveCommand};

    #[derive(Serialize)]
    enum WrittenV3 {
        _Measurement(MeasurementV6),
        _Truth(PlantTruth),
        _State(StateV4),
        _Friction(ObserverFriction),
        _Command(ValveCommand),
        Trace(TraceV3),
    }

    #[test]
    fn a_version_3_trace_reads_with_the_supply_not_recorded() {
        let trace = TraceV3 { header: CycleHeader::new(9, 5), s1_m: 0.25, friction_hat_n: -3.0, mode: 2, publish_count: 8, ..TraceV3::default() };
        let bytes = postcard::to_stdvec(&WrittenV3::Trace(trace)).expect("encode");
        let Ok(Record::Trace(t)) = decode(&bytes) else { panic!("a trace") };
        assert_eq!((t.header, t.s1_m, t.friction_hat_n, t.mode, t.publish_count), (trace.header, 0.25, -3.0, 2, 8));
        assert!(t.supply_hat_pa.is_nan() && t.mass_hat_kg.is_nan());
        // The current trace is two f64 longer: version 3 bytes are not a current record.
        assert!(crate::reader::decode_exact::<Record>(&bytes).is_err());
    }
}
