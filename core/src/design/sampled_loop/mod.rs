//! The linearised sampled loop: plant, valve lag, dead time, estimator, observer and MSS law
//! about an operating point, as one matrix z_{k+1} = A z_k whose eigenvalues say whether the
//! loop limit-cycles there.
//!
//! The linearisation holds the pressures (so B and the pneumatic stiffness) at their operating
//! values and regulates to a fixed reference. Friction is linearised in one of two regimes:
//! presliding (the bristles a spring σ0, damping σ1 + σ2) or sliding (bristles decaying at
//! a = σ0 |v| / q(v), plant and observer alike). Each cycle follows the order of
//! [`crate::simulation::closed_loop::ClosedLoop::step`]: measure at t_k, estimate, observe, command, then
//! the plant moves over [t_k, t_k + Ts) under the command that leaves the dead time.
//!
//! What the loop is (rates, operating point, spec) is here; how its matrix is assembled, state
//! by state, is in `builder`.

mod builder;

use nalgebra::DMatrix;

use self::builder::Builder;
use crate::estimation::estimator::Butterworth2;
use crate::control::input_gain::InputGain;
use crate::estimation::kalman::KalmanVelocity;
use crate::config::params::{EstimatorKind, Params};

pub use crate::config::params::design::LoopRates;

impl LoopRates {
    /// The rates of designed gains, with the observer gain `tau_z_per_s` (0 for plain MSS).
    pub fn from_gains(g: &crate::control::gains::MssGains, tau_z_per_s: f64) -> LoopRates {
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
///
/// The law, the estimator and the observer use the model; the plant's own mass, input gain
/// (supply pressure) and friction may differ (`with_plant`), and `valve_time_constant_s` and
/// `dead_time_cycles` are the plant's valve (the force predictor keeps the model's in its spec).
#[derive(Debug, Clone)]
pub struct LoopSpec {
    /// The model's mass (the law's M).
    pub mass_kg: f64,
    /// The plant's mass.
    pub plant_mass_kg: f64,
    /// The plant's F_st and F_cl over the model's: its bristles decay 1/this as fast.
    pub plant_friction_scale: f64,
    pub period_s: f64,
    pub valve_time_constant_s: f64,
    pub dead_time_cycles: usize,
    pub estimator: EstimatorKind,
    low_pass: Butterworth2,
    kalman: KalmanVelocity,
    /// The Kalman filter subtracts its own LuGre friction (`estimator.kalman_friction_model`).
    pub kalman_friction: bool,
    input_gain: InputGain,
    /// The plant's B(x, p) (its own supply pressure).
    plant_input_gain: InputGain,
    /// Some(B̂) when the law divides by the constant B̂.
    pub constant_b_hat: Option<f64>,
    pub lugre: bool,
    pub friction_feedforward: bool,
    /// The law adds the Kalman filter's d̂ to F̂.
    pub disturbance_compensation: bool,
    /// The law's force prediction over the dead time (`controller.force_prediction`).
    pub force_prediction: Option<crate::control::prediction::PredictionSpec>,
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
            plant_mass_kg: params.rig.mass_kg,
            plant_friction_scale: 1.0,
            period_s: ts,
            valve_time_constant_s: params.sensors.valve_time_constant_s,
            dead_time_cycles: params.sensors.valve_dead_time_cycles as usize,
            estimator: params.estimator.kind,
            low_pass: Butterworth2::new(params.estimator.cutoff_hz, ts),
            kalman: KalmanVelocity::new(&params.estimator.kalman, params.rig.mass_kg, ts),
            kalman_friction: params.estimator.kalman_friction.is_some(),
            input_gain: InputGain::new(&params.rig),
            plant_input_gain: InputGain::new(&params.rig),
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

    /// This loop on a plant that differs from the model by `v` (`model_rig`: the model's rig).
    pub fn with_plant(&self, model_rig: &crate::config::params::Rig, v: &crate::design::uncertainty::PlantVariant) -> LoopSpec {
        let mut spec = self.clone();
        spec.plant_mass_kg = self.mass_kg * v.mass_scale;
        spec.plant_friction_scale = v.friction_scale;
        spec.valve_time_constant_s = self.valve_time_constant_s * v.valve_lag_scale;
        spec.dead_time_cycles = self.dead_time_cycles + v.extra_dead_time_periods;
        let mut rig = model_rig.clone();
        rig.supply_pressure_pa = v.supply_pa;
        spec.plant_input_gain = InputGain::new(&rig);
        spec
    }

    pub fn input_gain(&self) -> &InputGain {
        &self.input_gain
    }

    /// B_plant / B_law at a point: 1 for the state-dependent law on the model, B(x, p)/B̂ for the
    /// constant one.
    pub fn gain_ratio(&self, point: &OperatingPoint) -> f64 {
        self.b_plant_at(point) / self.constant_b_hat.unwrap_or_else(|| self.b_model_at(point))
    }

    /// The law's B at a point (the model's).
    fn b_model_at(&self, p: &OperatingPoint) -> f64 {
        self.input_gain.n_per_s_v(p.x_m, p.p1_pa, p.p2_pa, p.extending)
    }

    /// The plant's B at a point.
    fn b_plant_at(&self, p: &OperatingPoint) -> f64 {
        self.plant_input_gain.n_per_s_v(p.x_m, p.p1_pa, p.p2_pa, p.extending)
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
        self.pole_radii(rates, point, gain_scale, 0.0)[0]
    }

    /// [largest |z| of all poles, largest |z| of the poles faster than `fast_per_s`] at `point`:
    /// a pole z is fast when |ln z| / Ts >= `fast_per_s` (a slow real pole near 1, such as the
    /// observer's integral action, is not; an oscillating mode near the unit circle is).
    pub fn pole_radii(&self, rates: &LoopRates, point: &OperatingPoint, gain_scale: f64, fast_per_s: f64) -> [f64; 2] {
        let m = self.matrix(rates, point, gain_scale);
        let (mut all, mut fast) = (0.0f64, 0.0f64);
        for z in m.complex_eigenvalues().iter() {
            let r = z.norm();
            all = all.max(r);
            if z.ln().norm() >= fast_per_s * self.period_s {
                fast = fast.max(r);
            }
        }
        let finite = |r: f64| if r.is_finite() { r } else { f64::INFINITY };
        [finite(all), finite(fast)]
    }
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, SensorProfile};

    fn spec_of(edit: impl FnOnce(&mut Config)) -> LoopSpec {
        let mut c = Config::default();
        edit(&mut c);
        let p = Params::designed(&c).expect("valid");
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
