//! The one TOML file: a section per concern, every key with its unit in its name.
//!
//! These structs are what a user writes. They are checked once, by [`crate::params::Params::new`],
//! which turns them into the validated parameters the step functions use, so a step cannot fail.
//! Keys that are `Option`s default to a value chosen by a profile (`controller.profile`,
//! `sensors.profile`); setting them explicitly overrides the profile.
//!
//! The sections live with their neighbours: the physical rig and plant (`plant`), the sensors
//! (`sensors`), estimation and control (`controller`), the processes' own sections
//! (`services`), the simulated plant's own `[truth]` (`truth`) and the profiles' defaults
//! (`profiles`); the paths stay `pneuservo_core::config::*`.

mod controller;
mod design;
mod plant;
mod profiles;
mod sensors;
mod services;
mod truth;

use serde::{Deserialize, Serialize};

pub use self::controller::{
    ControllerConfig, ControllerKind, EstimatorChoice, EstimatorConfig, GainDesign, GainProfile, InputGainChoice, ObserverConfig,
};
pub use self::design::{DesignConfig, UncertaintyConfig, DEFAULT_SUPPLY_RANGE_PA};
pub use self::profiles::{doc_number, rows as profile_rows, GainDefaults, ProfileRow, SensorDefaults};
pub use self::plant::{FrictionConfig, DEFAULT_SUBSTEPS, LugreSetConfig, PlantConfig, RigConfig, TimingConfig};
pub use self::sensors::{SensorConfig, SensorProfile};
pub use self::services::{LoggerConfig, SafeState, SafetyConfig, ViewerConfig};
pub use self::truth::{TruthConfig, TruthFrictionConfig, TruthLugreSetConfig, TruthRigConfig, TruthSensorConfig};

/// The complete default configuration, commented, as `pneuservo config default` prints it.
/// A unit test checks that it parses to exactly [`Config::default`].
pub const DEFAULT_CONFIG_TOML: &str = include_str!("../default_config.toml");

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
    pub daq: crate::daq::DaqConfig,
    /// Real-time treatment of the clock master.
    pub realtime: crate::realtime::RealtimeConfig,
    /// The simulated plant's own `[rig]`, `[friction]` and `[sensors]` keys (absent: the model's).
    #[serde(skip_serializing_if = "TruthConfig::is_empty")]
    pub truth: TruthConfig,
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
