//! Reference trajectories with analytic derivatives up to the third: what a trajectory is and
//! its reference at any instant ([`spec`]: reading and writing its text form).

pub mod breakaway_plan;
pub mod friction_experiment;
pub mod reference;
pub mod step;
pub mod trapezoid;

mod spec;

use std::f64::consts::TAU;

use crate::trajectory::friction_experiment::FrictionExperiment;
use crate::trajectory::step::Move;
use crate::trajectory::trapezoid::Trapezoid;

pub use self::spec::{TrajectoryError, DEFAULT_DWELL_S, MAX_FREQUENCY_HZ, MIN_RAMP_S};
pub use crate::trajectory::reference::{ReferenceSample, TrajectoryBounds};

#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// From `from_m` to `target_m`; an ideal step when `ramp_s` is 0, else a quintic
    /// (minimum-jerk) transition over `ramp_s`.
    Step { from_m: f64, target_m: f64, ramp_s: f64 },
    /// Ideal steps to each target in turn, each held for `dwell_s`.
    Steps { targets_m: Vec<f64>, dwell_s: f64 },
    /// x0 + A sin(2π f t).
    Sine { offset_m: f64, amplitude_m: f64, frequency_hz: f64 },
    /// Constant-velocity travel X0 ↔ X1, smooth corners, dwells at the ends.
    Trapezoid(Trapezoid),
    /// The friction identification experiment.
    Friction(FrictionExperiment),
}

/// How the metrics read a run of this trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MetricShape {
    /// The final step: from `from_m` to `to_m`, taken at `at_s`.
    Step { from_m: f64, to_m: f64, at_s: f64 },
    Sine { period_s: f64 },
}

impl MetricShape {
    /// The shape of a trajectory that started `start_s` into the run.
    pub fn starting_at(self, start_s: f64) -> MetricShape {
        match self {
            MetricShape::Step { from_m, to_m, at_s } => MetricShape::Step { from_m, to_m, at_s: at_s + start_s },
            sine => sine,
        }
    }
}

impl Trajectory {
    /// The reference at `t_s` seconds after the trajectory starts.
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        match self {
            Trajectory::Step { from_m, target_m, ramp_s } => Move { from_m: *from_m, target_m: *target_m, ramp_s: *ramp_s }.sample(t_s),
            Trajectory::Steps { targets_m, dwell_s } => {
                let index = ((t_s / dwell_s).floor().max(0.0) as usize).min(targets_m.len().saturating_sub(1));
                ReferenceSample { x_m: targets_m.get(index).copied().unwrap_or(0.0), ..Default::default() }
            }
            Trajectory::Sine { offset_m, amplitude_m, frequency_hz } => {
                let w = TAU * frequency_hz;
                let (sin, cos) = (w * t_s).sin_cos();
                ReferenceSample {
                    x_m: offset_m + amplitude_m * sin,
                    v_m_s: amplitude_m * w * cos,
                    a_m_s2: -amplitude_m * w * w * sin,
                    j_m_s3: -amplitude_m * w * w * w * cos,
                }
            }
            Trajectory::Trapezoid(t) => t.sample(t_s),
            Trajectory::Friction(e) => e.sample(t_s),
        }
    }

    pub fn bounds(&self) -> TrajectoryBounds {
        match self {
            Trajectory::Step { from_m, target_m, ramp_s } => Move { from_m: *from_m, target_m: *target_m, ramp_s: *ramp_s }.bounds(),
            Trajectory::Steps { .. } => TrajectoryBounds::default(),
            Trajectory::Sine { amplitude_m, frequency_hz, .. } => {
                let w = TAU * frequency_hz;
                TrajectoryBounds { max_v_m_s: amplitude_m * w, max_a_m_s2: amplitude_m * w * w, max_j_m_s3: amplitude_m * w * w * w }
            }
            Trajectory::Trapezoid(t) => t.bounds(),
            Trajectory::Friction(e) => e.bounds(),
        }
    }

    /// Steps: 3 s (a sequence: its dwell per target); sines: three periods, at least 6 s;
    /// trapezoids: two back-and-forth cycles; the friction experiment: all of it.
    pub fn default_duration_s(&self) -> f64 {
        match self {
            Trajectory::Step { ramp_s, .. } => 3.0 + ramp_s,
            Trajectory::Steps { targets_m, dwell_s } => dwell_s * targets_m.len() as f64,
            Trajectory::Sine { frequency_hz, .. } => (3.0 / frequency_hz).max(6.0),
            Trajectory::Trapezoid(t) => 2.0 * t.period_s(),
            Trajectory::Friction(e) => e.duration_s(),
        }
    }

    pub fn metric_shape(&self, initial_position_m: f64) -> MetricShape {
        match self {
            Trajectory::Step { from_m, target_m, ramp_s } => {
                let from = if *ramp_s > 0.0 { *from_m } else { initial_position_m };
                MetricShape::Step { from_m: from, to_m: *target_m, at_s: 0.0 }
            }
            Trajectory::Steps { targets_m, dwell_s } => {
                let n = targets_m.len();
                let from = if n >= 2 { targets_m[n - 2] } else { initial_position_m };
                MetricShape::Step { from_m: from, to_m: targets_m.last().copied().unwrap_or(0.0), at_s: dwell_s * (n.max(1) - 1) as f64 }
            }
            Trajectory::Sine { frequency_hz, .. } => MetricShape::Sine { period_s: 1.0 / frequency_hz },
            // Tracking error over the last cycle(s), as for a sine.
            Trajectory::Trapezoid(t) => MetricShape::Sine { period_s: t.period_s() / 2.0 },
            Trajectory::Friction(e) => MetricShape::Sine { period_s: e.duration_s() / 2.0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(t: &Trajectory, times: &[f64]) {
        let h = 1e-5;
        for &ts in times {
            let (m, p, c) = (t.sample(ts - h), t.sample(ts + h), t.sample(ts));
            let fd = |a: f64, b: f64| (b - a) / (2.0 * h);
            let scale = |x: f64| 1e-5 * x.abs().max(1.0);
            assert!((fd(m.x_m, p.x_m) - c.v_m_s).abs() < scale(c.v_m_s), "v at {ts}");
            assert!((fd(m.v_m_s, p.v_m_s) - c.a_m_s2).abs() < scale(c.a_m_s2), "a at {ts}");
            assert!((fd(m.a_m_s2, p.a_m_s2) - c.j_m_s3).abs() < scale(c.j_m_s3), "j at {ts}");
        }
    }

    #[test]
    fn derivatives_agree_with_finite_differences() {
        check_derivatives(&Trajectory::parse("sine:0.15,0.1,0.5").expect("ok"), &[0.1, 0.37, 1.2, 5.0]);
        check_derivatives(&Trajectory::parse("sine:0.15,0.1,1").expect("ok"), &[0.05, 0.8]);
        check_derivatives(&Trajectory::parse("step:0.25,0.4").expect("ok"), &[0.05, 0.13, 0.2, 0.33]);
        let steps = Trajectory::parse("steps:0.01,0.05@2").expect("ok");
        assert_eq!(steps.sample(1.9).x_m, 0.01);
        assert_eq!(steps.sample(2.1).x_m, 0.05);
        assert_eq!(steps.sample(100.0).x_m, 0.05);
    }

    #[test]
    fn bounds_cover_the_samples() {
        for spec in ["sine:0.15,0.1,0.5", "step:0.25,0.3"] {
            let t = Trajectory::parse(spec).expect("ok");
            let b = t.bounds();
            for i in 0..10_000 {
                let s = t.sample(f64::from(i) * 1e-4);
                assert!(s.v_m_s.abs() <= b.max_v_m_s * (1.0 + 1e-9));
                assert!(s.a_m_s2.abs() <= b.max_a_m_s2 * (1.0 + 1e-9));
                assert!(s.j_m_s3.abs() <= b.max_j_m_s3 * (1.0 + 1e-9));
            }
        }
    }
}
