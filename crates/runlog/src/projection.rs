//! A joined cycle as the row of `pneuservo sim --csv` (core::trace) and as a metrics sample:
//! what `log export` writes and the launcher's reports measure.

use pneuservo_core::simulation::metrics::MetricSample;
use pneuservo_core::config::params::Period;
use pneuservo_core::model::gas::valve_pair_v;
use pneuservo_core::simulation::trace::TraceRow;
use pneuservo_interfaces::{ControllerTrace, EstimatorState, ValveCommand};

use crate::join::JoinedCycle;
use crate::topics::Topics;

/// The topics a row needs; the truth is optional (NaN where no simulator ran).
pub const TRACE_ROW_NEEDS: Topics = Topics::STATE.union(Topics::COMMAND).union(Topics::TRACE);

impl JoinedCycle {
    /// The estimator's state, the command and the controller's trace, or the ones missing.
    fn chain(&self) -> Result<(EstimatorState, ValveCommand, ControllerTrace), Topics> {
        match (self.state, self.command, self.trace) {
            (Some(s), Some(c), Some(t)) => Ok((s, c, t)),
            _ => Err(self.missing().intersection(TRACE_ROW_NEEDS)),
        }
    }

    /// The cycle's row of the CSV, the same bits as the offline simulation's
    /// (`CycleRecord::trace_row`) in a lockstep run; else the chain topics it lacks.
    pub fn trace_row(&self, period: &Period) -> Result<TraceRow, Topics> {
        let (s, cmd, tr) = self.chain()?;
        // The command carries u alone; the CSV keeps its valve columns, derived as the law does.
        let [u1_v, u2_v] = valve_pair_v(cmd.u_v);
        let (x_true_m, v_true_m_s, friction_true_n) = self.truth.map_or((f64::NAN, f64::NAN, f64::NAN), |t| (t.x_m, t.v_m_s, t.friction_n));
        Ok(TraceRow {
            t_s: period.cycle_time_s(self.seq),
            x_ref_m: tr.x1d_m,
            x_m: s.x1_m,
            v_m_s: s.x2_m_s,
            p1_pa: s.p1_pa,
            p2_pa: s.p2_pa,
            u_v: cmd.u_v,
            u1_v,
            u2_v,
            u_unsat_v: tr.u_unsat_v,
            friction_hat_n: tr.friction_hat_n,
            s1_m: tr.s1_m,
            s2_m_s: tr.s2_m_s,
            s3_n: tr.s3_n,
            x_true_m,
            v_true_m_s,
            friction_true_n,
            supply_hat_pa: tr.supply_hat_pa,
            mass_hat_kg: tr.mass_hat_kg,
            friction_scale_hat: s.friction_scale_hat,
            disturbance_hat_n: s.disturbance_hat_n,
            filter_friction_hat_n: s.filter_friction_hat_n,
        })
    }

    /// The cycle as the metrics see it; else the chain topics it lacks.
    pub fn metric_sample(&self, period: &Period) -> Result<MetricSample, Topics> {
        let (s, cmd, tr) = self.chain()?;
        Ok(MetricSample {
            t_s: period.cycle_time_s(self.seq),
            x_ref_m: tr.x1d_m,
            // As the offline simulation: the true position where a simulator ran.
            x_m: self.truth.map_or(s.x1_m, |t| t.x_m),
            u_v: cmd.u_v,
            saturated: cmd.saturated(),
        })
    }
}
