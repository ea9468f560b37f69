//! The control side: the multiple-surface sliding law (Eqs. 22-24, 28, 37), with or without F̂,
//! here; its gains, input gain, friction compensator, force prediction and the command rule in
//! the submodules.

pub mod bumpless;
pub mod compensator;
pub mod force_loop;
pub mod gains;
pub mod input_gain;
pub mod law;
pub mod observer_velocity;
pub mod prediction;
pub mod safe_command;
pub mod supply_estimate;
pub mod valve_lag;

use crate::estimation::estimator::StateEstimate;
use crate::model::friction::{FrictionEstimate, LugreModel};
use self::gains::MssGains;
use crate::model::gas::valve_pair_v;
use crate::control::input_gain::InputGain;
use crate::config::params::{ControlOptions, Params, Rig};
use crate::control::prediction::ForcePredictor;
use self::safe_command::CommandLimit;
use self::supply_estimate::SupplyEstimator;
use crate::trajectory::{ReferenceSample, Trajectory};

/// Every term of one control step, for the logger and the viewer.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// s1 = x1 - x1d, m.
    pub s1_m: f64,
    /// s2 = x2 - x2d, m/s.
    pub s2_m_s: f64,
    /// s3 = x3 - x3d, N.
    pub s3_n: f64,
    /// Desired velocity x2d, m/s.
    pub x2d_m_s: f64,
    /// ẋ2d, m/s².
    pub x2d_dot_m_s2: f64,
    /// Desired force x3d, N.
    pub x3d_n: f64,
    /// Known part of ẋ3d, N/s.
    pub x3d1_dot_n_per_s: f64,
    /// P(x, p, v), N/s: the compression the law cancelled, at v = λ x̂2 + (1 − λ) x2d
    /// (`controller.pneumatic_estimate_weight`; λ = 1: the paper's P(x, t)).
    pub p_term_n_per_s: f64,
    /// The input gain the command was divided by (B̂, or B(x, p, sign u) of Eq. 15), N/(s V).
    pub input_gain_n_per_s_v: f64,
    /// The supply pressure B(x, p, sign u) was computed with (p̂_s when adapted), Pa absolute.
    pub supply_hat_pa: f64,
    /// The law's M (M̂ when adapted), kg.
    pub mass_hat_kg: f64,
    /// u before saturation, V.
    pub u_unsat_v: f64,
    /// u after saturation, V.
    pub u_v: f64,
    /// Valve 1 command 2.5 + u, V.
    pub u1_v: f64,
    /// Valve 2 command 2.5 - u, V.
    pub u2_v: f64,
    /// The command was saturated.
    pub saturated: bool,
    /// An input or intermediate was not finite: the command was replaced by neutral (u = 0).
    pub non_finite: bool,
    /// The force loop of a break-away test made this command (x3d is F_d, ẋ3d1 is Ḟ_d).
    pub force_test: bool,
}

/// s1 = x1 - x1d: the one definition shared by the observer and the controller.
pub fn position_surface_m(x1_m: f64, reference: &ReferenceSample) -> f64 {
    x1_m - reference.x_m
}

#[derive(Debug, Clone, PartialEq)]
pub struct MssController {
    gains: MssGains,
    /// The law's M: the model's, or M̂ when adapted, kg.
    mass_kg: f64,
    /// The mass the gains were designed for, kg.
    model_mass_kg: f64,
    u_limit_v: f64,
    /// The chambers' geometry: P(x, t), and B(x, p, sign u) when `state_input_gain`.
    input_gain: InputGain,
    /// Divide by B(x, p1, p2, sign u) from the measured state instead of the constant B̂.
    state_input_gain: bool,
    /// Some: the friction estimate's known effect on ẋ3d is fed forward (see [`ControlOptions`]).
    friction_feedforward: Option<LugreModel>,
    /// Add the estimate's d̂ to F̂ (see [`ControlOptions`]).
    disturbance_compensation: bool,
    /// Some: s3 compares x3d with the force predicted over the dead time.
    predictor: Option<ForcePredictor>,
    /// Some: B uses the supply estimated online.
    supply: Option<SupplyEstimator>,
    /// Some: the law runs the estimator's M̂, projected onto this range, kg.
    mass_range_kg: Option<[f64; 2]>,
    /// λ: P(x, p, v) is cancelled at v = λ x̂2 + (1 − λ) x2d (see [`ControlOptions`]).
    pneumatic_estimate_weight: f64,
}


impl MssController {
    pub fn new(gains: MssGains, rig: &Rig, friction: &LugreModel, u_limit_v: f64, options: ControlOptions) -> MssController {
        MssController {
            gains,
            mass_kg: rig.mass_kg,
            model_mass_kg: rig.mass_kg,
            u_limit_v,
            input_gain: InputGain::new(rig),
            state_input_gain: options.state_input_gain,
            friction_feedforward: options.friction_feedforward.then_some(*friction),
            disturbance_compensation: options.disturbance_compensation,
            predictor: options.force_prediction.map(ForcePredictor::new),
            supply: options.supply_adaptation.map(|spec| SupplyEstimator::new(rig, spec)),
            mass_range_kg: options.mass_adaptation,
            pneumatic_estimate_weight: options.pneumatic_estimate_weight,
        }
    }

    pub fn gains(&self) -> &MssGains {
        &self.gains
    }

    /// One step on this cycle's reference, state estimate and friction estimate (all zero for
    /// plain MSS).
    pub fn step(&mut self, r: &ReferenceSample, x: &StateEstimate, friction: &FrictionEstimate) -> ControlOutput {
        // The Kalman filter's d̂ is what its copy of the friction model misses: the model's error.
        let disturbance_n = if self.disturbance_compensation { x.disturbance_hat_n } else { 0.0 };
        let friction_hat_n = friction.friction_hat_n + disturbance_n;
        if let Some([lo, hi]) = self.mass_range_kg {
            // A sample without the estimate (0, NaN) keeps the mass in force.
            if x.mass_hat_kg.is_finite() && x.mass_hat_kg > 0.0 {
                self.mass_kg = x.mass_hat_kg.clamp(lo, hi);
            }
        }
        // None measured (NaN), or one at or below the atmosphere: that charges nothing (B = 0
        // would divide u by zero).
        let measured_supply_pa = (x.supply_pa > self.input_gain.atmosphere_pa()).then_some(x.supply_pa);
        if let Some(supply) = self.supply.as_mut() {
            supply.measured(measured_supply_pa);
            supply.observe(x.x1_m, x.p1_pa, x.p2_pa);
            self.input_gain.set_supply_pa(supply.estimate().supply_hat_pa);
        } else if let Some(supply_pa) = measured_supply_pa {
            // Not estimated: B runs on the measurement itself; a channel that fails keeps the
            // last usable one.
            self.input_gain.set_supply_pa(supply_pa);
        }
        let g = &self.gains;
        let m = self.mass_kg;
        let r1 = g.tau1_m_s / g.theta1_m;
        // τ2/θ2 is a force per velocity error designed as the velocity loop's rate × the model's
        // mass: with M̂ the rate, not the force, is kept.
        let r2 = g.tau2_n / g.theta2_m_s * m / self.model_mass_kg;
        let r3 = g.tau3_n_per_s / g.theta3_n;

        let s1 = position_surface_m(x.x1_m, r);
        let x2d = r.v_m_s - r1 * s1;
        let s2 = x.x2_m_s - x2d;
        let x2d_dot = r.a_m_s2 - r1 * (x.x2_m_s - r.v_m_s);
        let x3d = m * x2d_dot + friction_hat_n - r2 * s2;
        let compression = |v_m_s: f64| self.input_gain.pneumatic_term_n_per_s(x.x1_m, x.p1_pa, x.p2_pa, v_m_s);
        // The compression the law cancels: at x̂2 it feeds the estimate's noise and, through the
        // valves' delay, a stroke end's air spring (100-150 Hz with a light payload) back as a
        // force; at x2d = x̂2 − s2 the rest, kp s2, is the air spring damping the velocity
        // surface (docs/delay-aware-design.md, "The compression term"). Beyond the surface's
        // boundary layer θ2 (a step's approach: x2d of metres per second, the piston at rest)
        // x2d is no velocity the piston has, and cancelling it read as mass in d̂.
        // B at this cycle's x and p for each sign of the valve output, each worked out once
        // (the predictor asks for one per command in flight, the law for one more).
        let gain_by_sign = [std::cell::Cell::new(None), std::cell::Cell::new(None)];
        let gain_n_per_s_v = |extending: bool| {
            let cached = &gain_by_sign[usize::from(extending)];
            cached.get().unwrap_or_else(|| {
                let gain = self.input_gain.n_per_s_v(x.x1_m, x.p1_pa, x.p2_pa, extending);
                cached.set(Some(gain));
                gain
            })
        };
        let lambda = self.pneumatic_estimate_weight;
        let compression_velocity_m_s = if lambda == 1.0 { x.x2_m_s } else { x.x2_m_s - (1.0 - lambda) * s2.clamp(-g.theta2_m_s, g.theta2_m_s) };
        let p_cancelled = compression(compression_velocity_m_s);
        let x3_n = match &self.predictor {
            // The predictor integrates the plant's force rate: the compression at x̂2.
            Some(p) => {
                let p_term = if lambda == 1.0 { p_cancelled } else { compression(x.x2_m_s) };
                p.predict_n(x.x3_n, p_term, gain_n_per_s_v)
            }
            None => x.x3_n,
        };
        let s3 = x3_n - x3d;
        let mut x3d1_dot = m * r.j_m_s3 + m * r1 * r.a_m_s2 + r2 * x2d_dot - (m * r1 + r2) * x.x3_n / m;
        if let Some(model) = &self.friction_feedforward {
            // ẍ1 = (x3 - F)/M, and dF̂/dt ≈ σ0 dŵ/dt + σ2 ẋ2d (σ1 d²ŵ/dt² left out: it is noise).
            let friction_rate = model.sigma0_n_per_m * friction.bristle_rate_hat_m_s + model.set(x.x2_m_s).viscous_n_s_per_m * x2d_dot;
            x3d1_dot += (m * r1 + r2) * friction_hat_n / m + friction_rate;
        }
        let numerator = x3d1_dot - p_cancelled - r3 * s3;
        // sign u = sign of the numerator, since B > 0: the direction is known before B is.
        let input_gain = if self.state_input_gain {
            gain_n_per_s_v(numerator > 0.0)
        } else {
            g.b_hat_n_per_s_v
        };
        let u_unsat = numerator / input_gain;

        let non_finite = !safe_command::is_finite(u_unsat);
        let u = CommandLimit::symmetric(self.u_limit_v).apply(u_unsat);
        if let Some(p) = self.predictor.as_mut() {
            p.record(u);
        }
        if let Some(supply) = self.supply.as_mut() {
            supply.record(u);
        }
        let [u1_v, u2_v] = valve_pair_v(u);
        ControlOutput {
            s1_m: s1,
            s2_m_s: s2,
            s3_n: s3,
            x2d_m_s: x2d,
            x2d_dot_m_s2: x2d_dot,
            x3d_n: x3d,
            x3d1_dot_n_per_s: x3d1_dot,
            p_term_n_per_s: p_cancelled,
            input_gain_n_per_s_v: input_gain,
            supply_hat_pa: self.input_gain.supply_pa(),
            mass_hat_kg: m,
            u_unsat_v: u_unsat,
            u_v: u,
            u1_v,
            u2_v,
            saturated: !non_finite && u_unsat.abs() > self.u_limit_v,
            non_finite,
            force_test: false,
        }
    }
}

/// Builds the controller for a trajectory (gains depend on its derivative bounds).
pub fn controller_for(params: &Params, trajectory: &Trajectory) -> MssController {
    let gains: MssGains = gains::design(&params.controller, &params.rig, &params.friction, &trajectory.bounds());
    MssController::new(gains, &params.rig, &params.friction, params.controller.u_limit_v, params.controller.options)
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::control::gains::design;
    use crate::config::params::Params;
    use crate::trajectory::Trajectory;

    fn controller() -> MssController {
        let p = Params::designed(&Config::default()).expect("defaults");
        let t = Trajectory::parse("step:0.1").expect("ok");
        MssController::new(design(&p.controller, &p.rig, &p.friction, &t.bounds()), &p.rig, &p.friction, 2.5, ControlOptions::default())
    }

    #[test]
    fn behind_the_reference_it_charges_chamber_1() {
        let mut c = controller();
        let r = ReferenceSample { x_m: 0.1, ..Default::default() };
        let x = StateEstimate { x1_m: 0.05, x2_m_s: 0.0, x3_n: 0.0, p1_pa: 1e5, p2_pa: 1e5, disturbance_hat_n: 0.0, friction_scale_hat: 1.0, mass_hat_kg: 0.0, supply_pa: f64::NAN, filter_friction: None };
        let out = c.step(&r, &x, &FrictionEstimate::default());
        assert!(out.u_v > 0.0 && out.u1_v > 2.5 && out.u2_v < 2.5);
        assert!((out.u1_v + out.u2_v - 5.0).abs() < 1e-12);
        let ahead = c.step(&r, &StateEstimate { x1_m: 0.15, ..x }, &FrictionEstimate::default());
        assert!(ahead.u_v < 0.0);
    }

    #[test]
    fn non_finite_inputs_give_a_neutral_command() {
        let mut c = controller();
        let r = ReferenceSample { x_m: 0.1, ..Default::default() };
        let x = StateEstimate { x1_m: 0.05, x2_m_s: f64::NAN, x3_n: 0.0, p1_pa: 1e5, p2_pa: 1e5, disturbance_hat_n: 0.0, friction_scale_hat: 1.0, mass_hat_kg: 0.0, supply_pa: f64::NAN, filter_friction: None };
        let out = c.step(&r, &x, &FrictionEstimate::default());
        assert!(out.non_finite);
        assert_eq!((out.u_v, out.u1_v, out.u2_v), (0.0, 2.5, 2.5));
    }

    #[test]
    fn saturation_is_reported_with_the_unsaturated_value() {
        let mut c = controller();
        let r = ReferenceSample { x_m: 0.3, ..Default::default() };
        let x = StateEstimate { x1_m: 0.0, x2_m_s: 0.0, x3_n: 0.0, p1_pa: 1e5, p2_pa: 1e5, disturbance_hat_n: 0.0, friction_scale_hat: 1.0, mass_hat_kg: 0.0, supply_pa: f64::NAN, filter_friction: None };
        let out = c.step(&r, &x, &FrictionEstimate::default());
        assert!(out.saturated && out.u_unsat_v > 2.5 && out.u_v == 2.5);
    }

    #[test]
    fn the_compression_is_cancelled_at_the_weighted_velocity() {
        let p = Params::designed(&Config::default()).expect("defaults");
        let t = Trajectory::parse("step:0.1").expect("ok");
        let gains = design(&p.controller, &p.rig, &p.friction, &t.bounds());
        let r = ReferenceSample { x_m: 0.1, v_m_s: 0.05, ..Default::default() };
        let x = StateEstimate { x1_m: 0.09, p1_pa: 3e5, p2_pa: 2.5e5, ..StateEstimate::default() };
        // x2d = ẋ1d − τ1/θ1 s1 does not depend on x̂2: the estimate 50 mm/s off it, within θ2.
        let x2d_m_s = MssController::new(gains, &p.rig, &p.friction, 2.5, ControlOptions::default()).step(&r, &x, &FrictionEstimate::default()).x2d_m_s;
        let x = StateEstimate { x2_m_s: x2d_m_s + 0.05, ..x };
        let at = |lambda: f64| {
            let options = ControlOptions { state_input_gain: true, pneumatic_estimate_weight: lambda, ..ControlOptions::default() };
            MssController::new(gains, &p.rig, &p.friction, 2.5, options).step(&r, &x, &FrictionEstimate::default())
        };
        let g = InputGain::new(&p.rig);
        let compression = |v: f64| g.pneumatic_term_n_per_s(x.x1_m, x.p1_pa, x.p2_pa, v);
        let paper = at(1.0);
        assert_eq!(paper.p_term_n_per_s, compression(x.x2_m_s));
        let desired = at(0.0);
        assert!(desired.x2d_m_s != x.x2_m_s);
        assert!((desired.p_term_n_per_s - compression(desired.x2d_m_s)).abs() < 1e-9 * compression(desired.x2d_m_s).abs());
        let blend = at(0.2);
        let expected = 0.2 * compression(x.x2_m_s) + 0.8 * compression(desired.x2d_m_s);
        assert!((blend.p_term_n_per_s - expected).abs() < 1e-9 * expected.abs(), "{} vs {expected}", blend.p_term_n_per_s);
        assert!(blend.u_unsat_v != paper.u_unsat_v);
        // Far outside the velocity surface's boundary layer θ2 the correction stops at θ2.
        let fast = StateEstimate { x2_m_s: 1.5, ..x };
        let far = MssController::new(gains, &p.rig, &p.friction, 2.5, ControlOptions { state_input_gain: true, pneumatic_estimate_weight: 0.2, ..ControlOptions::default() })
            .step(&r, &fast, &FrictionEstimate::default());
        let bounded = compression(1.5 - 0.8 * gains.theta2_m_s);
        assert!((far.p_term_n_per_s - bounded).abs() < 1e-9 * bounded.abs(), "{} vs {bounded}", far.p_term_n_per_s);
    }

    #[test]
    fn a_measured_supply_sets_b_and_one_at_the_atmosphere_keeps_the_last() {
        let p = Params::designed(&Config::default()).expect("defaults");
        let t = Trajectory::parse("step:0.1").expect("ok");
        let options = ControlOptions { state_input_gain: true, ..ControlOptions::default() };
        let mut c = MssController::new(design(&p.controller, &p.rig, &p.friction, &t.bounds()), &p.rig, &p.friction, 2.5, options);
        let r = ReferenceSample { x_m: 0.1, ..Default::default() };
        let x = StateEstimate { x1_m: 0.05, p1_pa: 2e5, p2_pa: 2e5, ..StateEstimate::default() };
        let model = c.clone().step(&r, &x, &FrictionEstimate::default());
        assert_eq!(model.supply_hat_pa, p.rig.supply_pressure_pa);
        let measured = c.step(&r, &StateEstimate { supply_pa: 7e5, ..x }, &FrictionEstimate::default());
        assert_eq!(measured.supply_hat_pa, 7e5);
        // Charging chamber 1 from a higher supply: more force rate per volt.
        assert!(measured.input_gain_n_per_s_v > model.input_gain_n_per_s_v, "{measured:?} {model:?}");
        for broken in [f64::NAN, p.rig.atmosphere_pa, 0.0, -1e5] {
            let out = c.step(&r, &StateEstimate { supply_pa: broken, ..x }, &FrictionEstimate::default());
            assert_eq!(out.supply_hat_pa, 7e5, "{broken}");
        }
    }
}
