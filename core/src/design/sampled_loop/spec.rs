//! What the linearised loop is: its operating points and everything its matrix needs besides
//! the rates (the matrix itself is `super::builder`'s).

use crate::config::params::{EstimatorKind, Params};
use crate::control::input_gain::InputGain;
use crate::estimation::estimator::Butterworth2;
use crate::estimation::kalman::KalmanVelocity;

use crate::config::params::LoopRates;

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
    /// The law's M: the model's, or the plant's where the law adapts it.
    pub mass_kg: f64,
    /// The model's mass (what the rates are designed for).
    pub model_mass_kg: f64,
    /// The plant's mass.
    pub plant_mass_kg: f64,
    /// The plant's F_st and F_cl over the model's: its bristles decay 1/this as fast.
    pub plant_friction_scale: f64,
    pub period_s: f64,
    pub valve_time_constant_s: f64,
    pub dead_time_cycles: usize,
    pub estimator: EstimatorKind,
    pub(super) low_pass: Butterworth2,
    pub(super) kalman: KalmanVelocity,
    /// The Kalman filter subtracts its own LuGre friction (`estimator.kalman_friction_model`).
    pub kalman_friction: bool,
    pub(super) input_gain: InputGain,
    /// The plant's B(x, p) (its own supply pressure).
    pub(super) plant_input_gain: InputGain,
    /// Some(B̂) when the law divides by the constant B̂.
    pub constant_b_hat: Option<f64>,
    /// The law's B uses the supply it estimates online (`controller.adapt_supply`): on a plant
    /// of another supply the converged law divides by that plant's B.
    pub adapts_supply: bool,
    /// M is estimated online (`controller.adapt_mass`): on a plant of another mass the converged
    /// law and the Kalman filter run that plant's M.
    pub adapts_mass: bool,
    /// F_st and F_cl are scaled online (`controller.adapt_friction`): on a plant of another
    /// friction the converged observers run that plant's static map.
    pub adapts_friction: bool,
    /// The scale of the static map the observers run (their bristles decay as σ0|v|/(scale q)).
    pub observer_friction_scale: f64,
    pub lugre: bool,
    pub friction_feedforward: bool,
    /// The law adds the Kalman filter's d̂ to F̂.
    pub disturbance_compensation: bool,
    /// λ of `controller.pneumatic_estimate_weight`: the law cancels P at λ x̂2 + (1 − λ) x2d.
    pub pneumatic_estimate_weight: f64,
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
            model_mass_kg: params.rig.mass_kg,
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
            adapts_supply: params.controller.options.supply_adaptation.is_some(),
            adapts_mass: params.controller.options.mass_adaptation.is_some(),
            adapts_friction: params.estimator.adapts_friction(),
            observer_friction_scale: 1.0,
            lugre: params.controller.kind == crate::config::ControllerKind::Lugre,
            friction_feedforward: params.controller.options.friction_feedforward,
            disturbance_compensation: params.controller.options.disturbance_compensation && params.estimator.kind == EstimatorKind::Kalman,
            pneumatic_estimate_weight: params.controller.options.pneumatic_estimate_weight,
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
        if self.adapts_supply {
            spec.input_gain = spec.plant_input_gain;
        }
        if self.adapts_mass {
            spec.mass_kg = spec.plant_mass_kg;
            spec.kalman.set_mass(crate::estimation::estimator::filter_mass_for(spec.plant_mass_kg, self.model_mass_kg));
        }
        if self.adapts_friction {
            spec.observer_friction_scale = v.friction_scale;
        }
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
    pub(super) fn b_model_at(&self, p: &OperatingPoint) -> f64 {
        self.input_gain.n_per_s_v(p.x_m, p.p1_pa, p.p2_pa, p.extending)
    }

    /// The plant's B at a point.
    pub(super) fn b_plant_at(&self, p: &OperatingPoint) -> f64 {
        self.plant_input_gain.n_per_s_v(p.x_m, p.p1_pa, p.p2_pa, p.extending)
    }

    /// Per-sample gain of the force loop, (τ3/θ3 + τ1/θ1 + τ2/(θ2 M)) · B/B_model · Ts.
    pub fn loop_gain(&self, rates: &LoopRates, point: &OperatingPoint) -> f64 {
        (rates.r3_per_s + rates.r1_per_s + rates.r2_n_s_per_m / self.mass_kg) * self.gain_ratio(point) * self.period_s
    }
}
