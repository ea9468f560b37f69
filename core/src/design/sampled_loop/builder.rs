//! The closed-loop matrix, assembled state by state in the order of one control cycle.

use nalgebra::{DMatrix, DVector};

use super::spec::{LoopSpec, OperatingPoint};
use crate::config::params::LoopRates;
use crate::config::params::EstimatorKind;

/// Indices of the closed-loop state.
pub(super) struct Builder {
    n: usize,
    /// Plant: x, v, F (= x3), then w (sliding only), then the valve's output ua (lag only).
    w: Option<usize>,
    ua: Option<usize>,
    plant_len: usize,
    /// Dead-time queue, newest first; the last one acts this period.
    queue: std::ops::Range<usize>,
    estimator: usize,
    observer: Option<usize>,
    valve_model: Option<usize>,
}

const X: usize = 0;
const V: usize = 1;
const F: usize = 2;

impl Builder {
    pub(super) fn new(spec: &LoopSpec, point: &OperatingPoint) -> Builder {
        let mut n = 3;
        let mut take = |k: usize| {
            let at = n;
            n += k;
            at
        };
        let w = (point.bristle_decay_per_s > 0.0).then(|| take(1));
        let ua = (spec.valve_time_constant_s > 0.0).then(|| take(1));
        let plant_len = 3 + usize::from(w.is_some()) + usize::from(ua.is_some());
        let q0 = take(spec.dead_time_cycles);
        let queue = q0..q0 + spec.dead_time_cycles;
        let estimator = take(match spec.estimator {
            EstimatorKind::Measured => 0,
            EstimatorKind::Differentiator => 5,
            EstimatorKind::Kalman => 4 + usize::from(spec.kalman_friction),
        });
        let observer = spec.lugre.then(|| take(1));
        // The predictor's model of the valve output (its copy of the commands in flight is the
        // dead-time queue itself).
        let valve_model = spec.force_prediction.filter(|p| p.valve_time_constant_s > 0.0).map(|_| take(1));
        Builder { valve_model, n, w, ua, plant_len, queue, estimator, observer }
    }

    fn unit(&self, i: usize) -> DVector<f64> {
        let mut e = DVector::zeros(self.n);
        e[i] = 1.0;
        e
    }

    /// The plant over one period: (Φ, Γ) on its own states [x, v, F, (w), (ua)].
    fn plant(&self, spec: &LoopSpec, point: &OperatingPoint, gain_scale: f64) -> (DMatrix<f64>, DVector<f64>) {
        let np = self.plant_len;
        let mut a = DMatrix::zeros(np + 1, np + 1);
        let m = spec.plant_mass_kg;
        let (s0, s1, s2) = (spec.sigma0_n_per_m, spec.sigma1_n_s_per_m, spec.sigma2_n_s_per_m);
        // The plant's own friction: q(v) scaled, so its bristles decay that much slower.
        let decay = point.bristle_decay_per_s / spec.plant_friction_scale;
        let b = spec.b_plant_at(point) * gain_scale;
        let kp = spec.input_gain.pneumatic_stiffness_n_per_m(point.x_m, point.p1_pa, point.p2_pa);
        a[(X, V)] = 1.0;
        // M v̇ = F - σ0 w - σ1 ẇ - σ2 v with ẇ = v - a w; in presliding w is x itself.
        match self.w {
            Some(w) => {
                a[(V, F)] = 1.0 / m;
                a[(V, w)] = -(s0 - s1 * decay) / m;
                a[(V, V)] = -(s1 + s2) / m;
                a[(w, V)] = 1.0;
                a[(w, w)] = -decay;
            }
            None => {
                a[(V, F)] = 1.0 / m;
                a[(V, X)] = -s0 / m;
                a[(V, V)] = -(s1 + s2) / m;
            }
        }
        a[(F, V)] = -kp;
        let input = np;
        match self.ua {
            Some(ua) => {
                a[(F, ua)] = b;
                a[(ua, ua)] = -1.0 / spec.valve_time_constant_s;
                a[(ua, input)] = 1.0 / spec.valve_time_constant_s;
            }
            None => a[(F, input)] = b,
        }
        // exp([[A, B], [0, 0]] Ts) = [[Φ, Γ], [0, 1]]: the zero-order hold, exactly.
        let e = (a * spec.period_s).exp();
        (e.view((0, 0), (np, np)).into_owned(), e.view((0, np), (np, 1)).column(0).into_owned())
    }

    pub(super) fn matrix(&self, spec: &LoopSpec, rates: &LoopRates, point: &OperatingPoint, gain_scale: f64) -> DMatrix<f64> {
        let ts = spec.period_s;
        let m = spec.mass_kg;
        let (x, f_meas) = (self.unit(X), self.unit(F));
        let mut next: Vec<(usize, DVector<f64>)> = Vec::new();

        // Estimator: x̂2 (and the Kalman filter's d̂) as a combination of the state, and its own
        // next state.
        let e = self.estimator;
        let mut d_hat = DVector::zeros(self.n);
        let x2 = match spec.estimator {
            EstimatorKind::Measured => self.unit(V),
            EstimatorKind::Differentiator => {
                let ([b0, b1, b2], [a1, a2]) = spec.low_pass.coefficients();
                let raw = (&x - self.unit(e)) / ts;
                let y = &raw * b0 + self.unit(e + 1) * b1 + self.unit(e + 2) * b2 - self.unit(e + 3) * a1 - self.unit(e + 4) * a2;
                next.push((e, x.clone()));
                next.push((e + 1, raw));
                next.push((e + 2, self.unit(e + 1)));
                next.push((e + 3, y.clone()));
                next.push((e + 4, self.unit(e + 3)));
                y
            }
            EstimatorKind::Kalman => {
                let (ak, bk) = spec.kalman.model();
                let gain = spec.kalman.gain();
                // Its friction model: a bristle ŵe driven by the last velocity estimate, with the
                // decay frozen at the operating point, like the observer's.
                let force = if spec.kalman_friction {
                    let (friction, _) = lugre_observer(spec, point, e + 4, &self.unit(e + 1), &DVector::zeros(self.n), &mut next);
                    &f_meas - friction
                } else {
                    f_meas.clone()
                };
                let mean_force = (self.unit(e + 3) + &force) * 0.5;
                let predicted: Vec<DVector<f64>> = (0..3)
                    .map(|i| self.unit(e) * ak[(i, 0)] + self.unit(e + 1) * ak[(i, 1)] + self.unit(e + 2) * ak[(i, 2)] + &mean_force * bk[i])
                    .collect();
                let innovation = &x - &predicted[0];
                let updated: Vec<DVector<f64>> = (0..3).map(|i| &predicted[i] + &innovation * gain[i]).collect();
                for (i, row) in updated.iter().enumerate() {
                    next.push((e + i, row.clone()));
                }
                next.push((e + 3, force));
                d_hat = updated[2].clone();
                updated[1].clone()
            }
        };

        // Observer (Eq. 26 linearised: the decay a = σ0|x2|/q frozen at the operating point).
        let s1 = x.clone();
        let (friction_hat, friction_rate) = match self.observer {
            Some(o) => {
                let (f_hat, rate) = lugre_observer(spec, point, o, &x2, &(&s1 * rates.tau_z_per_s), &mut next);
                (f_hat, rate * spec.sigma0_n_per_m)
            }
            None => (DVector::zeros(self.n), DVector::zeros(self.n)),
        };
        let friction_hat = if spec.disturbance_compensation { friction_hat + d_hat } else { friction_hat };

        // The MSS law, regulating to x1d = 0 (reference derivatives zero).
        // As the law: τ2/θ2 keeps the velocity loop's rate with the law's M (M̂ when adapted).
        let (r1, r2, r3) = (rates.r1_per_s, rates.r2_n_s_per_m * m / spec.model_mass_kg, rates.r3_per_s);
        let s2 = &x2 + &x * r1;
        let x2d_dot = &x2 * (-r1);
        let x3d = &x2d_dot * m + &friction_hat - &s2 * r2;
        let kp = spec.input_gain.pneumatic_stiffness_n_per_m(point.x_m, point.p1_pa, point.p2_pa);
        let p_term = &x2 * (-kp);
        let b_model = spec.constant_b_hat.unwrap_or_else(|| spec.b_model_at(point));
        let queue: Vec<usize> = self.queue.clone().collect();
        let x3_for_s3 = match &spec.force_prediction {
            Some(pred) => {
                let (decay, carry) = (pred.lag_decay(), pred.lag_carry_s());
                let mut x3 = f_meas.clone();
                let mut valve = self.valve_model.map_or_else(|| DVector::zeros(self.n), |v| self.unit(v));
                // The predictor knows the model's dead time; the loop's queue may be longer (the
                // delay margin's check): its newest entries are the predictor's.
                for &q in queue.iter().take(pred.dead_time_cycles).rev() {
                    let u_in = self.unit(q);
                    let integral = if self.valve_model.is_some() { &u_in * ts + (&valve - &u_in) * carry } else { &u_in * ts };
                    x3 += &p_term * ts + integral * b_model;
                    valve = if self.valve_model.is_some() { &u_in + (&valve - &u_in) * decay } else { u_in };
                }
                x3
            }
            None => f_meas.clone(),
        };
        let s3 = &x3_for_s3 - &x3d;
        let mut x3d1 = &x2d_dot * r2 - &f_meas * ((m * r1 + r2) / m);
        if spec.friction_feedforward && self.observer.is_some() {
            x3d1 += &friction_hat * ((m * r1 + r2) / m) + friction_rate + &x2d_dot * spec.sigma2_n_s_per_m;
        }
        // The compression the law cancels, at λ x2 + (1 − λ) x2d with x2d = −r1 x here.
        let lambda = spec.pneumatic_estimate_weight;
        let p_cancelled = &x2 * (-kp * lambda) + &x * (kp * r1 * (1.0 - lambda));
        let u = (x3d1 - &p_cancelled - s3 * r3) / b_model;

        // The command enters the dead-time queue; the oldest one drives the valve.
        let applied = match self.queue.clone().last() {
            Some(last) => self.unit(last),
            None => u.clone(),
        };
        for (i, &q) in queue.iter().enumerate() {
            next.push((q, if i == 0 { u.clone() } else { self.unit(queue[i - 1]) }));
        }

        if let (Some(v), Some(pred)) = (self.valve_model, &spec.force_prediction) {
            // It follows the command that leaves the predictor's queue this period.
            let acting = match pred.dead_time_cycles.checked_sub(1).and_then(|i| queue.get(i)) {
                Some(&q) => self.unit(q),
                None => u.clone(),
            };
            next.push((v, &acting + (self.unit(v) - &acting) * pred.lag_decay()));
        }
        let (phi, gamma) = self.plant(spec, point, gain_scale);
        let mut a = DMatrix::zeros(self.n, self.n);
        for i in 0..self.plant_len {
            let mut row = &applied * gamma[i];
            for j in 0..self.plant_len {
                row[j] += phi[(i, j)];
            }
            a.set_row(i, &row.transpose());
        }
        for (i, row) in next {
            a.set_row(i, &row.transpose());
        }
        a
    }
}

/// A LuGre observer ([`crate::model::friction::LugreObserver`]) linearised at `point`: its bristle ŵ
/// (state `w`) driven by the velocity `x2` less `correction` (τz s1 for the friction observer,
/// nothing for the Kalman filter's copy), the decay a = σ0|x2|/q frozen. Pushes ŵ's next row and
/// returns (F̂, dŵ/dt) as combinations of the loop state.
fn lugre_observer(
    spec: &LoopSpec,
    point: &OperatingPoint,
    w: usize,
    x2: &DVector<f64>,
    correction: &DVector<f64>,
    next: &mut Vec<(usize, DVector<f64>)>,
) -> (DVector<f64>, DVector<f64>) {
    let a = point.bristle_decay_per_s / spec.observer_friction_scale;
    let mut w_hat = DVector::zeros(x2.len());
    w_hat[w] = 1.0;
    let rate = x2 - &w_hat * a - correction;
    next.push((w, &w_hat + &rate * crate::model::friction::bristle_step_s(a, spec.period_s)));
    let friction = &w_hat * spec.sigma0_n_per_m + &rate * spec.sigma1_n_s_per_m + x2 * spec.sigma2_n_s_per_m;
    (friction, rate)
}
