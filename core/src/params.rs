//! Validated parameters. [`Params::new`] is the only way to build them, so every step function
//! downstream works on values that are finite and within range and can never fail.

use crate::config::{
    Config, ControllerConfig, ControllerKind, EstimatorChoice, FrictionConfig, GainDesign, GainProfile,
    LugreSetConfig, ObserverConfig, RigConfig, SafeState, SensorProfile,
};
use crate::daq::{ChannelRole, DaqBackend};
use crate::friction::{LugreModel, LugreSet};
use crate::gas::Gas;
use crate::truth::PlantModel;
use thiserror::Error;

/// Default RK4 substeps per control period: the largest step whose steady-state metrics stay
/// within 1 % of a 16x finer one (see `core/tests/substep_convergence.rs`).
pub const DEFAULT_SUBSTEPS: u32 = 4;

/// A configuration value outside what is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid config: {key} = {value}: {allowed}")]
pub struct ParamError {
    /// The dotted key, e.g. `rig.mass_kg`.
    pub key: String,
    /// The offending value as written.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl ParamError {
    pub fn new(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ParamError {
        ParamError { key: key.to_string(), value: value.to_string(), allowed: allowed.into() }
    }
}

fn finite(key: &str, v: f64) -> Result<f64, ParamError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, "must be a finite number"))
    }
}

fn positive(key: &str, v: f64) -> Result<f64, ParamError> {
    if finite(key, v)? > 0.0 {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, "must be > 0"))
    }
}

fn non_negative(key: &str, v: f64) -> Result<f64, ParamError> {
    if finite(key, v)? >= 0.0 {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, "must be >= 0"))
    }
}

fn within(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ParamError> {
    if (lo..=hi).contains(&finite(key, v)?) {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, format!("must be within [{lo}, {hi}]")))
    }
}

fn within_u32(key: &str, v: u32, lo: u32, hi: u32) -> Result<u32, ParamError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, format!("must be within [{lo}, {hi}]")))
    }
}

/// The cylinder and valves, with the constants the equations need precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    pub mass_kg: f64,
    pub area1_m2: f64,
    pub area2_m2: f64,
    pub stroke_m: f64,
    pub dead_volume1_m3: f64,
    pub dead_volume2_m3: f64,
    pub valve_charge_gain_m2_per_v: f64,
    pub valve_vent_gain_m2_per_v: f64,
    pub supply_pressure_pa: f64,
    pub atmosphere_pa: f64,
    /// External force on the piston from the atmosphere on the rod annulus, N (0 when disabled).
    pub rod_atmosphere_force_n: f64,
    pub gas: Gas,
}

/// Realism of simulated sensors and valves, with the profile resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    pub profile: SensorProfile,
    pub velocity_measured: bool,
    pub valve_time_constant_s: f64,
    /// Dead time in whole control periods.
    pub valve_dead_time_cycles: u32,
    pub adc_bits: u32,
    pub dac_bits: u32,
    /// What the position ADC converts, m, [min, max]: with a `[daq]` board configured, the
    /// position channel's input range through its calibration (a ±10 V input wired 0-10 V uses
    /// half the codes, and a simulation of that config should too); else
    /// [0, sensors.position_range_m].
    pub position_adc_m: [f64; 2],
    /// The same for both pressure ADCs, Pa gauge (the board's absolute range less the rig's
    /// atmosphere); else [0, sensors.pressure_range_gauge_pa].
    pub pressure_adc_gauge_pa: [f64; 2],
    pub position_noise_m: f64,
    pub pressure_noise_pa: f64,
    pub position_offset_m: f64,
    pub pressure_offset_pa: f64,
    pub seed: u64,
}

/// Initial plant state and integration.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSetup {
    pub substeps: u32,
    pub initial: crate::plant::PlantState,
}

/// The control period, exact in nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Period {
    pub ns: u64,
    pub s: f64,
}

impl Period {
    pub fn from_us(us: u32) -> Period {
        Period { ns: u64::from(us) * 1000, s: f64::from(us) * 1e-6 }
    }

    /// Cycle time of cycle `k` in seconds: the one definition used by every process.
    pub fn cycle_time_s(&self, k: u64) -> f64 {
        k as f64 * self.s
    }

    pub fn cycle_time_ns(&self, k: u64) -> u64 {
        k * self.ns
    }
}

/// Which estimator runs, resolved from `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimatorKind {
    Measured,
    Differentiator,
    Kalman,
}

impl std::fmt::Display for EstimatorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            EstimatorKind::Measured => "measured",
            EstimatorKind::Differentiator => "differentiator",
            EstimatorKind::Kalman => "kalman",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSetup {
    pub kind: EstimatorKind,
    pub cutoff_hz: f64,
    pub kalman: crate::kalman::KalmanTuning,
    /// Some: the Kalman filter takes this LuGre model's friction (on its own velocity estimate,
    /// bounded like the observer's F̂) as a known force, so its d only carries the model error.
    pub kalman_friction: Option<KalmanFriction>,
}

/// The friction model inside the Kalman filter (`estimator.kalman_friction_model`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanFriction {
    pub model: LugreModel,
    /// |F| bound, N: the observer's `friction_bound_n`.
    pub bound_n: f64,
}

/// Controller settings; the gains are designed per trajectory by [`crate::gains::design`].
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
    pub options: crate::control::ControlOptions,
    /// Shape of the auto design (ratios of the rates, gain margin).
    pub auto_shape: crate::design::AutoShape,
    /// The auto design's result (profile `auto` only), filled in by [`crate::design::resolve_auto`].
    pub auto: Option<crate::design::AutoDesign>,
}

/// The friction observer's settings besides τz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverSetup {
    /// |F̂| is clamped here and ŵ stops integrating outward beyond it, N (infinite: no bound).
    pub friction_bound_n: f64,
}

fn observer(config: &Config) -> Result<ObserverSetup, ParamError> {
    let o = &config.observer;
    let f = &config.friction;
    let physical = f.extend.static_force_n.max(f.retract.static_force_n)
        + f.extend.viscous_n_s_per_m.max(f.retract.viscous_n_s_per_m) * config.controller.alpha1_m_s;
    let friction_bound_n = match o.friction_bound_n {
        Some(v) => positive("observer.friction_bound_n", v)?,
        // The paper's and our first profile keep the unbounded observer, to show what it does.
        None if config.controller.profile == GainProfile::Auto => 2.0 * physical,
        None => f64::INFINITY,
    };
    Ok(ObserverSetup { friction_bound_n })
}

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
    /// The simulated plant's rig and friction: the model with `[truth]` on top.
    pub truth: PlantModel,
    pub sensors: SensorModel,
    pub plant: PlantSetup,
    pub period: Period,
    pub estimator: EstimatorSetup,
    /// Observer gain τz, 1/s.
    pub tau_z_per_s: f64,
    pub observer: ObserverSetup,
    pub controller: ControllerSetup,
    pub safety: SafetySetup,
    pub flush_interval_ms: u32,
    /// `viewer.window_s`: the live views' scrolling window, s (0: the whole run).
    pub viewer_window_s: f64,
    /// The DAQ bridge's board and channel map.
    pub daq: crate::daq::DaqSetup,
    /// Real-time treatment of the clock master.
    pub realtime: crate::realtime::RealtimeSetup,
}

impl Params {
    pub fn new(config: &Config) -> Result<Params, ParamError> {
        let rig = validate_rig("rig", &config.rig)?;
        let friction = validate_friction("friction", &config.friction)?;
        let truth = PlantModel {
            rig: validate_rig("truth.rig", &config.truth.rig(&config.rig))?,
            friction: validate_friction("truth.friction", &config.truth.friction(&config.friction))?,
        };
        let period = Period::from_us(within_u32("timing.period_us", config.timing.period_us, 100, 100_000)?);
        let daq = crate::daq::DaqSetup::new(&config.daq)?;
        // The simulated sensors add the plant's atmosphere back to their gauge readings.
        let sensors = sensors(config, period, truth.rig.atmosphere_pa)?;
        // The initial state is the plant's: within its stroke, at its atmosphere.
        let plant = plant(config, &truth.rig)?;
        let observer = observer(config)?;
        let estimator = estimator(config, &sensors, period, &friction, &observer)?;
        let controller = controller(&config.controller, &config.observer, &rig)?;
        let tau_z_per_s = match config.observer.tau_z_per_s {
            Some(v) => non_negative("observer.tau_z_per_s", v)?,
            None => match controller.profile {
                // auto: replaced by the designed value below.
                GainProfile::Tuned | GainProfile::Auto => 50.0,
                GainProfile::Paper => 5000.0,
            },
        };
        let safety = SafetySetup {
            max_missed_cycles: within_u32("safety.max_missed_cycles", config.safety.max_missed_cycles, 1, 10_000)?,
            safe_state: config.safety.safe_state,
        };
        let flush_interval_ms = within_u32("logger.flush_interval_ms", config.logger.flush_interval_ms, 1, 10_000)?;
        let viewer_window_s = within("viewer.window_s", config.viewer.window_s, 0.0, 3600.0)?;
        let mut controller = controller;
        if config.controller.force_prediction {
            controller.options.force_prediction = Some(crate::prediction::PredictionSpec {
                dead_time_cycles: sensors.valve_dead_time_cycles as usize,
                valve_time_constant_s: sensors.valve_time_constant_s,
                period_s: period.s,
            });
        }
        let realtime = crate::realtime::RealtimeSetup::new(&config.realtime)?;
        let mut params =
            Params { rig, friction, truth, sensors, plant, period, estimator, tau_z_per_s, observer, controller, safety, flush_interval_ms, viewer_window_s, daq, realtime };
        crate::design::resolve_auto(&mut params, config.observer.tau_z_per_s);
        Ok(params)
    }
}

/// Validates a `[rig]` (the model's, or the plant's from `[truth]`); errors name `{section}.KEY`.
fn validate_rig(section: &str, r: &RigConfig) -> Result<Rig, ParamError> {
    let key = |k: &str| format!("{section}.{k}");
    let atmosphere_pa = positive(&key("atmosphere_pa"), r.atmosphere_pa)?;
    let supply_pressure_pa = positive(&key("supply_pressure_pa"), r.supply_pressure_pa)?;
    if supply_pressure_pa <= atmosphere_pa {
        return Err(ParamError::new(&key("supply_pressure_pa"), supply_pressure_pa, format!("must be > {section}.atmosphere_pa ({atmosphere_pa})")));
    }
    let area1_m2 = positive(&key("area1_m2"), r.area1_m2)?;
    let area2_m2 = positive(&key("area2_m2"), r.area2_m2)?;
    let gas = Gas::new(
        within(&key("heat_ratio"), r.heat_ratio, 1.0 + 1e-6, 2.0)?,
        positive(&key("gas_constant_j_per_kg_k"), r.gas_constant_j_per_kg_k)?,
        positive(&key("temperature_k"), r.temperature_k)?,
    );
    Ok(Rig {
        mass_kg: positive(&key("mass_kg"), r.mass_kg)?,
        area1_m2,
        area2_m2,
        stroke_m: positive(&key("stroke_m"), r.stroke_m)?,
        dead_volume1_m3: positive(&key("dead_volume1_m3"), r.dead_volume1_m3)?,
        dead_volume2_m3: positive(&key("dead_volume2_m3"), r.dead_volume2_m3)?,
        valve_charge_gain_m2_per_v: positive(&key("valve_charge_gain_m2_per_v"), r.valve_charge_gain_m2_per_v)?,
        valve_vent_gain_m2_per_v: positive(&key("valve_vent_gain_m2_per_v"), r.valve_vent_gain_m2_per_v)?,
        supply_pressure_pa,
        atmosphere_pa,
        rod_atmosphere_force_n: if r.rod_atmosphere_force { -atmosphere_pa * (area1_m2 - area2_m2) } else { 0.0 },
        gas,
    })
}

/// Validates a `[friction]` (the model's, or the plant's from `[truth]`); errors name `{section}.KEY`.
fn validate_friction(section: &str, f: &FrictionConfig) -> Result<LugreModel, ParamError> {
    Ok(LugreModel::new(
        positive(&format!("{section}.sigma0_n_per_m"), f.sigma0_n_per_m)?,
        non_negative(&format!("{section}.sigma1_n_s_per_m"), f.sigma1_n_s_per_m)?,
        lugre_set(&format!("{section}.extend"), &f.extend)?,
        lugre_set(&format!("{section}.retract"), &f.retract)?,
    ))
}

/// Validates one direction of a `[friction]`; errors name `{section}.KEY`.
fn lugre_set(section: &str, s: &LugreSetConfig) -> Result<LugreSet, ParamError> {
    let key = |k: &str| format!("{section}.{k}");
    let coulomb = positive(&key("coulomb_force_n"), s.coulomb_force_n)?;
    let stat = finite(&key("static_force_n"), s.static_force_n)?;
    if stat < coulomb {
        return Err(ParamError::new(&key("static_force_n"), stat, format!("must be >= {section}.coulomb_force_n ({coulomb})")));
    }
    Ok(LugreSet {
        static_force_n: stat,
        coulomb_force_n: coulomb,
        stribeck_velocity_m_s: positive(&key("stribeck_velocity_m_s"), s.stribeck_velocity_m_s)?,
        stribeck_exponent: within(&key("stribeck_exponent"), s.stribeck_exponent, 1e-3, 100.0)?,
        viscous_n_s_per_m: non_negative(&key("viscous_n_s_per_m"), s.viscous_n_s_per_m)?,
    })
}

/// The span an input converter covers, in the units the simulated sensor converts (see
/// [`SensorModel::position_adc_m`]). `daq` has been validated.
fn adc_span(config: &Config, role: ChannelRole, full_scale: f64, reference: f64) -> [f64; 2] {
    if config.daq.backend == DaqBackend::None {
        return [0.0, full_scale];
    }
    let c = match role {
        ChannelRole::Position => &config.daq.position,
        _ => &config.daq.p1,
    };
    let [a, b] = c.range_v.map(|v| c.offset + c.gain * v - reference);
    [a.min(b), a.max(b)]
}

fn sensors(config: &Config, period: Period, atmosphere_pa: f64) -> Result<SensorModel, ParamError> {
    let s = &config.sensors;
    let rig = s.profile == SensorProfile::Rig;
    let pick = |v: Option<f64>, paper: f64, rig_v: f64| v.unwrap_or(if rig { rig_v } else { paper });
    let bits = |key: &str, v: Option<u32>| -> Result<u32, ParamError> {
        let b = v.unwrap_or(if rig { 12 } else { 0 });
        if b > 24 {
            return Err(ParamError::new(key, b, "must be 0 (ideal) or 1 to 24"));
        }
        Ok(b)
    };
    let dead_time_s = within("sensors.valve_dead_time_s", pick(s.valve_dead_time_s, 0.0, 0.00116), 0.0, 1.0)?;
    Ok(SensorModel {
        profile: s.profile,
        velocity_measured: s.velocity_measured.unwrap_or(!rig),
        valve_time_constant_s: within("sensors.valve_time_constant_s", pick(s.valve_time_constant_s, 0.0, 0.003), 0.0, 10.0)?,
        valve_dead_time_cycles: (dead_time_s / period.s).round() as u32,
        adc_bits: bits("sensors.adc_bits", s.adc_bits)?,
        dac_bits: bits("sensors.dac_bits", s.dac_bits)?,
        position_adc_m: adc_span(config, ChannelRole::Position, positive("sensors.position_range_m", s.position_range_m)?, 0.0),
        pressure_adc_gauge_pa: adc_span(config, ChannelRole::P1, positive("sensors.pressure_range_gauge_pa", s.pressure_range_gauge_pa)?, atmosphere_pa),
        position_noise_m: non_negative("sensors.position_noise_m", pick(s.position_noise_m, 0.0, 2e-5))?,
        pressure_noise_pa: non_negative("sensors.pressure_noise_pa", pick(s.pressure_noise_pa, 0.0, 300.0))?,
        position_offset_m: finite("sensors.position_offset_m", pick(s.position_offset_m, 0.0, 0.0))?,
        pressure_offset_pa: finite("sensors.pressure_offset_pa", pick(s.pressure_offset_pa, 0.0, 0.0))?,
        seed: s.seed,
    })
}

fn plant(config: &Config, rig: &Rig) -> Result<PlantSetup, ParamError> {
    let p = &config.plant;
    let x = within("plant.initial_position_m", p.initial_position_m, 0.0, rig.stroke_m)?;
    Ok(PlantSetup {
        substeps: within_u32("plant.substeps", p.substeps, 1, 1000)?,
        initial: crate::plant::PlantState {
            x_m: x,
            v_m_s: finite("plant.initial_velocity_m_s", p.initial_velocity_m_s)?,
            p1_pa: positive("plant.initial_p1_pa", p.initial_p1_pa.unwrap_or(rig.atmosphere_pa))?,
            p2_pa: positive("plant.initial_p2_pa", p.initial_p2_pa.unwrap_or(rig.atmosphere_pa))?,
            w_m: finite("plant.initial_bristle_m", p.initial_bristle_m)?,
        },
    })
}

fn estimator(
    config: &Config,
    sensors: &SensorModel,
    period: Period,
    friction: &LugreModel,
    observer: &ObserverSetup,
) -> Result<EstimatorSetup, ParamError> {
    let e = &config.estimator;
    let nyquist_margin = 0.45 / period.s;
    let cutoff_hz = positive("estimator.cutoff_hz", e.cutoff_hz)?;
    if cutoff_hz >= nyquist_margin {
        return Err(ParamError::new("estimator.cutoff_hz", cutoff_hz, format!("must be < 0.45 / Ts = {nyquist_margin:.1} Hz")));
    }
    let kind = match e.kind {
        EstimatorChoice::Auto if sensors.velocity_measured => EstimatorKind::Measured,
        EstimatorChoice::Auto if config.controller.profile == GainProfile::Auto => EstimatorKind::Kalman,
        EstimatorChoice::Auto | EstimatorChoice::Differentiator => EstimatorKind::Differentiator,
        EstimatorChoice::Measured if sensors.velocity_measured => EstimatorKind::Measured,
        EstimatorChoice::Kalman => EstimatorKind::Kalman,
        EstimatorChoice::Measured => {
            return Err(ParamError::new(
                "estimator.kind",
                "\"measured\"",
                "needs a velocity measurement, and sensors.velocity_measured is false (the rig profile has none): use \"differentiator\"",
            ))
        }
    };
    let [adc_min_m, adc_max_m] = sensors.position_adc_m;
    let adc_step_m = if sensors.adc_bits == 0 { 0.0 } else { (adc_max_m - adc_min_m) / ((1u64 << sensors.adc_bits) - 1) as f64 };
    let sensor_noise_m = (sensors.position_noise_m.powi(2) + adc_step_m.powi(2) / 12.0).sqrt().max(1e-6);
    let with_friction = e.kalman_friction_model.unwrap_or(config.controller.profile == GainProfile::Auto);
    let kalman_friction = with_friction.then_some(KalmanFriction { model: *friction, bound_n: observer.friction_bound_n });
    // With the friction model d is only the model error and the force is known to the pressure
    // noise; without, d is all the friction and must move as fast as it does at a reversal.
    let (accel_default, disturbance_default) = if with_friction { (0.03, 3.0) } else { (1.0, 300.0) };
    let kalman = crate::kalman::KalmanTuning {
        position_noise_m: match e.kalman_position_noise_m {
            Some(v) => positive("estimator.kalman_position_noise_m", v)?,
            None => sensor_noise_m,
        },
        accel_noise_m_s2: positive("estimator.kalman_accel_noise_m_s2", e.kalman_accel_noise_m_s2.unwrap_or(accel_default))?,
        disturbance_rate_n_per_s: positive(
            "estimator.kalman_disturbance_rate_n_per_s",
            e.kalman_disturbance_rate_n_per_s.unwrap_or(disturbance_default),
        )?,
    };
    Ok(EstimatorSetup { kind, cutoff_hz, kalman, kalman_friction })
}

fn controller(c: &ControllerConfig, observer: &ObserverConfig, rig: &Rig) -> Result<ControllerSetup, ParamError> {
    let mass_min_kg = positive("controller.mass_min_kg", c.mass_min_kg.unwrap_or(rig.mass_kg))?;
    let mass_max_kg = positive("controller.mass_max_kg", c.mass_max_kg.unwrap_or(rig.mass_kg))?;
    if mass_max_kg < mass_min_kg {
        return Err(ParamError::new("controller.mass_max_kg", mass_max_kg, format!("must be >= controller.mass_min_kg ({mass_min_kg})")));
    }
    let opt = |key: &str, v: Option<f64>| v.map(|v| positive(key, v)).transpose();
    let state_input_gain = match c.input_gain {
        Some(choice) => choice == crate::config::InputGainChoice::State,
        None => c.profile == GainProfile::Auto,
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
        options: crate::control::ControlOptions {
            state_input_gain,
            friction_feedforward: c.friction_feedforward.unwrap_or(c.profile == GainProfile::Auto),
            disturbance_compensation: c
                .disturbance_compensation
                .unwrap_or(c.profile == GainProfile::Auto && c.kind == crate::config::ControllerKind::Lugre),
            // Filled in by Params::new, which knows the sensors' delays.
            force_prediction: None,
        },
        auto_shape: crate::design::AutoShape {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn err_of(edit: impl FnOnce(&mut Config)) -> ParamError {
        let mut c = Config::default();
        edit(&mut c);
        Params::new(&c).expect_err("config should be rejected")
    }

    #[test]
    fn defaults_are_valid() {
        let p = Params::new(&Config::default()).expect("defaults valid");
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
        let tuned = Params::new(&c).expect("tuned valid");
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
        let p = Params::new(&c).expect("valid");
        assert!(!p.sensors.velocity_measured);
        assert_eq!(p.sensors.adc_bits, 12);
        assert_eq!(p.sensors.valve_dead_time_cycles, 1);
        // Without a velocity sensor: the Kalman filter for the auto profile, the paper's
        // differentiator for the others.
        assert_eq!(p.estimator.kind, EstimatorKind::Kalman);
        c.controller.profile = GainProfile::Tuned;
        assert_eq!(Params::new(&c).expect("valid").estimator.kind, EstimatorKind::Differentiator);
    }

    #[test]
    fn a_configured_board_sets_the_simulated_converters_span() {
        let mut c = Config::default();
        c.sensors.profile = SensorProfile::Rig;
        assert_eq!(Params::new(&c).expect("valid").sensors.position_adc_m, [0.0, 0.3]);
        // The default channel map: ±10 V inputs, position 0.03 m/V, pressure 1 bar/V + 1 bar.
        c.daq.backend = crate::daq::DaqBackend::Comedi;
        let p = Params::new(&c).expect("valid");
        assert_eq!(p.sensors.position_adc_m, [-0.3, 0.3]);
        let atm = p.truth.rig.atmosphere_pa;
        assert_eq!(p.sensors.pressure_adc_gauge_pa, [-9.0e5 - atm, 11.0e5 - atm]);
        // A negative calibration gain still gives [min, max].
        c.daq.position.gain = -0.03;
        assert_eq!(Params::new(&c).expect("valid").sensors.position_adc_m, [-0.3, 0.3]);
    }
}
