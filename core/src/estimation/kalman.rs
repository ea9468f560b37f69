//! A model-based velocity estimator: a Kalman filter on [x, v, d] driven by the measured
//! pneumatic force x3 = p1 A1 - p2 A2.
//!
//! The piston obeys M v̇ = x3 - d, where the disturbance d (friction, the rod's atmosphere, model
//! error) is a random walk. Because the force is measured, the filter needs no differentiation of
//! the position and has far less lag than a low-pass differentiator of the same noise.

use nalgebra::{Matrix3, RowVector3, Vector3};

/// The lag of d̂ behind the force it estimates, s (the filter's disturbance bandwidth): the mass
/// and friction-scale fits pass their regressors through it.
pub const DISTURBANCE_LAG_S: f64 = 0.05;

/// Validated with the estimator's parameters; the filter's own type.
pub use crate::config::params::KalmanTuning;

/// Steady-state Kalman filter (the gain is solved once, at construction, so a step is a few
/// multiply-adds and cannot fail).
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanVelocity {
    a: Matrix3<f64>,
    b: Vector3<f64>,
    gain: Vector3<f64>,
    /// The steady-state covariance the gain was solved with: where the next solve starts.
    covariance: Matrix3<f64>,
    tuning: KalmanTuning,
    mass_kg: f64,
    ts_s: f64,
    state: Vector3<f64>,
    last_force_n: Option<f64>,
}

/// x⁺ = x + t v + t²/2 (F - d)/M, v⁺ = v + t (F - d)/M, d⁺ = d.
fn motion(mass_kg: f64, t: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let m = mass_kg;
    (Matrix3::new(1.0, t, -t * t / (2.0 * m), 0.0, 1.0, -t / m, 0.0, 0.0, 1.0), Vector3::new(t * t / (2.0 * m), t / m, 0.0))
}

/// The steady-state gain and covariance of the filter with model `a`, iterated from `start`.
fn steady_state(tuning: &KalmanTuning, a: &Matrix3<f64>, t: f64, start: Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let qa = tuning.accel_noise_m_s2.powi(2);
    let qd = tuning.disturbance_rate_n_per_s.powi(2);
    // Discretised white acceleration noise plus a random-walk disturbance.
    let q = Matrix3::new(qa * t.powi(3) / 3.0, qa * t * t / 2.0, 0.0, qa * t * t / 2.0, qa * t, 0.0, 0.0, 0.0, qd * t);
    let h = RowVector3::new(1.0, 0.0, 0.0);
    let r = tuning.position_noise_m.powi(2);
    let mut p = start;
    let mut gain = Vector3::zeros();
    for _ in 0..100_000 {
        let predicted = a * p * a.transpose() + q;
        let innovation = (h * predicted * h.transpose())[(0, 0)] + r;
        let next_gain = predicted * h.transpose() / innovation;
        p = (Matrix3::identity() - next_gain * h) * predicted;
        let converged = (next_gain - gain).norm() <= 1e-14 * next_gain.norm();
        gain = next_gain;
        if converged {
            break;
        }
    }
    (gain, p)
}

impl KalmanVelocity {
    pub fn new(tuning: &KalmanTuning, mass_kg: f64, ts_s: f64) -> KalmanVelocity {
        let (a, b) = motion(mass_kg, ts_s);
        let (gain, covariance) = steady_state(tuning, &a, ts_s, Matrix3::identity() * 1e-2);
        KalmanVelocity { a, b, gain, covariance, tuning: *tuning, mass_kg, ts_s, state: Vector3::zeros(), last_force_n: None }
    }

    /// The mass the filter's model runs, kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Runs the model with another mass from the next cycle on (the mass estimate's), keeping the
    /// state; the gain is solved again, from the last solution (a few iterations for a small
    /// change).
    pub fn set_mass(&mut self, mass_kg: f64) {
        if !(mass_kg.is_finite() && mass_kg > 0.0) || mass_kg == self.mass_kg {
            return;
        }
        let (a, b) = motion(mass_kg, self.ts_s);
        let (gain, covariance) = steady_state(&self.tuning, &a, self.ts_s, self.covariance);
        (self.a, self.b, self.gain, self.covariance, self.mass_kg) = (a, b, gain, covariance, mass_kg);
    }

    /// The model x⁺ = A x + b F (for the linearised loop of `crate::design`).
    pub fn model(&self) -> (Matrix3<f64>, Vector3<f64>) {
        (self.a, self.b)
    }

    /// The steady-state gain [x, v, d] per metre of innovation.
    pub fn gain(&self) -> Vector3<f64> {
        self.gain
    }

    /// The velocity estimate of the last cycle, m/s (0 before the first; always finite).
    pub fn velocity_m_s(&self) -> f64 {
        self.state[1]
    }

    /// One cycle on the measured position and force.
    pub fn step(&mut self, position_m: f64, force_n: f64) -> KalmanEstimate {
        let Some(last) = self.last_force_n else {
            self.state = Vector3::new(position_m, 0.0, 0.0);
            self.last_force_n = Some(force_n);
            return KalmanEstimate { position_m, velocity_m_s: 0.0, disturbance_n: 0.0 };
        };
        // The force over the last period, taken as the mean of its ends.
        let mean_force_n = 0.5 * (last + force_n);
        let predicted = self.a * self.state + self.b * mean_force_n;
        let next = predicted + self.gain * (position_m - predicted[0]);
        // A non-finite input must not poison every later cycle.
        self.state = if next.iter().all(|v| v.is_finite()) { next } else { Vector3::new(position_m, 0.0, 0.0) };
        self.last_force_n = Some(force_n);
        KalmanEstimate { position_m: self.state[0], velocity_m_s: self.state[1], disturbance_n: self.state[2] }
    }
}

/// The filter's state after one cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KalmanEstimate {
    /// x̂, m.
    pub position_m: f64,
    /// v̂, m/s.
    pub velocity_m_s: f64,
    /// d̂: the force the model does not explain (friction, mostly), N.
    pub disturbance_n: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filter_given_another_mass_runs_the_filter_of_that_mass() {
        let tuning = KalmanTuning { position_noise_m: 1e-5, accel_noise_m_s2: 1.0, disturbance_rate_n_per_s: 300.0 };
        let mut kf = KalmanVelocity::new(&tuning, 0.5, 1e-3);
        kf.set_mass(5.0);
        let fresh = KalmanVelocity::new(&tuning, 5.0, 1e-3);
        assert_eq!(kf.model(), fresh.model());
        assert!((kf.gain() - fresh.gain()).norm() < 1e-9 * fresh.gain().norm(), "{} vs {}", kf.gain(), fresh.gain());
        assert_eq!(kf.mass_kg(), 5.0);
        kf.set_mass(f64::NAN);
        assert_eq!(kf.mass_kg(), 5.0, "a bad mass changes nothing");
    }

    #[test]
    fn tracks_a_forced_motion_with_a_constant_disturbance() {
        let (m, ts) = (0.5, 1e-3);
        let tuning = KalmanTuning { position_noise_m: 1e-5, accel_noise_m_s2: 1.0, disturbance_rate_n_per_s: 2000.0 };
        let mut kf = KalmanVelocity::new(&tuning, m, ts);
        // True motion: force 20 N, friction 8 N → a = 24 m/s².
        let (mut x, mut v) = (0.0f64, 0.0f64);
        let (force, friction) = (20.0, 8.0);
        let mut last = KalmanEstimate::default();
        for _ in 0..100 {
            last = kf.step(x, force);
            let acc = (force - friction) / m;
            x += v * ts + 0.5 * acc * ts * ts;
            v += acc * ts;
        }
        // `last` is the estimate at the sample before the final update of (x, v).
        let v_at_last = v - (force - friction) / m * ts;
        assert!((last.velocity_m_s - v_at_last).abs() < 1e-3 * v_at_last.abs().max(1.0), "v̂ {} vs {v_at_last}", last.velocity_m_s);
        assert!((last.disturbance_n - friction).abs() < 0.5, "d̂ {} vs {friction}", last.disturbance_n);
    }
}
