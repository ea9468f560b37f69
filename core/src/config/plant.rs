//! The physical system: rig, friction, the simulated plant's integration and initial state, and
//! the control period.

use serde::{Deserialize, Serialize};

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

/// One direction's static LuGre parameters. A file may name only some of them: it is layered
/// over the defaults of its own direction (`Config::layered`).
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

/// Default RK4 substeps per control period: the largest step whose steady-state metrics stay
/// within 1 % of a 16x finer one (see `core/tests/substep_convergence.rs`).
pub const DEFAULT_SUBSTEPS: u32 = 4;

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            substeps: DEFAULT_SUBSTEPS,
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
