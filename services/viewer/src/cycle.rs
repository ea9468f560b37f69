//! What the viewer shows of one control cycle.

use pneuservo_core::simulation::closed_loop::CycleRecord;
use pneuservo_interfaces::samples::NO_LATENCY;
use pneuservo_runlog::JoinedCycle;
use pneuservo_runtime::convert::ValveCommandExt;

/// One control cycle as the viewer shows it, in the units of docs/design.md §6 (SI, pressures absolute).
///
/// A projection of the samples of one `seq` (measurement, truth, estimator, observer, controller
/// command/trace, io status) as joined by [`pneuservo_runlog`]: live, from a log, or from an offline
/// run alike, so all their recordings hold the same values. A value that is not available is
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
    /// Supply pressure, Pa absolute; NaN where none is measured.
    pub supply_pa: f64,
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
    /// The Kalman filter's d̂, the force its model does not explain, which the law adds to F̂, N;
    /// NaN if not recorded.
    pub disturbance_hat_n: f64,
    /// The bristle-state filter's friction, which the compensator takes where the map is steep,
    /// N; NaN without that filter.
    pub filter_friction_hat_n: f64,
    /// The supply pressure the law's B used (p̂_s where adapted), Pa absolute; NaN if not recorded.
    pub supply_hat_pa: f64,
    /// The law's M (M̂ where adapted), kg; NaN if not recorded.
    pub mass_hat_kg: f64,
    /// The scale of F_st and F_cl the LuGre models ran with (θ̂_F where adapted); NaN if not recorded.
    pub friction_scale_hat: f64,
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
            supply_pa: f64::NAN,
            u_v: f64::NAN,
            u1_v: f64::NAN,
            u2_v: f64::NAN,
            friction_hat_n: f64::NAN,
            friction_true_n: f64::NAN,
            disturbance_hat_n: f64::NAN,
            filter_friction_hat_n: f64::NAN,
            supply_hat_pa: f64::NAN,
            mass_hat_kg: f64::NAN,
            friction_scale_hat: f64::NAN,
            s1_m: f64::NAN,
            s2_m_s: f64::NAN,
            s3_n: f64::NAN,
            latency_us: f64::NAN,
            missed_cycles: 0,
        }
    }

    /// The viewer's values of a joined cycle; a topic it lacks leaves its values absent.
    pub fn from_joined(c: &JoinedCycle, period_ns: u64) -> ViewerCycle {
        let mut v = ViewerCycle::empty(c.seq, c.seq.saturating_mul(period_ns));
        if let Some(m) = &c.measurement {
            (v.x_m, v.p1_pa, v.p2_pa, v.supply_pa) = (m.position_m, m.p1_pa, m.p2_pa, m.supply_pa);
        }
        if let Some(t) = &c.truth {
            (v.x_true_m, v.v_true_m_s, v.friction_true_n) = (t.x_m, t.v_m_s, t.friction_n);
        }
        if let Some(s) = &c.state {
            (v.v_hat_m_s, v.friction_scale_hat) = (s.x2_m_s, s.friction_scale_hat);
            (v.disturbance_hat_n, v.filter_friction_hat_n) = (s.disturbance_hat_n, s.filter_friction_hat_n);
        }
        if let Some(f) = &c.friction {
            v.friction_hat_n = f.friction_hat_n;
        }
        if let Some(cmd) = &c.command {
            [v.u1_v, v.u2_v] = cmd.valve_pair_v();
            v.u_v = cmd.u_v;
        }
        if let Some(t) = &c.trace {
            v.x_ref_m = t.x1d_m;
            // What the controller actually used wins over the observer's estimate.
            v.friction_hat_n = t.friction_hat_n;
            (v.s1_m, v.s2_m_s, v.s3_n) = (t.s1_m, t.s2_m_s, t.s3_n);
            (v.supply_hat_pa, v.mass_hat_kg) = (t.supply_hat_pa, t.mass_hat_kg);
        }
        if let Some(s) = &c.status {
            v.latency_us = if s.command_latency_ns == NO_LATENCY { f64::NAN } else { s.command_latency_ns as f64 / 1e3 };
            v.missed_cycles = s.missed_cycles;
        }
        v
    }

    /// One cycle of an offline run (`pneuservo_core::simulation::closed_loop::simulate`), through the same
    /// projection: the measurement is the sensor reading, the truth is the simulator's; an
    /// offline run has no loop latency (NaN) and never misses a cycle.
    pub fn from_record(record: &CycleRecord, period_ns: u64) -> ViewerCycle {
        ViewerCycle::from_joined(&JoinedCycle::from_record(record, period_ns), period_ns)
    }
}
