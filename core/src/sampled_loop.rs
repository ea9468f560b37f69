//! The linearised sampled loop: plant, valve lag, dead time, estimator, observer and MSS law
//! about an operating point, as one matrix z_{k+1} = A z_k whose eigenvalues say whether the
//! loop limit-cycles there.
//!
//! The linearisation holds the pressures (so B and the pneumatic stiffness) at their operating
//! values and regulates to a fixed reference. Friction is linearised in one of two regimes:
//! presliding (the bristles a spring σ0, damping σ1 + σ2) or sliding (bristles decaying at
//! a = σ0 |v| / q(v), plant and observer alike). Each cycle follows the order of
//! [`crate::closed_loop::ClosedLoop::step`]: measure at t_k, estimate, observe, command, then
//! the plant moves over [t_k, t_k + Ts) under the command that leaves the dead time.

use nalgebra::{DMatrix, DVector};

use crate::estimator::Butterworth2;
use crate::input_gain::InputGain;
use crate::kalman::KalmanVelocity;
use crate::params::{EstimatorKind, Params};

/// The rates of the law, 1/s or N/m per unit: what the design chooses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopRates {
    /// τ1/θ1, 1/s.
    pub r1_per_s: f64,
    /// τ2/θ2, N s/m.
    pub r2_n_s_per_m: f64,
    /// τ3/θ3, 1/s.
    pub r3_per_s: f64,
    /// Observer gain τz, 1/s (0 for plain MSS).
    pub tau_z_per_s: f64,
}

impl LoopRates {
    /// The rates of designed gains, with the observer gain `tau_z_per_s` (0 for plain MSS).
    pub fn from_gains(g: &crate::gains::MssGains, tau_z_per_s: f64) -> LoopRates {
        LoopRates {
            r1_per_s: g.tau1_m_s / g.theta1_m,
            r2_n_s_per_m: g.tau2_n / g.theta2_m_s,
            r3_per_s: g.tau3_n_per_s / g.theta3_n,
            tau_z_per_s,
        }
    }
}

/// Where the loop is linearised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatingPoint {
    pub x_m: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    /// Which valve direction's B (u > 0 charges chamber 1).
    pub extending: bool,
    /// Bristle decay rate a = σ0 |v| / q(v), 1/s: 0 in presliding.
    pub bristle_decay_per_s: f64,
}

/// Everything the loop matrix needs besides the rates.
#[derive(Debug, Clone)]
pub struct LoopSpec {
    pub mass_kg: f64,
    pub period_s: f64,
    pub valve_time_constant_s: f64,
    pub dead_time_cycles: usize,
    pub estimator: EstimatorKind,
    low_pass: Butterworth2,
    kalman: KalmanVelocity,
    /// The Kalman filter subtracts its own LuGre friction (`estimator.kalman_friction_model`).
    pub kalman_friction: bool,
    input_gain: InputGain,
    /// Some(B̂) when the law divides by the constant B̂.
    pub constant_b_hat: Option<f64>,
    pub lugre: bool,
    pub friction_feedforward: bool,
    /// The law adds the Kalman filter's d̂ to F̂.
    pub disturbance_compensation: bool,
    /// The law's force prediction over the dead time (`controller.force_prediction`).
    pub force_prediction: Option<crate::prediction::PredictionSpec>,
    pub sigma0_n_per_m: f64,
    pub sigma1_n_s_per_m: f64,
    pub sigma2_n_s_per_m: f64,
}

impl LoopSpec {
    /// The loop as `params` would run it (the model's rig and friction: what the controller knows).
    pub fn new(params: &Params, b_hat_n_per_s_v: f64) -> LoopSpec {
        let ts = params.period.s;
        let f = &params.friction;
        LoopSpec {
            mass_kg: params.rig.mass_kg,
            period_s: ts,
            valve_time_constant_s: params.sensors.valve_time_constant_s,
            dead_time_cycles: params.sensors.valve_dead_time_cycles as usize,
            estimator: params.estimator.kind,
            low_pass: Butterworth2::new(params.estimator.cutoff_hz, ts),
            kalman: KalmanVelocity::new(&params.estimator.kalman, params.rig.mass_kg, ts),
            kalman_friction: params.estimator.kalman_friction.is_some(),
            input_gain: InputGain::new(&params.rig),
            constant_b_hat: (!params.controller.options.state_input_gain).then_some(b_hat_n_per_s_v),
            lugre: params.controller.kind == crate::config::ControllerKind::Lugre,
            friction_feedforward: params.controller.options.friction_feedforward,
            disturbance_compensation: params.controller.options.disturbance_compensation && params.estimator.kind == EstimatorKind::Kalman,
            force_prediction: params.controller.options.force_prediction,
            sigma0_n_per_m: f.sigma0_n_per_m,
            sigma1_n_s_per_m: f.sigma1_n_s_per_m,
            sigma2_n_s_per_m: f.extend.viscous_n_s_per_m.min(f.retract.viscous_n_s_per_m),
        }
    }

    pub fn input_gain(&self) -> &InputGain {
        &self.input_gain
    }

    /// B_true / B_model at a point: 1 for the state-dependent law, B(x, p)/B̂ for the constant one.
    pub fn gain_ratio(&self, point: &OperatingPoint) -> f64 {
        match self.constant_b_hat {
            Some(b_hat) => self.b_at(point) / b_hat,
            None => 1.0,
        }
    }

    fn b_at(&self, p: &OperatingPoint) -> f64 {
        self.input_gain.n_per_s_v(p.x_m, p.p1_pa, p.p2_pa, p.extending)
    }

    /// Per-sample gain of the force loop, (τ3/θ3 + τ1/θ1 + τ2/(θ2 M)) · B/B_model · Ts.
    pub fn loop_gain(&self, rates: &LoopRates, point: &OperatingPoint) -> f64 {
        (rates.r3_per_s + rates.r1_per_s + rates.r2_n_s_per_m / self.mass_kg) * self.gain_ratio(point) * self.period_s
    }

    /// The closed-loop matrix at `point`, with the plant's B scaled by `gain_scale` (1 = nominal).
    pub fn matrix(&self, rates: &LoopRates, point: &OperatingPoint, gain_scale: f64) -> DMatrix<f64> {
        Builder::new(self, point).matrix(self, rates, point, gain_scale)
    }

    /// Largest |z| of the loop's poles at `point`.
    pub fn pole_radius(&self, rates: &LoopRates, point: &OperatingPoint, gain_scale: f64) -> f64 {
        let m = self.matrix(rates, point, gain_scale);
        let radius = m.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
        if radius.is_finite() {
            radius
        } else {
            f64::INFINITY
        }
    }
}

/// Indices of the closed-loop state.
struct Builder {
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
    fn new(spec: &LoopSpec, point: &OperatingPoint) -> Builder {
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
        let m = spec.mass_kg;
        let (s0, s1, s2) = (spec.sigma0_n_per_m, spec.sigma1_n_s_per_m, spec.sigma2_n_s_per_m);
        let decay = point.bristle_decay_per_s;
        let b = spec.b_at(point) * gain_scale;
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

    fn matrix(&self, spec: &LoopSpec, rates: &LoopRates, point: &OperatingPoint, gain_scale: f64) -> DMatrix<f64> {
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
        let (r1, r2, r3) = (rates.r1_per_s, rates.r2_n_s_per_m, rates.r3_per_s);
        let s2 = &x2 + &x * r1;
        let x2d_dot = &x2 * (-r1);
        let x3d = &x2d_dot * m + &friction_hat - &s2 * r2;
        let kp = spec.input_gain.pneumatic_stiffness_n_per_m(point.x_m, point.p1_pa, point.p2_pa);
        let p_term = &x2 * (-kp);
        let b_model = spec.constant_b_hat.unwrap_or_else(|| spec.b_at(point));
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
        let u = (x3d1 - &p_term - s3 * r3) / b_model;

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

/// A LuGre observer ([`crate::friction::LugreObserver`]) linearised at `point`: its bristle ŵ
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
    let a = point.bristle_decay_per_s;
    let mut w_hat = DVector::zeros(x2.len());
    w_hat[w] = 1.0;
    let rate = x2 - &w_hat * a - correction;
    next.push((w, &w_hat + &rate * crate::friction::bristle_step_s(a, spec.period_s)));
    let friction = &w_hat * spec.sigma0_n_per_m + &rate * spec.sigma1_n_s_per_m + x2 * spec.sigma2_n_s_per_m;
    (friction, rate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, SensorProfile};

    fn spec_of(edit: impl FnOnce(&mut Config)) -> LoopSpec {
        let mut c = Config::default();
        edit(&mut c);
        let p = Params::new(&c).expect("valid");
        LoopSpec::new(&p, 2028.6)
    }

    fn mid(extending: bool) -> OperatingPoint {
        OperatingPoint { x_m: 0.15, p1_pa: 2.5e5, p2_pa: 2.97e5, extending, bristle_decay_per_s: 0.0 }
    }

    #[test]
    fn a_first_order_force_loop_has_its_pole_where_the_sampled_integrator_puts_it() {
        // Measured velocity, no lag, no dead time, plain MSS, only the force loop acting
        // (r1 = r2 = 0): F_{k+1} - F_k = -Ts r3 F_k... plus the mechanics, whose poles are
        // slower. The force pole is 1 - r3 Ts (the plant's force integrates u exactly).
        let spec = spec_of(|c| {
            c.controller.kind = crate::config::ControllerKind::Mss;
            c.controller.input_gain = Some(crate::config::InputGainChoice::State);
        });
        let rates = LoopRates { r1_per_s: 0.0, r2_n_s_per_m: 0.0, r3_per_s: 300.0, tau_z_per_s: 0.0 };
        let m = spec.matrix(&rates, &mid(true), 1.0);
        let eig = m.complex_eigenvalues();
        let ts = spec.period_s;
        let expected = 1.0 - 300.0 * ts;
        // With Kp cancelled by the law and the mechanics decoupled from F's own loop, one
        // eigenvalue sits at 1 - r3 Ts to within the coupling through v.
        assert!(eig.iter().any(|z| (z.re - expected).abs() < 0.02 && z.im.abs() < 0.02), "{eig:?} vs {expected}");
    }

    #[test]
    fn the_sampled_integrator_loses_stability_at_a_per_sample_gain_of_two() {
        // Force loop alone with no delay: stable below r3 Ts = 2, unstable above.
        let spec = spec_of(|c| {
            c.controller.kind = crate::config::ControllerKind::Mss;
            c.controller.input_gain = Some(crate::config::InputGainChoice::State);
        });
        let ts = spec.period_s;
        let at = |gain: f64| {
            let rates = LoopRates { r1_per_s: 0.0, r2_n_s_per_m: 0.0, r3_per_s: gain / ts, tau_z_per_s: 0.0 };
            spec.pole_radius(&rates, &mid(true), 1.0)
        };
        assert!(at(1.9) < 1.0, "{}", at(1.9));
        assert!(at(2.1) > 1.0, "{}", at(2.1));
    }

    #[test]
    fn lag_and_dead_time_lower_the_gain_the_loop_tolerates() {
        let ideal = spec_of(|c| {
            c.controller.kind = crate::config::ControllerKind::Mss;
            c.controller.input_gain = Some(crate::config::InputGainChoice::State);
        });
        let rig = spec_of(|c| {
            c.controller.kind = crate::config::ControllerKind::Mss;
            c.controller.input_gain = Some(crate::config::InputGainChoice::State);
            c.sensors.profile = SensorProfile::Rig;
            c.sensors.velocity_measured = Some(true);
        });
        let rates = LoopRates { r1_per_s: 0.0, r2_n_s_per_m: 0.0, r3_per_s: 1.0 / ideal.period_s, tau_z_per_s: 0.0 };
        assert!(ideal.pole_radius(&rates, &mid(true), 1.0) < 1.0);
        assert!(rig.pole_radius(&rates, &mid(true), 1.0) > 1.0);
    }
}
