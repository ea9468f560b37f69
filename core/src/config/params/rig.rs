//! The rig and its friction (the model's, and the plant's from `[truth]`), and the initial plant
//! state.

use crate::config::validate::{finite, non_negative, positive, within, within_u32};
use super::ParamError;
use crate::config::{Config, FrictionConfig, LugreSetConfig, RigConfig};
use crate::model::friction::{LugreModel, LugreSet};
use crate::model::gas::Gas;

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

/// Initial plant state and integration.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSetup {
    pub substeps: u32,
    pub initial: crate::model::plant_state::PlantState,
}

/// Validates a `[rig]` (the model's, or the plant's from `[truth]`); errors name `{section}.KEY`.
pub(super) fn validate_rig(section: &str, r: &RigConfig) -> Result<Rig, ParamError> {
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
pub(super) fn validate_friction(section: &str, f: &FrictionConfig) -> Result<LugreModel, ParamError> {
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

pub(super) fn plant(config: &Config, rig: &Rig) -> Result<PlantSetup, ParamError> {
    let p = &config.plant;
    let x = within("plant.initial_position_m", p.initial_position_m, 0.0, rig.stroke_m)?;
    Ok(PlantSetup {
        substeps: within_u32("plant.substeps", p.substeps, 1, 1000)?,
        initial: crate::model::plant_state::PlantState {
            x_m: x,
            v_m_s: finite("plant.initial_velocity_m_s", p.initial_velocity_m_s)?,
            p1_pa: positive("plant.initial_p1_pa", p.initial_p1_pa.unwrap_or(rig.atmosphere_pa))?,
            p2_pa: positive("plant.initial_p2_pa", p.initial_p2_pa.unwrap_or(rig.atmosphere_pa))?,
            w_m: finite("plant.initial_bristle_m", p.initial_bristle_m)?,
        },
    })
}

/// The simulated plant's cylinder, friction and sensors, validated: `[rig]`, `[friction]` and
/// `[sensors]` with `[truth]` on top.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantModel {
    pub rig: Rig,
    pub friction: LugreModel,
    /// The plant's valves and converters (lag, dead time, noise, ...).
    pub sensors: crate::model::sensor::SensorModel,
    /// `[[truth.drift]]`: how the plant changes during the run.
    pub drift: Vec<crate::config::drift::Drift>,
}
