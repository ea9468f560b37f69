//! The whole loop in one process: the offline simulation. The process set runs the very same
//! steps in the very same order, one per process, so both produce bit-identical traces.

use crate::control::compensator::Compensator;
use crate::control::law::{law_for, ControlLaw};
use crate::control::ControlOutput;
use crate::estimation::estimator::{Estimator, FilterFriction, StateEstimate};
use crate::model::friction::FrictionEstimate;
use crate::control::gains::MssGains;
use crate::simulation::metrics::{self, MetricSample, Metrics};
use crate::config::params::Params;
use crate::simulation::plant::{Plant, PlantTruth};
use crate::model::sensor::SensorReading;
use crate::simulation::trace::TraceRow;
use crate::trajectory::{ReferenceSample, Trajectory, TrajectoryError};

/// Everything that happened in one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleRecord {
    /// Cycle index k.
    pub seq: u64,
    /// t = k Ts, s.
    pub t_s: f64,
    pub reference: ReferenceSample,
    /// True state at t (before the command of this cycle acts).
    pub truth: PlantTruth,
    pub reading: SensorReading,
    pub estimate: StateEstimate,
    pub friction: FrictionEstimate,
    pub control: ControlOutput,
}

impl CycleRecord {
    pub fn trace_row(&self) -> TraceRow {
        TraceRow {
            t_s: self.t_s,
            x_ref_m: self.reference.x_m,
            x_m: self.estimate.x1_m,
            v_m_s: self.estimate.x2_m_s,
            p1_pa: self.estimate.p1_pa,
            p2_pa: self.estimate.p2_pa,
            u_v: self.control.u_v,
            u1_v: self.control.u1_v,
            u2_v: self.control.u2_v,
            u_unsat_v: self.control.u_unsat_v,
            friction_hat_n: self.friction.friction_hat_n,
            s1_m: self.control.s1_m,
            s2_m_s: self.control.s2_m_s,
            s3_n: self.control.s3_n,
            x_true_m: self.truth.state.x_m,
            v_true_m_s: self.truth.state.v_m_s,
            friction_true_n: self.truth.friction_n,
            supply_hat_pa: self.control.supply_hat_pa,
            mass_hat_kg: self.control.mass_hat_kg,
            friction_scale_hat: self.estimate.friction_scale_hat,
            disturbance_hat_n: self.estimate.disturbance_hat_n,
            filter_friction_hat_n: FilterFriction::to_fields(self.estimate.filter_friction)[0],
        }
    }

    pub fn metric_sample(&self) -> MetricSample {
        MetricSample {
            t_s: self.t_s,
            x_ref_m: self.reference.x_m,
            x_m: self.truth.state.x_m,
            u_v: self.control.u_v,
            saturated: self.control.saturated,
        }
    }
}

#[derive(Debug, Clone)]
pub struct ClosedLoop {
    params: Params,
    trajectory: Trajectory,
    plant: Plant,
    estimator: Estimator,
    compensator: Compensator,
    controller: ControlLaw,
    seq: u64,
}

impl ClosedLoop {
    pub fn new(params: &Params, trajectory: Trajectory) -> Result<ClosedLoop, TrajectoryError> {
        trajectory.check_stroke(params.rig.stroke_m)?;
        Ok(ClosedLoop {
            plant: Plant::new(params),
            estimator: Estimator::new(&params.estimator, &params.rig, params.period.s),
            compensator: Compensator::new(params),
            controller: law_for(params, &trajectory),
            params: params.clone(),
            trajectory,
            seq: 0,
        })
    }

    pub fn controller(&self) -> &ControlLaw {
        &self.controller
    }

    /// Runs cycle k and advances the plant to k + 1.
    pub fn step(&mut self) -> CycleRecord {
        let ts = self.params.period.s;
        let t_s = self.params.period.cycle_time_s(self.seq);
        let reference = self.trajectory.sample(t_s);
        let truth = self.plant.truth();
        let reading = self.plant.measure();
        let estimate = self.estimator.step(&reading, reference.v_m_s);
        let friction = self.compensator.step(&estimate, &reference, ts);
        let control = self.controller.step(t_s, &reference, &estimate, &friction);
        self.plant.advance(control.u1_v, control.u2_v, ts);
        let record = CycleRecord { seq: self.seq, t_s, reference, truth, reading, estimate, friction, control };
        self.seq += 1;
        record
    }
}

/// Number of whole cycles in `duration_s`.
pub fn cycles_in(duration_s: f64, period_s: f64) -> u64 {
    (duration_s / period_s).round().max(1.0) as u64
}

/// A finished offline run.
#[derive(Debug, Clone)]
pub struct Run {
    pub records: Vec<CycleRecord>,
    pub metrics: Metrics,
    pub gains: MssGains,
}

/// Simulates `trajectory` for `duration_s` (default: the trajectory's own) and computes the metrics.
pub fn simulate(params: &Params, trajectory: &Trajectory, duration_s: Option<f64>) -> Result<Run, TrajectoryError> {
    let duration = duration_s.unwrap_or_else(|| trajectory.default_duration_s());
    let cycles = cycles_in(duration, params.period.s);
    let mut lp = ClosedLoop::new(params, trajectory.clone())?;
    let records: Vec<CycleRecord> = (0..cycles).map(|_| lp.step()).collect();
    let samples: Vec<MetricSample> = records.iter().map(CycleRecord::metric_sample).collect();
    let shape = trajectory.metric_shape(params.plant.initial.x_m);
    let metrics = metrics::compute(&samples, &shape, params.period.s).require_length(0.0, trajectory.default_duration_s(), params.period.s);
    Ok(Run { records, metrics, gains: *lp.controller().gains() })
}
