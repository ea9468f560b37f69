//! What the viewer shows of one control cycle.

use pneuservo_core::closed_loop::CycleRecord;

/// One control cycle as the viewer shows it, in the units of DESIGN §6 (SI, pressures absolute).
///
/// The bridge fills one of these per `seq` from the samples of the topics (measurement, truth,
/// estimator, observer, controller command/trace, io status). A value that is not available is
/// `NaN` (e.g. the truth on the rig, the latency in an offline run); that series then simply gets
/// no sample for this cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewerCycle {
    /// Cycle index k, the same number through the whole chain.
    pub seq: u64,
    /// Cycle time from run start, ns (k·Ts).
    pub t_ns: u64,
    /// Reference position x1d, m.
    pub x_ref_m: f64,
    /// Measured position, m.
    pub x_m: f64,
    /// True position (simulator only), m; NaN if none.
    pub x_true_m: f64,
    /// Estimated velocity x2 (the estimator's), m/s.
    pub v_hat_m_s: f64,
    /// True velocity (simulator only), m/s; NaN if none.
    pub v_true_m_s: f64,
    /// Chamber 1 pressure, Pa absolute.
    pub p1_pa: f64,
    /// Chamber 2 pressure, Pa absolute.
    pub p2_pa: f64,
    /// Control signal u (after saturation), V, in [-2.5, 2.5].
    pub u_v: f64,
    /// Valve 1 command, V, in [0, 5].
    pub u1_v: f64,
    /// Valve 2 command, V, in [0, 5].
    pub u2_v: f64,
    /// Estimated friction F̂, N (0 for plain MSS).
    pub friction_hat_n: f64,
    /// True friction (simulator only), N; NaN if none.
    pub friction_true_n: f64,
    /// Sliding surface s1, m.
    pub s1_m: f64,
    /// Sliding surface s2, m/s.
    pub s2_m_s: f64,
    /// Sliding surface s3, N.
    pub s3_n: f64,
    /// Loop latency of this cycle (measurement published → command received), µs; NaN if unknown.
    pub latency_us: f64,
    /// Missed cycles since the start of the run (cumulative count from io/status).
    pub missed_cycles: u64,
}

impl ViewerCycle {
    /// A cycle with every optional value absent (NaN) and the counters at zero.
    pub fn empty(seq: u64, t_ns: u64) -> ViewerCycle {
        ViewerCycle {
            seq,
            t_ns,
            x_ref_m: f64::NAN,
            x_m: f64::NAN,
            x_true_m: f64::NAN,
            v_hat_m_s: f64::NAN,
            v_true_m_s: f64::NAN,
            p1_pa: f64::NAN,
            p2_pa: f64::NAN,
            u_v: f64::NAN,
            u1_v: f64::NAN,
            u2_v: f64::NAN,
            friction_hat_n: f64::NAN,
            friction_true_n: f64::NAN,
            s1_m: f64::NAN,
            s2_m_s: f64::NAN,
            s3_n: f64::NAN,
            latency_us: f64::NAN,
            missed_cycles: 0,
        }
    }

    /// One cycle of an offline run (`pneuservo_core::closed_loop::simulate`): the measurement is
    /// the sensor reading, the truth is the simulator's; an offline run has no loop latency (NaN)
    /// and never misses a cycle.
    pub fn from_record(record: &CycleRecord, period_ns: u64) -> ViewerCycle {
        ViewerCycle {
            seq: record.seq,
            t_ns: record.seq.saturating_mul(period_ns),
            x_ref_m: record.reference.x_m,
            x_m: record.reading.position_m,
            x_true_m: record.truth.state.x_m,
            v_hat_m_s: record.estimate.x2_m_s,
            v_true_m_s: record.truth.state.v_m_s,
            p1_pa: record.reading.p1_pa,
            p2_pa: record.reading.p2_pa,
            u_v: record.control.u_v,
            u1_v: record.control.u1_v,
            u2_v: record.control.u2_v,
            friction_hat_n: record.friction.friction_hat_n,
            friction_true_n: record.truth.friction_n,
            s1_m: record.control.s1_m,
            s2_m_s: record.control.s2_m_s,
            s3_n: record.control.s3_n,
            latency_us: f64::NAN,
            missed_cycles: 0,
        }
    }
}
