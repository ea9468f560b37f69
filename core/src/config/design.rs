//! The `[design]` section: what the `auto` gain design must hold besides the model.
//!
//! A section of its own rather than more `[controller]` keys: it describes the plant the user may
//! really have (a range around `[rig]`, `[friction]` and `[sensors]`), not the law, and the
//! contract (docs/design.md §7) names it `[design.uncertainty]`.

use serde::{Deserialize, Serialize};

/// `[design]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct DesignConfig {
    pub uncertainty: UncertaintyConfig,
}

/// `[design.uncertainty]`: the ranges of the plant the auto design keeps stable. Scales multiply
/// the model's value; the model itself must lie inside every range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintyConfig {
    /// Lowest supply pressure, Pa absolute (default 3e5, or the model's if lower).
    pub supply_pressure_min_pa: Option<f64>,
    /// Highest supply pressure, Pa absolute (default 8e5, or the model's if higher).
    pub supply_pressure_max_pa: Option<f64>,
    /// Moving mass, × rig.mass_kg.
    pub mass_scale_min: f64,
    pub mass_scale_max: f64,
    /// Friction (F_st and F_cl of both directions), × the model's.
    pub friction_scale_min: f64,
    pub friction_scale_max: f64,
    /// Valve time constant, × sensors.valve_time_constant_s.
    pub valve_lag_scale_min: f64,
    pub valve_lag_scale_max: f64,
    /// Periods of dead time beyond the model's (0: none). Default 1, or 0 when the model's
    /// valves are ideal (no lag, no dead time: the `paper` sensor profile), which no rig has.
    pub extra_dead_time_periods: Option<u32>,
}

impl Default for UncertaintyConfig {
    fn default() -> Self {
        UncertaintyConfig {
            supply_pressure_min_pa: None,
            supply_pressure_max_pa: None,
            mass_scale_min: 0.5,
            mass_scale_max: 10.0,
            friction_scale_min: 0.5,
            friction_scale_max: 2.0,
            valve_lag_scale_min: 0.5,
            valve_lag_scale_max: 2.0,
            extra_dead_time_periods: None,
        }
    }
}

impl UncertaintyConfig {
    /// A box that is the model alone (supply `supply_pa`): the design for the model only.
    pub fn model_only(supply_pa: f64) -> UncertaintyConfig {
        UncertaintyConfig {
            supply_pressure_min_pa: Some(supply_pa),
            supply_pressure_max_pa: Some(supply_pa),
            mass_scale_min: 1.0,
            mass_scale_max: 1.0,
            friction_scale_min: 1.0,
            friction_scale_max: 1.0,
            valve_lag_scale_min: 1.0,
            valve_lag_scale_max: 1.0,
            extra_dead_time_periods: Some(0),
        }
    }
}

/// The default supply range, Pa absolute: a shop line of 3 to 8 bar.
pub const DEFAULT_SUPPLY_RANGE_PA: [f64; 2] = [3.0e5, 8.0e5];
