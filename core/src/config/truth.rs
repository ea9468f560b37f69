//! The `[truth]` section: the simulated plant's own rig, friction and sensors.
//!
//! Every key mirrors one of `[rig]` and `[friction]` (with `[friction.extend]` and
//! `[friction.retract]`) or a realism key of `[sensors]`, and is optional: an absent key is the
//! model's value. Only the simulated
//! plant ([`crate::simulation::plant::Plant`]) uses the result; the estimator, the observer, the controller and
//! the gain design keep the model, as they would on a real rig whose parameters are not known
//! exactly.

use serde::{Deserialize, Serialize};

use super::{FrictionConfig, LugreSetConfig, RigConfig, SensorConfig};

/// `[truth]`: overrides of `[rig]`, `[friction]` and `[sensors]` for the simulated plant only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TruthConfig {
    #[serde(skip_serializing_if = "TruthRigConfig::is_empty")]
    pub rig: TruthRigConfig,
    #[serde(skip_serializing_if = "TruthFrictionConfig::is_empty")]
    pub friction: TruthFrictionConfig,
    #[serde(skip_serializing_if = "TruthSensorConfig::is_empty")]
    pub sensors: TruthSensorConfig,
    /// `[[truth.drift]]`: values that change during the run ([`super::drift`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub drift: Vec<super::drift::DriftConfig>,
}

/// `[truth.sensors]`: the realism keys of `[sensors]` (valves and converters), so a plant's valve
/// lag, dead time, noise or offset may differ from what the controller was designed for. Not here:
/// `profile` (it only chooses the defaults), `velocity_measured` (the estimator's choice follows
/// it, so plant and controller must agree), `supply_measured` (a channel the plant's sensors and
/// the controller share), the converters' spans (the board's, known to both)
/// and `seed` (one noise seed per run, `sensors.seed`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TruthSensorConfig {
    pub valve_time_constant_s: Option<f64>,
    pub valve_dead_time_s: Option<f64>,
    pub adc_bits: Option<u32>,
    pub dac_bits: Option<u32>,
    pub position_noise_m: Option<f64>,
    pub pressure_noise_pa: Option<f64>,
    pub position_offset_m: Option<f64>,
    pub pressure_offset_pa: Option<f64>,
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

    /// The plant's `[sensors]`: the model's with the truth's keys on top (an unset key of both
    /// takes the sensor profile's default, as for the model).
    pub fn sensors(&self, model: &SensorConfig) -> SensorConfig {
        let t = &self.sensors;
        SensorConfig {
            valve_time_constant_s: t.valve_time_constant_s.or(model.valve_time_constant_s),
            valve_dead_time_s: t.valve_dead_time_s.or(model.valve_dead_time_s),
            adc_bits: t.adc_bits.or(model.adc_bits),
            dac_bits: t.dac_bits.or(model.dac_bits),
            position_noise_m: t.position_noise_m.or(model.position_noise_m),
            pressure_noise_pa: t.pressure_noise_pa.or(model.pressure_noise_pa),
            position_offset_m: t.position_offset_m.or(model.position_offset_m),
            pressure_offset_pa: t.pressure_offset_pa.or(model.pressure_offset_pa),
            ..model.clone()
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

impl TruthSensorConfig {
    pub fn is_empty(&self) -> bool {
        *self == TruthSensorConfig::default()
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
    use crate::simulation::closed_loop::simulate;
    use crate::config::params::PlantModel;
    use crate::config::{default_config_toml, Config};
    use crate::config::params::Params;
    use crate::trajectory::Trajectory;

    fn params(toml: &str) -> Result<Params, crate::config::params::ParamError> {
        Params::designed(&Config::from_toml_str(toml).expect("parses"))
    }

    #[test]
    fn without_truth_the_plant_is_the_model() {
        let p = params("").expect("valid");
        assert_eq!(p.truth.rig, p.rig);
        assert_eq!(p.truth.friction, p.friction);
        let p = params("[truth]\n[truth.rig]\n[truth.friction.extend]\n").expect("valid");
        assert_eq!(p.truth, PlantModel { rig: p.rig.clone(), friction: p.friction, sensors: p.sensors.clone(), drift: vec![] });
        let p = params("[sensors]\nprofile = \"rig\"\n[truth.sensors]\n").expect("valid");
        assert_eq!(p.truth.sensors, p.sensors, "an empty [truth.sensors] is the model's, profile defaults included");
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
            ("[truth.sensors]\nvalve_time_constant_s = -0.1\n", "truth.sensors.valve_time_constant_s", "must be within"),
            ("[truth.sensors]\nadc_bits = 30\n", "truth.sensors.adc_bits", "must be 0 (ideal) or 1 to 24"),
            ("[truth.sensors]\npressure_noise_pa = -1\n", "truth.sensors.pressure_noise_pa", "must be >= 0"),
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
            ("[truth.sensorz]\n", "sensorz"),
            ("[truth.sensors]\nvalve_lag_s = 0.1\n", "valve_lag_s"),
            ("[truth.sensors]\nvelocity_measured = false\n", "velocity_measured"),
            ("[truth.sensors]\nseed = 2\n", "seed"),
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
        for line in default_config_toml().lines() {
            let line = line.trim_start_matches('#').trim();
            let header = line.strip_prefix("[[").and_then(|l| l.split_once("]]")).or_else(|| line.strip_prefix('[').and_then(|l| l.split_once(']')));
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
        // [truth.sensors] has a subset of [sensors]'s keys: every one of them documented, no other.
        let all = super::TruthSensorConfig {
            valve_time_constant_s: Some(0.0),
            valve_dead_time_s: Some(0.0),
            adc_bits: Some(0),
            dac_bits: Some(0),
            position_noise_m: Some(0.0),
            pressure_noise_pa: Some(0.0),
            position_offset_m: Some(0.0),
            pressure_offset_pa: Some(0.0),
        };
        let fields: Vec<String> = toml::Value::try_from(&all).expect("serialises").as_table().expect("a table").keys().cloned().collect();
        let mut documented_sensors = documented("truth.sensors");
        documented_sensors.sort();
        let mut fields_sorted = fields.clone();
        fields_sorted.sort();
        assert_eq!(documented_sensors, fields_sorted, "[truth.sensors] keys documented vs defined");
        assert!(fields.iter().all(|k| documented("sensors").contains(k)), "every [truth.sensors] key is a [sensors] key");
        let drift = toml::Value::try_from(crate::config::drift::DriftConfig { key: crate::config::drift::DriftKey::MassKg, to: 1.0, start_s: 0.0, over_s: 1.0 }).expect("serialises");
        let mut drift_keys: Vec<String> = drift.as_table().expect("a table").keys().cloned().collect();
        drift_keys.sort();
        let mut documented_drift = documented("truth.drift");
        documented_drift.sort();
        assert_eq!(documented_drift, drift_keys, "[[truth.drift]] keys documented vs defined");
        // And uncommenting them all gives a config that parses and is valid.
        let uncommented: String = default_config_toml()
            .split_once("# [truth]")
            .map(|(_, tail)| format!("[truth]{tail}"))
            .expect("a [truth] section")
            .lines()
            .map(|l| l.strip_prefix("# ").unwrap_or(l))
            .collect::<Vec<_>>()
            .join("\n");
        let c = Config::from_toml_str(&uncommented).unwrap_or_else(|e| panic!("{e}\n{uncommented}"));
        assert!(!c.truth.is_empty());
        Params::designed(&c).expect("the documented truth values are valid");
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
        // The estimate of the first cycle is the same (same sensors, same initial state; the
        // unmeasured supply is NaN in both, so compared as printed).
        assert_eq!(format!("{:?}", heavy.records[0].estimate), format!("{:?}", model.records[0].estimate));
    }

    /// A slower valve in the plant: the design and the estimator keep the model's lag, the plant
    /// lags more; a dead time or noise of its own likewise.
    #[test]
    fn truth_sensors_reach_the_plant_and_not_the_controller() {
        let rig = "[sensors]\nprofile = \"rig\"\n";
        let model = params(rig).expect("valid");
        let slow = params(&format!("{rig}[truth.sensors]\nvalve_time_constant_s = 0.006\nvalve_dead_time_s = 0.00232\nposition_noise_m = 1e-4\n")).expect("valid");
        assert_eq!((slow.truth.sensors.valve_time_constant_s, slow.sensors.valve_time_constant_s), (0.006, 0.003));
        assert_eq!((slow.truth.sensors.valve_dead_time_cycles, slow.sensors.valve_dead_time_cycles), (2, 1));
        assert_eq!((slow.truth.sensors.position_noise_m, slow.sensors.position_noise_m), (1e-4, 2e-5));
        assert_eq!(slow.truth.sensors.adc_bits, 12, "unset keys are the model's (its profile's)");
        assert_eq!(slow.sensors, model.sensors, "the controller's sensors are the model's");
        assert_eq!(slow.controller, model.controller, "the design is the model's");
        assert_eq!(slow.estimator, model.estimator);
        assert_eq!(slow.tau_z_per_s, model.tau_z_per_s);
        let trajectory = Trajectory::parse("step:0.1").expect("valid");
        let a = simulate(&model, &trajectory, Some(0.5)).expect("runs");
        let b = simulate(&slow, &trajectory, Some(0.5)).expect("runs");
        assert_eq!(a.gains, b.gains);
        // The first command is the same (same reading at rest), but the slower, later valve
        // moves the piston differently.
        let max_diff = a.records.iter().zip(&b.records).map(|(a, b)| (a.truth.state.x_m - b.truth.state.x_m).abs()).fold(0.0, f64::max);
        assert!(max_diff > 1e-4, "a slower valve moves the piston differently: {max_diff}");
    }
}
