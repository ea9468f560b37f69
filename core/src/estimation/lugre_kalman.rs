//! An extended Kalman filter on [x, v, w, d] that carries the LuGre bristle state w
//! (`estimator.kalman_bristle_state`), driven by the measured pneumatic force.
//!
//! Why: the linear filter of [`crate::estimation::kalman`] subtracts a LuGre model run open-loop
//! on its own velocity estimate. Below the Stribeck velocity that estimate's noise (about 3 mm/s
//! RMS on the rig stand-in, as large as a slow move) makes the model's ŵ decay by |v̂|, which
//! is larger than |v| on average, so its friction reads low (17 N for the 23 N of a 2 mm/s
//! creep), and only the slow d̂ takes the difference. When the piston breaks away, the model's
//! share drops at once and d̂'s does not: the excess force throws the piston 3-4 mm ahead. Here
//! w is a state that the position innovations correct, so the friction the filter subtracts
//! agrees with the measured motion (within 0.1 N in creep), and the compensator can run on it.
//!
//! M v̇ = F − F_fr(v, w) − d, ẇ = v − σ0 |v| w / q(v), F_fr = σ0 w + σ1 ẇ + σ2 v, d a random
//! walk. The model is the one the observer runs (its static map scaled by θ̂_F when the friction
//! adapts); the Jacobian is exact on each direction's branch, with |v|'s kink at 0 smoothed
//! over 10 µm/s.

use crate::model::friction::{bristle_step_s, bristle_step_slope_s2, LugreModel, StribeckShape};
use nalgebra::{Matrix4, Vector4};

pub use crate::config::params::KalmanTuning;

/// The width of the velocity below 0 over which the Jacobian passes from |v|'s slope −1 to +1,
/// m/s (a forward difference's step of 1e-5 m/s measured best; see `propagate`).
const KINK_M_S: f64 = 1e-5;

/// Beyond this squared innovation over its variance (3σ) the covariance is inflated to the
/// innovation for the cycle. 9 measured best of 4-25 on the slow trapezoids (2 mm/s: 0.93 mm
/// mean over seeds 1-6, against 1.3 at 6, 1.2 at 12, 1.7 at 25 and 2.6 without).
const INNOVATION_GATE: f64 = 9.0;
/// The gate acts only while |v̂| is below this, m/s (ten Stribeck velocities of the stand-in).
const INNOVATION_GATE_BELOW_M_S: f64 = 0.1;

/// What the filter reports after a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LugreKalmanEstimate {
    /// x̂, m.
    pub position_m: f64,
    /// v̂, m/s.
    pub velocity_m_s: f64,
    /// d̂: the force the LuGre model does not explain, N.
    pub disturbance_n: f64,
    /// F_fr at the estimate, N.
    pub friction_n: f64,
    /// ŵ, m.
    pub bristle_m: f64,
    /// dŵ/dt, m/s.
    pub bristle_rate_m_s: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LugreKalman {
    model: LugreModel,
    mass_kg: f64,
    ts_s: f64,
    state: Vector4<f64>,
    covariance: Matrix4<f64>,
    last_force_n: Option<f64>,
    /// Q, the covariance the model's unmodelled parts add per period (fixed by the tuning).
    process_noise: Matrix4<f64>,
    /// R, the position measurement's variance, m².
    position_variance_m2: f64,
    /// |F_fr| never exceeds this, N (the observer's bound; infinite: none).
    friction_bound_n: f64,
    /// The Stribeck shape at the state's v̂ (None: not known): the next step starts there, and
    /// a scaled map keeps it (θ̂_F moves the map nearly every cycle).
    shape_at_state: Option<StribeckShape>,
}

/// J P Jᵀ for a Jacobian of [`LugreKalman::propagate`]'s shape, with column 0 e0 (x enters only
/// itself), row 3 e3ᵀ (d is a random walk) and J[2][3] = 0 (d does not drive ŵ): the zeros are
/// skipped (72 products instead of a dense product's 128) and every sum is taken in the order
/// the dense product takes it, so the result is the same to the bit.
fn propagate_covariance(j: &Matrix4<f64>, p: &Matrix4<f64>) -> Matrix4<f64> {
    let mut jp = Matrix4::zeros();
    for c in 0..4 {
        jp[(0, c)] = p[(0, c)] + j[(0, 1)] * p[(1, c)] + j[(0, 2)] * p[(2, c)] + j[(0, 3)] * p[(3, c)];
        jp[(1, c)] = j[(1, 1)] * p[(1, c)] + j[(1, 2)] * p[(2, c)] + j[(1, 3)] * p[(3, c)];
        jp[(2, c)] = j[(2, 1)] * p[(1, c)] + j[(2, 2)] * p[(2, c)];
        jp[(3, c)] = p[(3, c)];
    }
    let mut jpj = Matrix4::zeros();
    for r in 0..4 {
        jpj[(r, 0)] = jp[(r, 0)] + jp[(r, 1)] * j[(0, 1)] + jp[(r, 2)] * j[(0, 2)] + jp[(r, 3)] * j[(0, 3)];
        jpj[(r, 1)] = jp[(r, 1)] * j[(1, 1)] + jp[(r, 2)] * j[(1, 2)] + jp[(r, 3)] * j[(1, 3)];
        jpj[(r, 2)] = jp[(r, 1)] * j[(2, 1)] + jp[(r, 2)] * j[(2, 2)];
        jpj[(r, 3)] = jp[(r, 3)];
    }
    jpj
}

/// The covariance a filter starts from: the position to a few µm, the velocity to 10 mm/s, no
/// bristle deflection to a tenth of a millimetre, the disturbance to 1 N.
fn initial_covariance() -> Matrix4<f64> {
    Matrix4::from_diagonal(&Vector4::new(1e-8, 1e-4, 1e-8, 1.0))
}

impl LugreKalman {
    /// `bristle_noise_m_s`: the bristle rate's unmodelled part, m/s per sqrt(Hz).
    pub fn new(model: LugreModel, tuning: &KalmanTuning, bristle_noise_m_s: f64, mass_kg: f64, ts_s: f64) -> LugreKalman {
        let t = ts_s;
        let qa = tuning.accel_noise_m_s2.powi(2);
        let mut process_noise = Matrix4::zeros();
        process_noise[(0, 0)] = qa * t.powi(3) / 3.0;
        process_noise[(0, 1)] = qa * t * t / 2.0;
        process_noise[(1, 0)] = qa * t * t / 2.0;
        process_noise[(1, 1)] = qa * t;
        process_noise[(2, 2)] = bristle_noise_m_s.powi(2) * t;
        process_noise[(3, 3)] = tuning.disturbance_rate_n_per_s.powi(2) * t;
        LugreKalman {
            model,
            mass_kg,
            ts_s,
            state: Vector4::zeros(),
            covariance: initial_covariance(),
            last_force_n: None,
            process_noise,
            position_variance_m2: tuning.position_noise_m.powi(2),
            friction_bound_n: f64::INFINITY,
            shape_at_state: None,
        }
    }

    /// Anti-windup as the observer's: F_fr is clamped to ±`friction_bound_n`, and ŵ to the
    /// smaller of that and the map's max F_st, over σ0, so a stuck piston or saturated valves
    /// cannot wind ŵ up.
    pub fn with_bound(mut self, friction_bound_n: f64) -> LugreKalman {
        self.friction_bound_n = friction_bound_n;
        self
    }

    pub fn model(&self) -> &LugreModel {
        &self.model
    }

    /// Runs another model (a scaled static map) from the next cycle on, the state kept.
    pub fn set_model(&mut self, model: LugreModel) {
        if model != self.model {
            if !model.same_stribeck_shape(&self.model) {
                self.shape_at_state = None;
            }
            self.model = model;
        }
    }

    /// The mass the model runs, kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Runs another mass from the next cycle on (a bad one changes nothing).
    pub fn set_mass(&mut self, mass_kg: f64) {
        if mass_kg.is_finite() && mass_kg > 0.0 {
            self.mass_kg = mass_kg;
        }
    }

    /// v̂ of the last cycle, m/s (0 before the first).
    pub fn velocity_m_s(&self) -> f64 {
        self.state[1]
    }

    /// The Stribeck shape of the filter's model at [`Self::velocity_m_s`] (None before the
    /// first cycle or after a model of another shape), which any model scaled from it shares.
    pub fn stribeck_shape_at_velocity(&self) -> Option<StribeckShape> {
        self.shape_at_state
    }

    /// F_fr and ẇ at state `s` with q(v) given.
    fn friction_with(&self, s: &Vector4<f64>, stribeck_n: f64) -> (f64, f64) {
        let rate = s[1] - self.model.sigma0_n_per_m * s[1].abs() * s[2] / stribeck_n;
        (self.bounded_force_n(s[1], s[2], rate), rate)
    }

    /// F_fr = σ0 w + σ1 ẇ + σ2 v within the bound, N.
    fn bounded_force_n(&self, v_m_s: f64, w_m: f64, w_rate_m_s: f64) -> f64 {
        let bound = self.friction_bound_n;
        self.model.force_n(v_m_s, w_m, w_rate_m_s).clamp(-bound, bound)
    }

    /// The state one period after `s` under the pneumatic force `force_n` (w stepped exactly
    /// with v frozen, as the observer steps it), and the Jacobian of that step.
    /// `(stribeck_n, stribeck_slope)`: q(v) and dq/dv at `s`.
    fn propagate(&self, s: &Vector4<f64>, force_n: f64, (stribeck_n, stribeck_slope): (f64, f64)) -> (Vector4<f64>, Matrix4<f64>) {
        let (t, m) = (self.ts_s, &self.model);
        let (v, w, inv_mass) = (s[1], s[2], 1.0 / self.mass_kg);
        let decay_per_s = m.sigma0_n_per_m * v.abs() / stribeck_n;
        let rate = v - decay_per_s * w;
        let unbounded_n = m.force_n(v, w, rate);
        let bound = self.friction_bound_n;
        let friction_n = unbounded_n.clamp(-bound, bound);
        let acc = (force_n - friction_n - s[3]) * inv_mass;
        let phi = bristle_step_s(decay_per_s, t);
        let next = Vector4::new(s[0] + t * v + 0.5 * t * t * acc, v + t * acc, w + phi * rate, s[3]);

        // d/dv of a = σ0|v|/q(v), with |v|'s kink smoothed over the last KINK_M_S below 0, as
        // the forward difference of |v| is (the exact ±1 flips the covariance whenever v̂ of a
        // stuck piston, a few µm/s, changes sign: the slow trapezoids 0.31 → 0.53 mm at 1 mm/s).
        let sign = if v >= 0.0 { 1.0 } else { (1.0 + 2.0 * v / KINK_M_S).max(-1.0) };
        let decay_slope = m.sigma0_n_per_m * (sign * stribeck_n - v.abs() * stribeck_slope) / (stribeck_n * stribeck_n);
        let rate_slope = 1.0 - w * decay_slope;
        // The bound holds F_fr still: no slope in v there. (The w column keeps the unbounded
        // slope, as it always had: ŵ itself is clamped to the bound over σ0.)
        let friction_slope = if unbounded_n.abs() > bound { 0.0 } else { m.sigma1_n_s_per_m * rate_slope + m.set(v).viscous_n_s_per_m };
        let acc_slope = -friction_slope * inv_mass;
        let phi_slope = bristle_step_slope_s2(decay_per_s, t, phi) * decay_slope;
        let per_w_n = m.sigma0_n_per_m - m.sigma1_n_s_per_m * decay_per_s;
        let mut jacobian = Matrix4::identity();
        jacobian.set_column(1, &Vector4::new(t + 0.5 * t * t * acc_slope, 1.0 + t * acc_slope, phi_slope * rate + phi * rate_slope, 0.0));
        jacobian.set_column(2, &Vector4::new(-0.5 * t * t * per_w_n * inv_mass, -t * per_w_n * inv_mass, 1.0 - phi * decay_per_s, 0.0));
        jacobian.set_column(3, &Vector4::new(-0.5 * t * t * inv_mass, -t * inv_mass, 0.0, 1.0));
        (next, jacobian)
    }

    /// The report of the state; the Stribeck shape at v̂ kept for the next step.
    fn estimate(&mut self) -> LugreKalmanEstimate {
        let shape = self.model.stribeck_shape(self.state[1]);
        self.shape_at_state = Some(shape);
        let (stribeck_n, _) = self.model.stribeck_from_shape(self.state[1], shape);
        let (friction_n, bristle_rate_m_s) = self.friction_with(&self.state, stribeck_n);
        LugreKalmanEstimate {
            position_m: self.state[0],
            velocity_m_s: self.state[1],
            disturbance_n: self.state[3],
            friction_n,
            bristle_m: self.state[2],
            bristle_rate_m_s,
        }
    }

    /// One cycle on the measured position and pneumatic force.
    pub fn step(&mut self, position_m: f64, force_n: f64) -> LugreKalmanEstimate {
        let Some(last) = self.last_force_n else {
            self.state = Vector4::new(position_m, 0.0, 0.0, 0.0);
            self.last_force_n = Some(force_n);
            return self.estimate();
        };
        // The force over the last period, taken as the mean of its ends (as the linear filter).
        let mean_force_n = 0.5 * (last + force_n);
        let s = self.state;
        let shape = self.shape_at_state.unwrap_or_else(|| self.model.stribeck_shape(s[1]));
        let stribeck = self.model.stribeck_from_shape(s[1], shape);
        let (predicted, jacobian) = self.propagate(&s, mean_force_n, stribeck);
        let mut p = propagate_covariance(&jacobian, &self.covariance) + self.process_noise;
        let r = self.position_variance_m2;
        let innovation_m = position_m - predicted[0];
        // A break-away the model did not see coming (its ŵ a few newtons off) is an innovation
        // far beyond the covariance: without this the filter kept trusting its model and its
        // v̂ swung to +550 mm/s in a slip of 100 mm/s (a 10.8 mm error on one seed of a 2 mm/s
        // trapezoid). Inflating the covariance to the innovation lets the position lead. Only
        // from slow motion, where break-aways start: on a fast approach the inflation hid a
        // heavy payload's inertia from d̂, and the mass fit found 2.9 kg of 5.
        let normalised = innovation_m * innovation_m / (p[(0, 0)] + r);
        if normalised > INNOVATION_GATE && s[1].abs() < INNOVATION_GATE_BELOW_M_S {
            p *= normalised / INNOVATION_GATE;
        }
        let gain = p.column(0) / (p[(0, 0)] + r);
        let next = predicted + gain * innovation_m;
        // (I − K H) P with H = [1 0 0 0]: P − K P's first row.
        let next_p = p - gain * p.row(0);
        if next.iter().all(|v| v.is_finite()) && next_p.iter().all(|v| v.is_finite()) {
            // LuGre keeps |w| <= max F_st / σ0 (the bristle's invariant set); the position
            // innovation's correction of ŵ at a break-away otherwise pushed F_fr past it.
            let w_bound = self.friction_bound_n.min(self.model.max_static_force_n()) / self.model.sigma0_n_per_m;
            self.state = next;
            self.state[2] = next[2].clamp(-w_bound, w_bound);
            // Kept symmetric, so rounding cannot grow an asymmetric part over a long run.
            self.covariance = 0.5 * (next_p + next_p.transpose());
        } else {
            // A non-finite input must not poison every later cycle.
            self.state = Vector4::new(position_m, 0.0, 0.0, 0.0);
            self.covariance = initial_covariance();
        }
        self.last_force_n = Some(force_n);
        self.estimate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::params::Params;
    use crate::config::Config;

    fn model() -> LugreModel {
        Params::designed(&Config::default()).expect("defaults").friction
    }

    const TUNING: KalmanTuning = KalmanTuning { position_noise_m: 2e-5, accel_noise_m_s2: 0.003, disturbance_rate_n_per_s: 1.0 };

    /// The plant the filter models, stepped finely: (x, v, w) after one period under `force_n`.
    fn plant_step(m: &LugreModel, mass_kg: f64, ts: f64, (x, v, w): (f64, f64, f64), force_n: f64, d_n: f64) -> (f64, f64, f64) {
        let (mut x, mut v, mut w) = (x, v, w);
        let h = ts / 50.0;
        for _ in 0..50 {
            let rate = m.bristle_rate_m_s(v, w);
            let acc = (force_n - m.force_n(v, w, rate) - d_n) / mass_kg;
            x += h * v;
            v += h * acc;
            w += h * rate;
        }
        (x, v, w)
    }

    #[test]
    fn the_filter_follows_a_slow_creep_with_the_true_friction_and_finds_a_constant_load() {
        let m = model();
        let (mass, ts) = (0.5, 1e-3);
        let mut filter = LugreKalman::new(m, &TUNING, 1e-5, mass, ts);
        let mut truth = (0.1, 0.0, 0.0);
        let mut last = LugreKalmanEstimate::default();
        // A force that holds about 2 mm/s of creep against the Stribeck map, plus a 2 N load.
        let load_n = 2.0;
        let force_n = m.steady_force_n(0.002) + load_n;
        for _ in 0..20_000 {
            last = filter.step(truth.0, force_n);
            truth = plant_step(&m, mass, ts, truth, force_n, load_n);
        }
        let rate = m.bristle_rate_m_s(truth.1, truth.2);
        let true_friction_n = m.force_n(truth.1, truth.2, rate);
        assert!((last.velocity_m_s - truth.1).abs() < 2e-4, "v̂ {} vs {}", last.velocity_m_s, truth.1);
        assert!((last.friction_n - true_friction_n).abs() < 0.5, "F̂ {} vs {true_friction_n}", last.friction_n);
        assert!((last.disturbance_n - load_n).abs() < 0.5, "d̂ {} vs {load_n}", last.disturbance_n);
    }

    #[test]
    fn the_jacobian_is_the_derivative_of_the_step() {
        // Against central differences, away from the kink at v = 0 and the bound.
        let filter = LugreKalman::new(model(), &TUNING, 1e-5, 0.5, 1.16e-3).with_bound(60.0);
        for (v, w) in [(0.002, 3e-5), (-0.002, -2e-5), (0.012, 1e-4), (-0.3, -1.5e-4), (4e-5, -1e-5), (0.5, 2e-4)] {
            let state = Vector4::new(0.1, v, w, 1.5);
            let stribeck = |v: f64| filter.model.stribeck_from_shape(v, filter.model.stribeck_shape(v));
            let at = |s: &Vector4<f64>| filter.propagate(s, 12.0, stribeck(s[1])).0;
            let jacobian = filter.propagate(&state, 12.0, stribeck(v)).1;
            for (column, step) in [(1, 1e-7), (2, 1e-9), (3, 1e-4)] {
                let (mut up, mut down) = (state, state);
                up[column] += step;
                down[column] -= step;
                let numeric = (at(&up) - at(&down)) / (2.0 * step);
                for row in 0..4 {
                    let (a, n) = (jacobian[(row, column)], numeric[row]);
                    assert!((a - n).abs() <= 1e-6 * n.abs().max(1e-3), "v {v} w {w}: d{row}/d{column} {a} vs {n}");
                }
            }
        }
    }

    #[test]
    fn the_structured_covariance_step_is_the_dense_product_to_the_bit() {
        let filter = LugreKalman::new(model(), &TUNING, 1e-5, 0.5, 1.16e-3).with_bound(60.0);
        let mut covariance = Matrix4::from_fn(|r, c| 1e-3 * ((r * 7 + c * 3) % 5) as f64 - 1.7e-3 + 1e-4 * (r as f64).sin());
        covariance = covariance * covariance.transpose() + initial_covariance();
        for (v, w) in [(0.002, 3e-5), (-0.002, -2e-5), (0.3, 1.5e-4), (-4e-6, 0.0), (0.0, 0.0)] {
            let (_, jacobian) = filter.propagate(&Vector4::new(0.1, v, w, 1.5), 12.0, filter.model.stribeck_from_shape(v, filter.model.stribeck_shape(v)));
            let dense = jacobian * covariance * jacobian.transpose();
            let structured = propagate_covariance(&jacobian, &covariance);
            assert!(dense.iter().zip(structured.iter()).all(|(a, b)| a == b), "v {v}: {dense} vs {structured}");
        }
    }

    #[test]
    fn the_bristle_state_stays_in_lugres_invariant_set_through_a_slip() {
        // Creep against the map, then the position runs 3 mm ahead within 20 ms (a break-away the
        // model did not predict): the corrections of ŵ must keep σ0 |ŵ| within max F_st.
        let m = model();
        let mut filter = LugreKalman::new(m, &TUNING, 1e-5, 0.5, 1e-3).with_bound(110.0);
        let force_n = m.steady_force_n(0.002);
        let mut x = 0.1;
        for k in 0..3000 {
            x += if (2000..2020).contains(&k) { 1.5e-4 } else { 2e-6 };
            let e = filter.step(x, force_n);
            assert!(m.sigma0_n_per_m * e.bristle_m.abs() <= m.max_static_force_n() * (1.0 + 1e-12), "cycle {k}: σ0 ŵ {}", m.sigma0_n_per_m * e.bristle_m);
        }
    }

    #[test]
    fn a_non_finite_input_restarts_the_filter_at_the_next_finite_position() {
        let mut filter = LugreKalman::new(model(), &TUNING, 1e-5, 0.5, 1e-3);
        filter.step(0.1, 10.0);
        filter.step(0.1, f64::NAN);
        let after = filter.step(0.1, 10.0);
        assert!(after.velocity_m_s.is_finite() && after.friction_n.is_finite() && after.disturbance_n.is_finite(), "{after:?}");
        filter.set_mass(f64::NAN);
        assert_eq!(filter.mass_kg(), 0.5, "a bad mass changes nothing");
    }
}
