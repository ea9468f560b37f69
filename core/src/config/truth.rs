//! The `[truth]` section: the simulated plant's own rig and friction.
//!
//! Every key mirrors one of `[rig]` and `[friction]` (with `[friction.extend]` and
//! `[friction.retract]`) and is optional: an absent key is the model's value. Only the simulated
//! plant ([`crate::plant::Plant`]) uses the result; the estimator, the observer, the controller and
//! the gain design keep the model, as they would on a real rig whose parameters are not known
//! exactly.

use serde::{Deserialize, Serialize};

use super::{FrictionConfig, LugreSetConfig, RigConfig};

/// `[truth]`: overrides of `[rig]` and `[friction]` for the simulated plant only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TruthConfig {
    #[serde(skip_serializing_if = "TruthRigConfig::is_empty")]
    pub rig: TruthRigConfig,
    #[serde(skip_serializing_if = "TruthFrictionConfig::is_empty")]
    pub friction: TruthFrictionConfig,
}

/// `[truth.rig]`: any key of `[rig]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TruthRigConfig {
    pub mass_kg: Option<f64>,
    pub area1_m2: Option<f64>,
    pub area2_m2: Option<f64>,
    pub stroke_m: Option<f64>,
    pub dead_volume1_m3: Option<f64>,
    pub dead_volume2_m3: Option<f64>,
    pub heat_ratio: Option<f64>,
    pub valve_charge_gain_m2_per_v: Option<f64>,
    pub valve_vent_gain_m2_per_v: Option<f64>,
    pub temperature_k: Option<f64>,
    pub gas_constant_j_per_kg_k: Option<f64>,
    pub supply_pressure_pa: Option<f64>,
    pub atmosphere_pa: Option<f64>,
    pub rod_atmosphere_force: Option<bool>,
}

/// `[truth.friction]`: any key of `[friction]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TruthFrictionConfig {
    pub sigma0_n_per_m: Option<f64>,
    pub sigma1_n_s_per_m: Option<f64>,
    #[serde(skip_serializing_if = "TruthLugreSetConfig::is_empty")]
    pub extend: TruthLugreSetConfig,
    #[serde(skip_serializing_if = "TruthLugreSetConfig::is_empty")]
    pub retract: TruthLugreSetConfig,
}

/// `[truth.friction.extend]` / `[truth.friction.retract]`: any key of the model's direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TruthLugreSetConfig {
    pub static_force_n: Option<f64>,
    pub coulomb_force_n: Option<f64>,
    pub stribeck_velocity_m_s: Option<f64>,
    pub stribeck_exponent: Option<f64>,
    pub viscous_n_s_per_m: Option<f64>,
}

impl TruthConfig {
    /// No key set: the plant is the model.
    pub fn is_empty(&self) -> bool {
        *self == TruthConfig::default()
    }

    /// The plant's `[rig]`: the model's with the truth's keys on top.
    pub fn rig(&self, model: &RigConfig) -> RigConfig {
        let t = &self.rig;
        RigConfig {
            mass_kg: t.mass_kg.unwrap_or(model.mass_kg),
            area1_m2: t.area1_m2.unwrap_or(model.area1_m2),
            area2_m2: t.area2_m2.unwrap_or(model.area2_m2),
            stroke_m: t.stroke_m.unwrap_or(model.stroke_m),
            dead_volume1_m3: t.dead_volume1_m3.unwrap_or(model.dead_volume1_m3),
            dead_volume2_m3: t.dead_volume2_m3.unwrap_or(model.dead_volume2_m3),
            heat_ratio: t.heat_ratio.unwrap_or(model.heat_ratio),
            valve_charge_gain_m2_per_v: t.valve_charge_gain_m2_per_v.unwrap_or(model.valve_charge_gain_m2_per_v),
            valve_vent_gain_m2_per_v: t.valve_vent_gain_m2_per_v.unwrap_or(model.valve_vent_gain_m2_per_v),
            temperature_k: t.temperature_k.unwrap_or(model.temperature_k),
            gas_constant_j_per_kg_k: t.gas_constant_j_per_kg_k.unwrap_or(model.gas_constant_j_per_kg_k),
            supply_pressure_pa: t.supply_pressure_pa.unwrap_or(model.supply_pressure_pa),
            atmosphere_pa: t.atmosphere_pa.unwrap_or(model.atmosphere_pa),
            rod_atmosphere_force: t.rod_atmosphere_force.unwrap_or(model.rod_atmosphere_force),
        }
    }

    /// The plant's `[friction]`: the model's with the truth's keys on top.
    pub fn friction(&self, model: &FrictionConfig) -> FrictionConfig {
        let t = &self.friction;
        FrictionConfig {
            sigma0_n_per_m: t.sigma0_n_per_m.unwrap_or(model.sigma0_n_per_m),
            sigma1_n_s_per_m: t.sigma1_n_s_per_m.unwrap_or(model.sigma1_n_s_per_m),
            extend: t.extend.resolve(&model.extend),
            retract: t.retract.resolve(&model.retract),
        }
    }
}

impl TruthRigConfig {
    pub fn is_empty(&self) -> bool {
        *self == TruthRigConfig::default()
    }
}

impl TruthFrictionConfig {
    pub fn is_empty(&self) -> bool {
        *self == TruthFrictionConfig::default()
    }
}

impl TruthLugreSetConfig {
    pub fn is_empty(&self) -> bool {
        *self == TruthLugreSetConfig::default()
    }

    fn resolve(&self, model: &LugreSetConfig) -> LugreSetConfig {
        LugreSetConfig {
            static_force_n: self.static_force_n.unwrap_or(model.static_force_n),
            coulomb_force_n: self.coulomb_force_n.unwrap_or(model.coulomb_force_n),
            stribeck_velocity_m_s: self.stribeck_velocity_m_s.unwrap_or(model.stribeck_velocity_m_s),
            stribeck_exponent: self.stribeck_exponent.unwrap_or(model.stribeck_exponent),
            viscous_n_s_per_m: self.viscous_n_s_per_m.unwrap_or(model.viscous_n_s_per_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::closed_loop::simulate;
    use crate::params::PlantModel;
    use crate::config::{Config, DEFAULT_CONFIG_TOML};
    use crate::params::Params;
    use crate::trajectory::Trajectory;

    fn params(toml: &str) -> Result<Params, crate::params::ParamError> {
        Params::new(&Config::from_toml_str(toml).expect("parses"))
    }

    #[test]
    fn without_truth_the_plant_is_the_model() {
        let p = params("").expect("valid");
        assert_eq!(p.truth.rig, p.rig);
        assert_eq!(p.truth.friction, p.friction);
        let p = params("[truth]\n[truth.rig]\n[truth.friction.extend]\n").expect("valid");
        assert_eq!(p.truth, PlantModel { rig: p.rig.clone(), friction: p.friction });
    }

    #[test]
    fn truth_keys_override_the_plant_only() {
        let p = params("[truth.rig]\nmass_kg = 1.0\n").expect("valid");
        assert_eq!(p.truth.rig.mass_kg, 1.0);
        assert_eq!(p.rig.mass_kg, 0.5);
        assert_eq!(p.truth.rig.stroke_m, p.rig.stroke_m, "other keys are the model's");
        assert_eq!(p.truth.friction, p.friction);

        let p = params("[truth.friction.extend]\nstatic_force_n = 39\n[truth.friction]\nsigma1_n_s_per_m = 0.3\n").expect("valid");
        assert_eq!(p.truth.friction.extend.static_force_n, 39.0);
        assert_eq!(p.friction.extend.static_force_n, 30.0);
        assert_eq!(p.truth.friction.extend.coulomb_force_n, p.friction.extend.coulomb_force_n);
        assert_eq!(p.truth.friction.retract, p.friction.retract);
        assert_eq!(p.truth.friction.sigma1_n_s_per_m, 0.3);
        assert_eq!(p.friction.sigma1_n_s_per_m, 0.1);
        assert_eq!(p.truth.rig, p.rig);
    }

    #[test]
    fn bad_truth_values_name_their_truth_key() {
        let cases = [
            ("[truth.rig]\nmass_kg = -1\n", "truth.rig.mass_kg", "invalid config: truth.rig.mass_kg = -1: must be > 0"),
            ("[truth.rig]\nheat_ratio = 3.0\n", "truth.rig.heat_ratio", "must be within"),
            ("[truth.rig]\natmosphere_pa = 6e5\n", "truth.rig.supply_pressure_pa", "must be > truth.rig.atmosphere_pa (600000)"),
            ("[truth.friction]\nsigma0_n_per_m = 0\n", "truth.friction.sigma0_n_per_m", "must be > 0"),
            ("[truth.friction.extend]\nstatic_force_n = 1\n", "truth.friction.extend.static_force_n", "must be >= truth.friction.extend.coulomb_force_n (5.6)"),
            ("[truth.friction.retract]\nviscous_n_s_per_m = -1\n", "truth.friction.retract.viscous_n_s_per_m", "must be >= 0"),
        ];
        for (toml, key, message) in cases {
            let e = params(toml).expect_err(toml);
            assert_eq!(e.key, key, "{toml}: {e}");
            assert!(e.to_string().contains(message), "{toml}: {e}");
        }
    }

    #[test]
    fn unknown_truth_keys_are_rejected_by_name() {
        for (toml, needle) in [
            ("[truth.rig]\nmass_kgg = 1.0\n", "mass_kgg"),
            ("[truth.friction.extend]\nstatic_force = 1.0\n", "static_force"),
            ("[truth.rigg]\n", "rigg"),
            ("[truth.sensors]\n", "sensors"),
        ] {
            let err = Config::from_toml_str(toml).expect_err(toml).to_string();
            assert!(err.contains(needle), "{toml}: {err}");
        }
    }

    #[test]
    fn an_empty_truth_is_left_out_of_the_resolved_toml() {
        assert!(!Config::default().to_toml_string().contains("truth"));
        let c = Config::from_toml_str("[truth.friction.retract]\nstatic_force_n = 20.0\n").expect("parses");
        let text = c.to_toml_string();
        assert!(text.contains("[truth.friction.retract]") && !text.contains("[truth.rig]"), "{text}");
        assert_eq!(Config::from_toml_str(&text).expect("round trip"), c);
    }

    /// Every key of `[truth.X]` appears, commented out, under `# [truth.X]` in the printed default.
    #[test]
    fn the_printed_default_documents_every_truth_key() {
        let mut sections: Vec<(String, Vec<String>)> = Vec::new();
        for line in DEFAULT_CONFIG_TOML.lines() {
            let line = line.trim_start_matches('#').trim();
            let header = line.strip_prefix('[').and_then(|l| l.split_once(']'));
            if let Some((header, _)) = header.filter(|(_, rest)| rest.trim().is_empty() || rest.trim_start().starts_with('#')) {
                sections.push((header.to_string(), Vec::new()));
            } else if let (Some((key, _)), Some((_, keys))) = (line.split_once(" = "), sections.last_mut()) {
                keys.push(key.trim().to_string());
            }
        }
        let documented = |section: &str| sections.iter().find(|(s, _)| s == section).map(|(_, k)| k.clone()).unwrap_or_default();
        // The full set of truth keys: the model's sections, each of which is documented too.
        let full = Config::default();
        let table = toml::Value::try_from(&full).expect("serialises");
        for section in ["rig", "friction", "friction.extend", "friction.retract"] {
            let mut t = &table;
            for part in section.split('.') {
                t = &t[part];
            }
            let truth_keys = documented(&format!("truth.{section}"));
            for (key, value) in t.as_table().expect("a table") {
                if value.is_table() {
                    continue;
                }
                assert!(truth_keys.contains(key), "truth.{section}.{key} is not documented in default_config.toml");
            }
            assert!(truth_keys.iter().all(|k| t.get(k).is_some()), "unknown keys documented under [truth.{section}]: {truth_keys:?}");
        }
        // And uncommenting them all gives a config that parses and is valid.
        let uncommented: String = DEFAULT_CONFIG_TOML
            .split_once("# [truth]")
            .map(|(_, tail)| format!("[truth]{tail}"))
            .expect("a [truth] section")
            .lines()
            .map(|l| l.strip_prefix("# ").unwrap_or(l))
            .collect::<Vec<_>>()
            .join("\n");
        let c = Config::from_toml_str(&uncommented).unwrap_or_else(|e| panic!("{e}\n{uncommented}"));
        assert!(!c.truth.is_empty());
        Params::new(&c).expect("the documented truth values are valid");
    }

    /// A heavier plant: the controller designs the same gains from the model, the plant moves differently.
    #[test]
    fn the_truth_reaches_the_plant_and_not_the_controller() {
        let trajectory = Trajectory::parse("step:0.1").expect("valid");
        let model = simulate(&params("").expect("valid"), &trajectory, Some(1.0)).expect("runs");
        let heavy = simulate(&params("[truth.rig]\nmass_kg = 1.0\n").expect("valid"), &trajectory, Some(1.0)).expect("runs");
        assert_eq!(heavy.gains, model.gains, "the gains come from the model");
        let max_diff = model
            .records
            .iter()
            .zip(&heavy.records)
            .map(|(a, b)| (a.truth.state.x_m - b.truth.state.x_m).abs())
            .fold(0.0, f64::max);
        assert!(max_diff > 1e-4, "a plant twice as heavy moves differently: {max_diff}");
        // The estimate of the first cycle is the same (same sensors, same initial state).
        assert_eq!(heavy.records[0].estimate, model.records[0].estimate);
    }
}
