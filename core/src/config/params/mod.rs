//! Validated parameters. [`Params::new`] is the only way to build them, so every step function
//! downstream works on values that are finite and within range and can never fail.
//!
//! One file per part of the result (the validation helpers and [`ParamError`] are
//! `crate::config::validate`): the rig, friction, the simulated plant's model and initial state (`rig`), the simulated sensors (`sensors`), the
//! estimator and friction observer (`estimator`) and the controller (`controller`); this file
//! puts them together.

mod controller;
pub mod design;
mod estimator;
mod period;
mod plausibility;
mod rig;
mod sensors;
pub mod uncertainty;

use crate::config::drift::{Drift, DriftKey};
use crate::config::{Config, GainDefaults, SafeState};
use crate::model::friction::LugreModel;

use self::controller::controller;
use self::estimator::{estimator, observer};
use self::rig::{plant, validate_friction, validate_rig};
use self::sensors::sensors;
use crate::config::validate::{within, within_u32};

pub use self::controller::{ControlOptions, ControllerSetup, PredictionSpec, SupplyAdaptationSpec};
pub use self::design::{AutoDesign, AutoShape, LoopRates, ResolvedDesign};
pub use self::plausibility::{implausible, Implausible};
pub use self::period::Period;
pub use self::estimator::{EstimatorKind, EstimatorSetup, KalmanFriction, KalmanTuning, ObserverSetup, ObserverVelocity};
pub use self::rig::{PlantModel, PlantSetup, Rig};
pub use crate::model::sensor::SensorModel;
pub use crate::config::validate::ParamError;

pub use crate::config::DEFAULT_SUBSTEPS;
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetySetup {
    pub max_missed_cycles: u32,
    pub safe_state: SafeState,
}

/// Everything validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// The model's rig: what the estimator, observer, controller and gain design assume.
    pub rig: Rig,
    /// The model's friction.
    pub friction: LugreModel,
    /// The simulated plant's rig, friction and sensors: the model with `[truth]` on top.
    pub truth: PlantModel,
    /// The model's sensors and valves: what the estimator and the design assume (the simulated
    /// plant's are `truth.sensors`).
    pub sensors: SensorModel,
    pub plant: PlantSetup,
    pub period: Period,
    pub estimator: EstimatorSetup,
    /// Observer gain τz, 1/s: `observer.tau_z_per_s`, or the profile's until the design step
    /// ([`Params::with_design`]) puts in the designed one.
    pub tau_z_per_s: f64,
    pub observer: ObserverSetup,
    pub controller: ControllerSetup,
    pub safety: SafetySetup,
    pub flush_interval_ms: u32,
    /// `viewer.window_s`: the live views' scrolling window, s (0: the whole run).
    pub viewer_window_s: f64,
    /// The DAQ bridge's board and channel map.
    pub daq: crate::config::daq::DaqSetup,
    /// Real-time treatment of the clock master.
    pub realtime: crate::config::realtime::RealtimeSetup,
    /// The plants the auto design keeps stable besides the model (`[design.uncertainty]`).
    pub uncertainty: self::uncertainty::UncertaintyBox,
}

impl Params {
    /// Validates `config`; nothing is designed here. The auto design is its own step
    /// (`crate::design::resolve`, or `Params::designed` for both at once), whose result
    /// [`Params::with_design`] puts in.
    pub fn new(config: &Config) -> Result<Params, ParamError> {
        let rig = validate_rig("rig", &config.rig)?;
        let friction = validate_friction("friction", &config.friction)?;
        let truth_rig = validate_rig("truth.rig", &config.truth.rig(&config.rig))?;
        let truth_friction = validate_friction("truth.friction", &config.truth.friction(&config.friction))?;
        let period = Period::from_us(within_u32("timing.period_us", config.timing.period_us, 100, 100_000)?);
        let daq = crate::config::daq::DaqSetup::new(&config.daq)?;
        // The simulated sensors add the plant's atmosphere back to their gauge readings.
        let atmosphere_pa = truth_rig.atmosphere_pa;
        // The model's first: a bad [sensors] value the truth inherits is named as the model's key.
        let model_sensors = sensors("sensors", &config.sensors, config, period, atmosphere_pa)?;
        let truth_sensors = sensors("truth.sensors", &config.truth.sensors(&config.sensors), config, period, atmosphere_pa)?;
        let sensors = model_sensors;
        let drift = config
            .truth
            .drift
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let from = match d.key {
                    DriftKey::SupplyPressurePa => truth_rig.supply_pressure_pa,
                    DriftKey::MassKg => truth_rig.mass_kg,
                    DriftKey::FrictionScale => 1.0,
                };
                Drift::new(i, d, from, truth_rig.atmosphere_pa)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let truth = PlantModel { rig: truth_rig, friction: truth_friction, sensors: truth_sensors, drift };
        // The initial state is the plant's: within its stroke, at its atmosphere.
        let plant = plant(config, &truth.rig)?;
        let observer = observer(config)?;
        let estimator = estimator(config, &sensors, period, &friction, &observer)?;
        let controller = controller(&config.controller, &config.observer, &rig)?;
        // auto: the profile's until the design step replaces it.
        let tau_z_per_s = observer.explicit_tau_z_per_s.unwrap_or(GainDefaults::of(controller.profile).tau_z_per_s);
        let safety = SafetySetup {
            max_missed_cycles: within_u32("safety.max_missed_cycles", config.safety.max_missed_cycles, 1, 10_000)?,
            safe_state: config.safety.safe_state,
        };
        let flush_interval_ms = within_u32("logger.flush_interval_ms", config.logger.flush_interval_ms, 1, 10_000)?;
        let viewer_window_s = within("viewer.window_s", config.viewer.window_s, 0.0, 3600.0)?;
        let mut controller = controller;
        if config.controller.force_prediction {
            controller.options.force_prediction = Some(PredictionSpec {
                dead_time_cycles: sensors.valve_dead_time_cycles as usize,
                valve_time_constant_s: sensors.valve_time_constant_s,
                period_s: period.s,
            });
        }
        let realtime = crate::config::realtime::RealtimeSetup::new(&config.realtime)?;
        let ideal_valves = sensors.valve_time_constant_s == 0.0 && sensors.valve_dead_time_cycles == 0;
        let delayed_weight = if ideal_valves { 1.0 } else { GainDefaults::of(controller.profile).pneumatic_estimate_weight_delayed };
        controller.options.pneumatic_estimate_weight =
            within("controller.pneumatic_estimate_weight", config.controller.pneumatic_estimate_weight.unwrap_or(delayed_weight), 0.0, 1.0)?;
        let uncertainty = self::uncertainty::UncertaintyBox::new(&config.design.uncertainty, rig.supply_pressure_pa, rig.atmosphere_pa, ideal_valves)?;
        // B(x, p, sign u) is what the estimate feeds; the constant B̂ has no supply in it.
        if config.controller.adapt_supply.unwrap_or(GainDefaults::of(controller.profile).adapt_supply) && controller.options.state_input_gain {
            controller.options.supply_adaptation = Some(SupplyAdaptationSpec {
                dead_time_cycles: sensors.valve_dead_time_cycles as usize,
                valve_time_constant_s: sensors.valve_time_constant_s,
                period_s: period.s,
                supply_range_pa: uncertainty.supply_pa,
            });
        }
        let mut estimator = estimator;
        // d̂ is what the mass is read from: only the Kalman filter has it.
        if config.controller.adapt_mass.unwrap_or(GainDefaults::of(controller.profile).adapt_mass) && estimator.kind == EstimatorKind::Kalman {
            let range_kg = uncertainty.mass_scale.map(|s| s * rig.mass_kg);
            controller.options.mass_adaptation = Some(range_kg);
            estimator.mass_range_kg = Some(range_kg);
        }
        // d̂ is what the scale is read from, against the filter's own friction model.
        if config.controller.adapt_friction.unwrap_or(GainDefaults::of(controller.profile).adapt_friction) && estimator.kind == EstimatorKind::Kalman {
            if let Some(f) = estimator.kalman_friction.as_mut() {
                f.scale_range = Some(uncertainty.friction_scale);
            }
        }
        Ok(Params {
            rig,
            friction,
            truth,
            sensors,
            plant,
            period,
            estimator,
            tau_z_per_s,
            observer,
            controller,
            safety,
            flush_interval_ms,
            viewer_window_s,
            daq,
            realtime,
            uncertainty,
        })
    }

    /// These parameters with the design step's result in: what the stages run.
    pub fn with_design(mut self, design: &ResolvedDesign) -> Params {
        self.controller.auto = design.auto;
        self.tau_z_per_s = design.tau_z_per_s;
        self
    }

    /// The designed part of these parameters, as [`Params::with_design`] takes it.
    pub fn design(&self) -> ResolvedDesign {
        ResolvedDesign { auto: self.controller.auto, tau_z_per_s: self.tau_z_per_s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{EstimatorChoice, GainDesign, GainProfile, SensorProfile};

    fn err_of(edit: impl FnOnce(&mut Config)) -> ParamError {
        let mut c = Config::default();
        edit(&mut c);
        Params::new(&c).expect_err("config should be rejected")
    }

    #[test]
    fn defaults_are_valid() {
        let p = Params::designed(&Config::default()).expect("defaults valid");
        assert_eq!(p.estimator.kind, EstimatorKind::Measured);
        // The auto profile designs τz with the position loop: σ0 τz = κ r1² r2.
        let auto = p.controller.auto.expect("auto design");
        let r = auto.rates;
        let expected = p.controller.auto_shape.integral_ratio * r.r1_per_s * r.r1_per_s * r.r2_n_s_per_m / p.friction.sigma0_n_per_m;
        assert!((p.tau_z_per_s - expected).abs() <= 1e-12 * expected, "{} vs {expected}", p.tau_z_per_s);
        assert!(auto.stable);
        assert!(p.controller.options.state_input_gain && p.controller.options.friction_feedforward);
        assert!(p.observer.friction_bound_n.is_finite());
        assert_eq!(p.period.ns, 1_160_000);
        let mut c = Config::default();
        c.controller.profile = GainProfile::Tuned;
        let tuned = Params::designed(&c).expect("tuned valid");
        assert_eq!(tuned.tau_z_per_s, 50.0);
        assert!(tuned.controller.auto.is_none() && !tuned.controller.options.state_input_gain);
        assert_eq!(tuned.observer.friction_bound_n, f64::INFINITY);
    }

    #[test]
    fn bad_values_name_their_key() {
        type Edit = Box<dyn FnOnce(&mut Config)>;
        let cases: Vec<(Edit, &str)> = vec![
            (Box::new(|c| c.rig.mass_kg = -0.5), "rig.mass_kg"),
            (Box::new(|c| c.rig.area1_m2 = 0.0), "rig.area1_m2"),
            (Box::new(|c| c.rig.temperature_k = f64::NAN), "rig.temperature_k"),
            (Box::new(|c| c.rig.dead_volume1_m3 = 0.0), "rig.dead_volume1_m3"),
            (Box::new(|c| c.rig.supply_pressure_pa = 0.9e5), "rig.supply_pressure_pa"),
            (Box::new(|c| c.timing.period_us = 0), "timing.period_us"),
            (Box::new(|c| c.controller.u_limit_v = 6.0), "controller.u_limit_v"),
            (Box::new(|c| c.controller.theta1_m = f64::INFINITY), "controller.theta1_m"),
            (Box::new(|c| c.friction.extend.static_force_n = 1.0), "friction.extend.static_force_n"),
            (Box::new(|c| c.plant.initial_position_m = 0.5), "plant.initial_position_m"),
            (Box::new(|c| c.plant.substeps = 0), "plant.substeps"),
            (Box::new(|c| c.sensors.adc_bits = Some(40)), "sensors.adc_bits"),
            (Box::new(|c| c.viewer.window_s = -1.0), "viewer.window_s"),
            (Box::new(|c| c.viewer.window_s = f64::NAN), "viewer.window_s"),
            (Box::new(|c| c.estimator.cutoff_hz = 1000.0), "estimator.cutoff_hz"),
            (Box::new(|c| c.controller.gain_design = GainDesign::Explicit), "controller.tau1_m_s"),
            (
                Box::new(|c| {
                    c.sensors.profile = SensorProfile::Rig;
                    c.estimator.kind = EstimatorChoice::Measured;
                }),
                "estimator.kind",
            ),
        ];
        for (edit, key) in cases {
            let e = err_of(edit);
            assert_eq!(e.key, key, "{e}");
            assert!(e.to_string().contains(key));
        }
    }

    #[test]
    fn rig_profile_resolves_realism() {
        let mut c = Config::default();
        c.sensors.profile = SensorProfile::Rig;
        let p = Params::designed(&c).expect("valid");
        assert!(!p.sensors.velocity_measured);
        assert_eq!(p.sensors.adc_bits, 12);
        assert_eq!(p.sensors.valve_dead_time_cycles, 1);
        // Without a velocity sensor: the Kalman filter for the auto profile, the paper's
        // differentiator for the others.
        assert_eq!(p.estimator.kind, EstimatorKind::Kalman);
        c.controller.profile = GainProfile::Tuned;
        assert_eq!(Params::designed(&c).expect("valid").estimator.kind, EstimatorKind::Differentiator);
    }
}
