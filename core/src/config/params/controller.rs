//! The controller's settings: gains, bounds and the profile's departures from the printed law.

use crate::config::validate::{finite, non_negative, positive, within, within_u32};
use super::{ParamError, Rig};
use crate::config::{ControllerConfig, ControllerKind, GainDefaults, GainDesign, GainProfile, ObserverConfig};


/// What the predictor knows of the valves (`crate::control::prediction`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictionSpec {
    /// Whole periods between a command and its effect on the valves.
    pub dead_time_cycles: usize,
    /// Valve first-order lag, s (0: none).
    pub valve_time_constant_s: f64,
    pub period_s: f64,
}

/// What the supply estimator knows (`crate::control::supply_estimate`): the model's valves and the
/// range `[design.uncertainty]` allows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupplyAdaptationSpec {
    /// Whole periods between a command and its effect on the valves.
    pub dead_time_cycles: usize,
    /// Valve first-order lag, s (0: none).
    pub valve_time_constant_s: f64,
    pub period_s: f64,
    /// p̂_s stays within this, Pa absolute.
    pub supply_range_pa: [f64; 2],
}

/// Where the law departs from the paper's printed form (off in the `paper` and `tuned`
/// profiles, and in `Default`; on in `auto`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOptions {
    /// Divide by B(x, p1, p2, sign u) of Eq. (15) rather than by the constant B̂.
    pub state_input_gain: bool,
    /// Add the friction estimate's part of ẋ3d, (M τ1/θ1 + τ2/θ2) F̂ / M + dF̂/dt, to the known
    /// part ẋ3d1. The paper leaves it to the robust gain τ3 (it treats F as unknown in ẍ1); with the
    /// low rates a delayed loop allows, the omitted term is a force error of several newtons.
    pub friction_feedforward: bool,
    /// Add the Kalman filter's disturbance estimate d̂ to F̂: with the filter's own friction
    /// model, d̂ is that model's error (a wrong F_st or σ2), which the observer's τz term alone
    /// corrects only slowly.
    pub disturbance_compensation: bool,
    /// Some: s3 uses x3 predicted over the valves' dead time from the commands already sent
    /// (a Smith predictor, [`crate::control::prediction`]) instead of the x3 measured now.
    pub force_prediction: Option<PredictionSpec>,
    /// Some: B(x, p, sign u) uses the supply estimated online from the pressures
    /// ([`crate::control::supply_estimate`]) instead of `rig.supply_pressure_pa`.
    pub supply_adaptation: Option<SupplyAdaptationSpec>,
    /// Some(M̂'s range, kg): the law runs the mass the estimator estimates online
    /// ([`crate::estimation::mass_estimate`]).
    pub mass_adaptation: Option<[f64; 2]>,
    /// λ of `controller.pneumatic_estimate_weight`: P(x, p, v) is cancelled at
    /// v = λ x̂2 + (1 − λ) x2d (1: the paper's x2).
    pub pneumatic_estimate_weight: f64,
}

impl Default for ControlOptions {
    /// The paper's law.
    fn default() -> Self {
        ControlOptions {
            state_input_gain: false,
            friction_feedforward: false,
            disturbance_compensation: false,
            force_prediction: None,
            supply_adaptation: None,
            mass_adaptation: None,
            pneumatic_estimate_weight: 1.0,
        }
    }
}

/// Controller settings; the gains are designed per trajectory by [`crate::control::gains::design`].
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSetup {
    pub kind: ControllerKind,
    pub profile: GainProfile,
    pub gain_design: GainDesign,
    pub theta1_m: f64,
    pub theta2_m_s: f64,
    pub theta3_n: f64,
    pub gamma1_m_s: f64,
    pub gamma2_n_per_kg: f64,
    pub gamma3_n_per_s: f64,
    pub alpha1_m_s: f64,
    pub mass_min_kg: f64,
    pub mass_max_kg: f64,
    pub tau1_m_s: Option<f64>,
    pub tau2_n: Option<f64>,
    pub tau3_n_per_s: Option<f64>,
    pub b_hat_n_per_s_v: Option<f64>,
    pub u_limit_v: f64,
    /// Departures of the law from the printed form, resolved from the profile.
    pub options: ControlOptions,
    /// Shape of the auto design (ratios of the rates, gain margin).
    pub auto_shape: super::AutoShape,
    /// The auto design's result (profile `auto` only): None from [`super::Params::new`], put in
    /// by the design step ([`super::Params::with_design`]).
    pub auto: Option<super::AutoDesign>,
}

pub(super) fn controller(c: &ControllerConfig, observer: &ObserverConfig, rig: &Rig) -> Result<ControllerSetup, ParamError> {
    let mass_min_kg = positive("controller.mass_min_kg", c.mass_min_kg.unwrap_or(rig.mass_kg))?;
    let mass_max_kg = positive("controller.mass_max_kg", c.mass_max_kg.unwrap_or(rig.mass_kg))?;
    if mass_max_kg < mass_min_kg {
        return Err(ParamError::new("controller.mass_max_kg", mass_max_kg, format!("must be >= controller.mass_min_kg ({mass_min_kg})")));
    }
    let opt = |key: &str, v: Option<f64>| v.map(|v| positive(key, v)).transpose();
    let state_input_gain = match c.input_gain {
        Some(choice) => choice == crate::config::InputGainChoice::State,
        None => GainDefaults::of(c.profile).input_gain == crate::config::InputGainChoice::State,
    };
    let setup = ControllerSetup {
        kind: c.kind,
        profile: c.profile,
        gain_design: c.gain_design,
        theta1_m: positive("controller.theta1_m", c.theta1_m)?,
        theta2_m_s: positive("controller.theta2_m_s", c.theta2_m_s)?,
        theta3_n: positive("controller.theta3_n", c.theta3_n)?,
        gamma1_m_s: positive("controller.gamma1_m_s", c.gamma1_m_s)?,
        gamma2_n_per_kg: positive("controller.gamma2_n_per_kg", c.gamma2_n_per_kg)?,
        gamma3_n_per_s: positive("controller.gamma3_n_per_s", c.gamma3_n_per_s)?,
        alpha1_m_s: positive("controller.alpha1_m_s", c.alpha1_m_s)?,
        mass_min_kg,
        mass_max_kg,
        tau1_m_s: opt("controller.tau1_m_s", c.tau1_m_s)?,
        tau2_n: opt("controller.tau2_n", c.tau2_n)?,
        tau3_n_per_s: opt("controller.tau3_n_per_s", c.tau3_n_per_s)?,
        b_hat_n_per_s_v: opt("controller.b_hat_n_per_s_v", c.b_hat_n_per_s_v)?,
        u_limit_v: finite("controller.u_limit_v", c.u_limit_v).and_then(|v| {
            if v > 0.0 && v <= 2.5 {
                Ok(v)
            } else {
                Err(ParamError::new("controller.u_limit_v", v, "must be > 0 and <= 2.5 (valve commands stay within 0-5 V)"))
            }
        })?,
        options: ControlOptions {
            state_input_gain,
            friction_feedforward: c.friction_feedforward.unwrap_or(GainDefaults::of(c.profile).friction_feedforward),
            disturbance_compensation: c
                .disturbance_compensation
                .unwrap_or(GainDefaults::of(c.profile).disturbance_compensation_with_lugre && c.kind == crate::config::ControllerKind::Lugre),
            // Filled in by Params::new, which knows the sensors' delays.
            force_prediction: None,
            supply_adaptation: None,
            mass_adaptation: None,
            pneumatic_estimate_weight: 1.0,
        },
        auto_shape: super::AutoShape {
            velocity_ratio: positive("controller.auto_velocity_ratio", c.auto_velocity_ratio)?,
            force_ratio: positive("controller.auto_force_ratio", c.auto_force_ratio)?,
            integral_ratio: non_negative("observer.auto_integral_ratio", observer.auto_integral_ratio)?,
            gain_margin: within("controller.auto_gain_margin", c.auto_gain_margin, 1.0, 100.0)?,
            delay_margin_cycles: within_u32("controller.auto_delay_margin_cycles", c.auto_delay_margin_cycles, 0, 10)? as usize,
        },
        auto: None,
    };
    if setup.gain_design == GainDesign::Explicit {
        for (key, v) in [
            ("controller.tau1_m_s", setup.tau1_m_s),
            ("controller.tau2_n", setup.tau2_n),
            ("controller.tau3_n_per_s", setup.tau3_n_per_s),
            ("controller.b_hat_n_per_s_v", setup.b_hat_n_per_s_v),
        ] {
            if v.is_none() {
                return Err(ParamError::new(key, "(unset)", "must be set when controller.gain_design = \"explicit\""));
            }
        }
    }
    Ok(setup)
}
