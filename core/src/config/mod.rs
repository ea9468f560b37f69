//! The one TOML file: a section per concern, every key with its unit in its name.
//!
//! These structs are what a user writes. They are checked once, by [`crate::config::params::Params::new`],
//! which turns them into the validated parameters the step functions use, so a step cannot fail.
//! Keys that are `Option`s default to a value chosen by a profile (`controller.profile`,
//! `sensors.profile`); setting them explicitly overrides the profile.
//!
//! The sections live with their neighbours: the physical rig and plant (`plant`), the sensors
//! (`sensors`), estimation and control (`controller`), the processes' own sections
//! (`services`), the simulated plant's own `[truth]` (`truth`) and the profiles' defaults
//! (`profiles`); the paths stay `pneuservo_core::config::*`.

pub mod daq;
pub mod drift;
pub mod overrides;
pub mod params;
pub mod realtime;
pub mod live;
pub mod resolve;
pub mod validate;

mod controller;
mod design;
mod documented;
mod plant;
mod profiles;
mod sensors;
mod services;
mod truth;

use serde::{Deserialize, Serialize};

pub use self::controller::{
    ControllerConfig, ControllerKind, EstimatorChoice, EstimatorConfig, GainDesign, GainProfile, InputGainChoice, ObserverConfig, ObserverVelocityChoice,
};
pub use self::design::{DesignConfig, UncertaintyConfig, DEFAULT_SUPPLY_RANGE_PA};
pub use self::profiles::{doc_number, rows as profile_rows, GainDefaults, ProfileRow, SensorDefaults};
pub use self::plant::{FrictionConfig, DEFAULT_SUBSTEPS, LugreSetConfig, PlantConfig, RigConfig, TimingConfig};
pub use self::sensors::{SensorConfig, SensorProfile};
pub use self::services::{LoggerConfig, SafeState, SafetyConfig, ViewerConfig};
pub use self::truth::{TruthConfig, TruthFrictionConfig, TruthLugreSetConfig, TruthRigConfig, TruthSensorConfig};

pub use self::documented::default_config_toml;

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
    /// What the auto design must hold besides the model (`[design.uncertainty]`).
    pub design: DesignConfig,
    pub safety: SafetyConfig,
    pub logger: LoggerConfig,
    /// The Rerun viewer bridge.
    pub viewer: ViewerConfig,
    /// The DAQ bridge's board and channel map.
    pub daq: crate::config::daq::DaqConfig,
    /// Real-time treatment of the clock master.
    pub realtime: crate::config::realtime::RealtimeConfig,
    /// The simulated plant's own `[rig]`, `[friction]` and `[sensors]` keys (absent: the model's).
    #[serde(skip_serializing_if = "TruthConfig::is_empty")]
    pub truth: TruthConfig,
}

impl Config {
    /// Parses a TOML document over the defaults; unknown keys are an error naming the key.
    pub fn from_toml_str(text: &str) -> Result<Config, toml::de::Error> {
        Config::default().layered(text)
    }

    /// This config with the keys of a TOML document on top: a key the document does not name
    /// keeps its value here, so a file may hold a part of a section (`[friction.extend]` with
    /// only `static_force_n`, an identified `[friction]`, a tuned fragment) and several files
    /// can be layered, later ones winning. Unknown keys and wrong types are errors naming the
    /// key and its place in the document.
    pub fn layered(&self, text: &str) -> Result<Config, toml::de::Error> {
        // Read on its own first, so an unknown key or a wrong type is reported with its place in
        // this document; a missing key is not an error here, the layers below have it.
        match toml::from_str::<Config>(text) {
            Err(e) if !e.message().starts_with("missing field") => return Err(e),
            _ => {}
        }
        let layer: toml::Table = toml::from_str(text)?;
        let below = toml::Value::try_from(self).map_err(|e| <toml::de::Error as serde::de::Error>::custom(e.to_string()))?;
        let mut merged = match below {
            toml::Value::Table(table) => table,
            _ => toml::Table::new(),
        };
        merge(&mut merged, layer);
        toml::Value::Table(merged).try_into()
    }

    /// The configuration as TOML (every key, no comments).
    pub fn to_toml_string(&self) -> String {
        // Serialising plain structs of numbers, strings and bools cannot fail.
        toml::to_string(self).unwrap_or_default()
    }
}

/// `layer`'s keys into `base`, tables key by key (arrays and values are replaced whole).
fn merge(base: &mut toml::Table, layer: toml::Table) {
    for (key, value) in layer {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(below)), toml::Value::Table(above)) => merge(below, above),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_part_of_a_section_keeps_the_rest() {
        let c = Config::from_toml_str("[friction.retract]\nstatic_force_n = 20.0\n").expect("partial section");
        let d = Config::default();
        assert_eq!(c.friction.retract.static_force_n, 20.0);
        assert_eq!((c.friction.retract.coulomb_force_n, &c.friction.extend), (d.friction.retract.coulomb_force_n, &d.friction.extend));
    }

    #[test]
    fn layers_later_win_and_errors_point_into_their_document() {
        let base = Config::from_toml_str("[rig]\nmass_kg = 0.6\nstroke_m = 0.4\n").expect("first");
        let c = base.layered("[rig]\nmass_kg = 0.7\n[daq.position]\nrange_v = [0.0, 10.0]\n").expect("second");
        assert_eq!((c.rig.mass_kg, c.rig.stroke_m, c.daq.position.range_v), (0.7, 0.4, [0.0, 10.0]));
        let e = base.layered("[rig]\nmass_kgg = 1.0\n").expect_err("unknown key").to_string();
        assert!(e.contains("mass_kgg") && e.contains("line 2"), "{e}");
        let e = base.layered("[rig]\nmass_kg = \"heavy\"\n").expect_err("wrong type").to_string();
        assert!(e.contains("mass_kg") && e.contains("line 2"), "{e}");
    }

    #[test]
    fn unknown_keys_are_rejected_by_name() {
        let err = Config::from_toml_str("[rig]\nmass_kgg = 1.0\n").expect_err("unknown key").to_string();
        assert!(err.contains("mass_kgg"), "{err}");
        let err = Config::from_toml_str("[rigg]\n").expect_err("unknown section").to_string();
        assert!(err.contains("rigg"), "{err}");
    }
}
