//! The one TOML file: a section per concern, every key with its unit in its name.
//!
//! These structs are what a user writes. They are checked once, by [`crate::params::Params::new`],
//! which turns them into the validated parameters the step functions use, so a step cannot fail.
//! Keys that are `Option`s default to a value chosen by a profile (`controller.profile`,
//! `sensors.profile`); setting them explicitly overrides the profile.

use serde::{Deserialize, Serialize};

/// The complete default configuration, commented, as `pneuservo config default` prints it.
/// A unit test checks that it parses to exactly [`Config::default`].
pub const DEFAULT_CONFIG_TOML: &str = include_str!("default_config.toml");

/// The whole configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub rig: RigConfig,
    pub friction: FrictionConfig,
    pub sensors: SensorConfig,
    pub plant: PlantConfig,
    pub timing: TimingConfig,
    pub estimator: EstimatorConfig,
    pub observer: ObserverConfig,
    pub controller: ControllerConfig,
    pub safety: SafetyConfig,
    pub logger: LoggerConfig,
    /// The Rerun viewer bridge.
    pub viewer: ViewerConfig,
    /// The DAQ bridge's board and channel map.
    pub daq: crate::daq::DaqConfig,
    /// Real-time treatment of the clock master.
    pub realtime: crate::realtime::RealtimeConfig,
    /// The simulated plant's own `[rig]` and `[friction]` keys (absent: the model's).
    #[serde(skip_serializing_if = "crate::truth::TruthConfig::is_empty")]
    pub truth: crate::truth::TruthConfig,
}

impl Config {
    /// Parses a TOML document; unknown keys are an error naming the key.
    pub fn from_toml_str(text: &str) -> Result<Config, toml::de::Error> {
        toml::from_str(text)
    }

    /// The configuration as TOML (every key, no comments).
    pub fn to_toml_string(&self) -> String {
        // Serialising plain structs of numbers, strings and bools cannot fail.
        toml::to_string(self).unwrap_or_default()
    }
}

/// Cylinder, valves and gas: the paper's Table 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigConfig {
    /// Moving mass M, kg.
    pub mass_kg: f64,
    /// Piston area on the cap side A1, m².
    pub area1_m2: f64,
    /// Piston area on the rod side A2, m².
    pub area2_m2: f64,
    /// Stroke L, m.
    pub stroke_m: f64,
    /// Dead volume of chamber 1 at x = 0, V10, m³.
    pub dead_volume1_m3: f64,
    /// Dead volume of chamber 2 at x = L, V20, m³.
    pub dead_volume2_m3: f64,
    /// Ratio of specific heats k, dimensionless, > 1.
    pub heat_ratio: f64,
    /// Valve gain while charging H_V1, m²/V.
    pub valve_charge_gain_m2_per_v: f64,
    /// Valve gain while venting H_V2, m²/V.
    pub valve_vent_gain_m2_per_v: f64,
    /// Air temperature T, K.
    pub temperature_k: f64,
    /// Gas constant of air R, J/(kg K).
    pub gas_constant_j_per_kg_k: f64,
    /// Supply pressure p_s, Pa absolute.
    pub supply_pressure_pa: f64,
    /// Atmospheric pressure p_atm, Pa absolute.
    pub atmosphere_pa: f64,
    /// Include the atmosphere's force on the rod annulus, -p_atm (A1 - A2). The paper leaves it out.
    pub rod_atmosphere_force: bool,
}

impl Default for RigConfig {
    fn default() -> Self {
        RigConfig {
            mass_kg: 0.5,
            area1_m2: 4.9e-4,
            area2_m2: 4.12e-4,
            stroke_m: 0.3,
            dead_volume1_m3: 9.8e-7,
            dead_volume2_m3: 8.24e-7,
            heat_ratio: 1.3997,
            valve_charge_gain_m2_per_v: 5e-7,
            valve_vent_gain_m2_per_v: 6e-7,
            temperature_k: 295.0,
            gas_constant_j_per_kg_k: 287.0,
            supply_pressure_pa: 5.0e5,
            atmosphere_pa: 1.0e5,
            rod_atmosphere_force: false,
        }
    }
}

/// LuGre friction, shared by the plant (truth) and the observer (model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionConfig {
    /// Bristle stiffness σ0, N/m.
    pub sigma0_n_per_m: f64,
    /// Bristle damping σ1, N s/m.
    pub sigma1_n_s_per_m: f64,
    /// Parameters for v >= 0 (extending).
    pub extend: LugreSetConfig,
    /// Parameters for v < 0 (retracting).
    pub retract: LugreSetConfig,
}

impl Default for FrictionConfig {
    fn default() -> Self {
        FrictionConfig {
            sigma0_n_per_m: 8.0e3,
            sigma1_n_s_per_m: 0.1,
            extend: LugreSetConfig {
                static_force_n: 30.0,
                coulomb_force_n: 5.6,
                stribeck_velocity_m_s: 0.01,
                stribeck_exponent: 2.5,
                viscous_n_s_per_m: 25.0,
            },
            retract: LugreSetConfig {
                static_force_n: 25.0,
                coulomb_force_n: 5.8,
                stribeck_velocity_m_s: 0.015,
                stribeck_exponent: 1.2,
                viscous_n_s_per_m: 25.0,
            },
        }
    }
}

/// One direction's static LuGre parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LugreSetConfig {
    /// Static (break-away) force F_st, N.
    pub static_force_n: f64,
    /// Coulomb force F_cl, N.
    pub coulomb_force_n: f64,
    /// Stribeck velocity v_s, m/s.
    pub stribeck_velocity_m_s: f64,
    /// Stribeck exponent n, dimensionless.
    pub stribeck_exponent: f64,
    /// Viscous coefficient σ2, N s/m.
    pub viscous_n_s_per_m: f64,
}

/// Which realism the simulated sensors and valves have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorProfile {
    /// Ideal: exact position, pressures and velocity, ideal valves.
    Paper,
    /// Our stand-in for the experiment: no velocity sensor, 12-bit ADC/DAC, noise, valve lag and dead time.
    Rig,
}

/// Sensor and valve realism. Unset keys take the value of `profile`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    pub profile: SensorProfile,
    /// Whether a velocity is measured (the simulator reports the true one). paper: true, rig: false.
    pub velocity_measured: Option<bool>,
    /// Valve first-order lag time constant, s (0 = none). paper: 0, rig: 0.003.
    pub valve_time_constant_s: Option<f64>,
    /// Valve dead time, s, rounded to whole periods (0 = none). paper: 0, rig: 0.00116.
    pub valve_dead_time_s: Option<f64>,
    /// ADC resolution, bits (0 = ideal). paper: 0, rig: 12.
    pub adc_bits: Option<u32>,
    /// DAC resolution over 0-5 V, bits (0 = ideal). paper: 0, rig: 12.
    pub dac_bits: Option<u32>,
    /// Full scale of the simulated position ADC, m (range 0 to this). With a `[daq]` board
    /// configured, the position channel's range through its calibration instead.
    pub position_range_m: f64,
    /// Full scale of the simulated pressure ADCs, Pa gauge (range 0 to this). With a `[daq]`
    /// board configured, the pressure channel's range through its calibration instead.
    pub pressure_range_gauge_pa: f64,
    /// Standard deviation of the position noise, m. paper: 0, rig: 2e-5.
    pub position_noise_m: Option<f64>,
    /// Standard deviation of the pressure noise, Pa. paper: 0, rig: 300.
    pub pressure_noise_pa: Option<f64>,
    /// Constant position offset, m. paper: 0, rig: 0.
    pub position_offset_m: Option<f64>,
    /// Constant pressure offset on both sensors, Pa. paper: 0, rig: 0.
    pub pressure_offset_pa: Option<f64>,
    /// Seed of the noise generator (runs are reproducible).
    pub seed: u64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            profile: SensorProfile::Paper,
            velocity_measured: None,
            valve_time_constant_s: None,
            valve_dead_time_s: None,
            adc_bits: None,
            dac_bits: None,
            position_range_m: 0.3,
            pressure_range_gauge_pa: 1.0e6,
            position_noise_m: None,
            pressure_noise_pa: None,
            position_offset_m: None,
            pressure_offset_pa: None,
            seed: 1,
        }
    }
}

/// Integration and initial state of the simulated plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// RK4 substeps per control period (1 to 1000).
    pub substeps: u32,
    /// Initial position, m.
    pub initial_position_m: f64,
    /// Initial velocity, m/s.
    pub initial_velocity_m_s: f64,
    /// Initial chamber 1 pressure, Pa absolute (default: rig.atmosphere_pa).
    pub initial_p1_pa: Option<f64>,
    /// Initial chamber 2 pressure, Pa absolute (default: rig.atmosphere_pa).
    pub initial_p2_pa: Option<f64>,
    /// Initial bristle deflection w, m.
    pub initial_bristle_m: f64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            substeps: crate::params::DEFAULT_SUBSTEPS,
            initial_position_m: 0.0,
            initial_velocity_m_s: 0.0,
            initial_p1_pa: None,
            initial_p2_pa: None,
            initial_bristle_m: 0.0,
        }
    }
}

/// The control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingConfig {
    /// Control period Ts, µs (100 to 100000). The paper's rig: 1160.
    pub period_us: u32,
}

impl Default for TimingConfig {
    fn default() -> Self {
        TimingConfig { period_us: 1160 }
    }
}

/// Which state estimator runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EstimatorChoice {
    /// `measured` where a velocity is measured; otherwise `kalman` for the `auto` gain profile
    /// (it measured best on the rig stand-in) and `differentiator` (the paper's) for the others.
    Auto,
    Measured,
    Differentiator,
    /// Kalman filter on [x, v, d] driven by the measured force (ours; not in the paper).
    Kalman,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorConfig {
    pub kind: EstimatorChoice,
    /// Cut-off of the differentiator's 2nd-order Butterworth low-pass, Hz (below half the sample rate).
    pub cutoff_hz: f64,
    /// Kalman: position measurement noise (1σ), m (default: the sensor noise and ADC step combined, at least 1 µm).
    pub kalman_position_noise_m: Option<f64>,
    /// Kalman: unmodelled acceleration, m/s² per sqrt(Hz) (default 0.03 with the friction
    /// model, about twice what the rig stand-in's pressure noise puts on M v̇; 1.0 without).
    pub kalman_accel_noise_m_s2: Option<f64>,
    /// Kalman: rate of change of the disturbance force, N/s per sqrt(Hz) (default 3 with the
    /// friction model, where d is only the model error; 300 without, where d is all the friction).
    pub kalman_disturbance_rate_n_per_s: Option<f64>,
    /// Kalman: take the LuGre model's friction, on the filter's own velocity, as a known force,
    /// so d carries only the model error (default: true for controller.profile "auto").
    pub kalman_friction_model: Option<bool>,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            kind: EstimatorChoice::Auto,
            cutoff_hz: 30.0,
            kalman_position_noise_m: None,
            kalman_accel_noise_m_s2: None,
            kalman_disturbance_rate_n_per_s: None,
            kalman_friction_model: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverConfig {
    /// Observer gain τz, 1/s (Eq. 26). auto: designed, tuned: 50, paper: 5000.
    pub tau_z_per_s: Option<f64>,
    /// auto: κ in σ0 τz = κ (τ1/θ1)² τ2/θ2, the observer's integral action tied to the position loop.
    pub auto_integral_ratio: f64,
    /// Bound on |F̂|, N: F̂ is clamped and ŵ stops integrating beyond it (anti-windup).
    /// auto: 2 (max F_st + max σ2 · controller.alpha1_m_s); tuned/paper: none.
    pub friction_bound_n: Option<f64>,
}

impl Default for ObserverConfig {
    fn default() -> Self {
        ObserverConfig { tau_z_per_s: None, auto_integral_ratio: 0.05, friction_bound_n: None }
    }
}

/// Plain MSS or MSS with the LuGre friction compensator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    Mss,
    Lugre,
}

/// Gain profile: designed for the loop's delays, the paper's literal values, or our first tuning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GainProfile {
    /// Rates chosen from the loop's delays so that the linearised sampled loop is stable with
    /// margin over the whole stroke (`crate::design`); B(x, p, sign u) instead of B̂.
    Auto,
    /// τ3 from Eq. (36) as printed, τz = 5000.
    Paper,
    /// τ3/θ3 = 1000, τz = 50.
    Tuned,
}

/// What the MSS law divides by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputGainChoice {
    /// The constant B̂ = sqrt(B_min B_max) of the paper (Eq. 20).
    Constant,
    /// B(x, p1, p2, sign u) of Eq. (15) from the measured position and pressures.
    State,
}

/// How τ1, τ2, τ3 and B̂ are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GainDesign {
    /// From the paper's design rules (Eqs. 16-21, 31-32, 36); any of tau1/tau2/tau3/b_hat set overrides.
    Paper,
    /// tau1, tau2, tau3 and b_hat all given.
    Explicit,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    pub kind: ControllerKind,
    pub profile: GainProfile,
    pub gain_design: GainDesign,
    /// Boundary layer of s1, θ1, m.
    pub theta1_m: f64,
    /// Boundary layer of s2, θ2, m/s.
    pub theta2_m_s: f64,
    /// Boundary layer of s3, θ3, N.
    pub theta3_n: f64,
    /// γ1 of τ1 = θ2 + γ1, m/s.
    pub gamma1_m_s: f64,
    /// γ2 of τ2, N/kg.
    pub gamma2_n_per_kg: f64,
    /// γ3 of τ3, N/s.
    pub gamma3_n_per_s: f64,
    /// Bound on the piston velocity α1, m/s.
    pub alpha1_m_s: f64,
    /// Lower bound of the moving mass, kg (default: rig.mass_kg).
    pub mass_min_kg: Option<f64>,
    /// Upper bound of the moving mass, kg (default: rig.mass_kg).
    pub mass_max_kg: Option<f64>,
    /// τ1, m/s (default: designed).
    pub tau1_m_s: Option<f64>,
    /// τ2, N (default: designed).
    pub tau2_n: Option<f64>,
    /// τ3, N/s (default: designed; tuned profile: 1000 θ3).
    pub tau3_n_per_s: Option<f64>,
    /// Nominal input gain B̂, N/(s V) (default: sqrt(B_min B_max)).
    pub b_hat_n_per_s_v: Option<f64>,
    /// Saturation of u, V (u1 = 2.5 + u, u2 = 2.5 - u), in (0, 2.5].
    pub u_limit_v: f64,
    /// Divide by the constant B̂ or by B(x, p, sign u). auto: "state", tuned/paper: "constant".
    pub input_gain: Option<InputGainChoice>,
    /// Feed the friction estimate's part of ẋ3d forward. auto: true, tuned/paper: false.
    pub friction_feedforward: Option<bool>,
    /// Add the Kalman filter's d̂ (its friction model's error) to F̂. auto with the LuGre
    /// compensator: true; otherwise false.
    pub disturbance_compensation: Option<bool>,
    /// s3 compares x3d with the force predicted over the valves' dead time from the commands
    /// already sent (a Smith predictor) instead of the force measured now.
    pub force_prediction: bool,
    /// auto: (τ2/θ2) / (M τ1/θ1), the velocity loop's rate over the position loop's.
    pub auto_velocity_ratio: f64,
    /// auto: (τ3/θ3) / (τ1/θ1), the force loop's rate over the position loop's.
    pub auto_force_ratio: f64,
    /// auto: gain margin kept over the whole stroke (the loop stays stable with B × g and B / g),
    /// >= 1 (1: none; the default keeps a delay margin instead, see `auto_delay_margin_cycles`).
    pub auto_gain_margin: f64,
    /// auto: the loop stays stable with this many more periods of dead time than the model's.
    pub auto_delay_margin_cycles: u32,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            kind: ControllerKind::Lugre,
            profile: GainProfile::Auto,
            gain_design: GainDesign::Paper,
            theta1_m: 0.002,
            theta2_m_s: 0.1,
            theta3_n: 0.5,
            gamma1_m_s: 0.01,
            gamma2_n_per_kg: 1.0,
            gamma3_n_per_s: 1.0,
            alpha1_m_s: 1.0,
            mass_min_kg: None,
            mass_max_kg: None,
            tau1_m_s: None,
            tau2_n: None,
            tau3_n_per_s: None,
            b_hat_n_per_s_v: None,
            u_limit_v: 2.5,
            input_gain: None,
            friction_feedforward: None,
            disturbance_compensation: None,
            force_prediction: false,
            auto_velocity_ratio: 4.0,
            auto_force_ratio: 7.0,
            auto_gain_margin: 1.0,
            auto_delay_margin_cycles: 1,
        }
    }
}

/// What the valves do when the loop fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SafeState {
    /// Both valves at 2.5 V: all ports closed, the piston holds.
    Closed,
    /// Both valves at 0 V: both chambers vent to atmosphere.
    Venting,
}

/// The clock master's watchdog (plant simulator and DAQ bridge).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Consecutive cycles without a fresh command before the valves go to the safe state (1 to 10000).
    pub max_missed_cycles: u32,
    pub safe_state: SafeState,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig { max_missed_cycles: 10, safe_state: SafeState::Closed }
    }
}

/// The logger process.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoggerConfig {
    /// Flush the log file at least this often, ms (1 to 10000).
    pub flush_interval_ms: u32,
}

impl Default for LoggerConfig {
    fn default() -> Self {
        LoggerConfig { flush_interval_ms: 200 }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ViewerConfig {
    /// Live views show the last this many seconds of cycle time in every time-series view,
    /// scrolling like a scope, so the axes fit the recent signal rather than the start
    /// transient; s, 0 (the whole run) to 3600. Default 5.
    pub window_s: f64,
}

impl Default for ViewerConfig {
    fn default() -> Self {
        ViewerConfig { window_s: 5.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_printed_default_is_the_default() {
        let parsed = Config::from_toml_str(DEFAULT_CONFIG_TOML).expect("default config parses");
        assert_eq!(parsed, Config::default());
    }

    #[test]
    fn the_printed_default_names_every_key() {
        let full = Config::default().to_toml_string();
        let documented: Vec<&str> = DEFAULT_CONFIG_TOML.lines().collect();
        for line in full.lines() {
            let Some((key, _)) = line.split_once(" = ") else { continue };
            assert!(
                documented.iter().any(|d| d.trim_start_matches("# ").starts_with(&format!("{key} = "))),
                "key {key} is not documented in default_config.toml"
            );
        }
    }

    #[test]
    fn unknown_keys_are_rejected_by_name() {
        let err = Config::from_toml_str("[rig]\nmass_kgg = 1.0\n").expect_err("unknown key").to_string();
        assert!(err.contains("mass_kgg"), "{err}");
        let err = Config::from_toml_str("[rigg]\n").expect_err("unknown section").to_string();
        assert!(err.contains("rigg"), "{err}");
    }
}
