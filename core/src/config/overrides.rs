//! `--set KEY=VALUE`: any config key from the command line, checked exactly like the file.
//!
//! The config is turned into a TOML table, the dotted key is set in it (tables are created as
//! needed, so unset `Option` keys and `[truth]` keys work), and the table is read back as a
//! [`Config`]: unknown keys and wrong types are rejected by the same `serde` rules as in a file.
//! The values are then validated by [`crate::config::params::Params::new`] as usual.

use serde::Deserialize;
use thiserror::Error;

use crate::config::Config;

/// A `--set` argument that cannot be applied.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid --set {arg}: {reason}")]
pub struct OverrideError {
    /// The argument as given, e.g. `rig.mass_kg=abc`.
    pub arg: String,
    /// What is wrong and what is allowed.
    pub reason: String,
}

impl OverrideError {
    fn new(arg: &str, reason: impl Into<String>) -> OverrideError {
        OverrideError { arg: arg.to_string(), reason: reason.into() }
    }
}

/// Parses VALUE as a TOML value (`1.0`, `5`, `true`, `"rig"`, `[1, 2]`); anything that is not
/// one (a bare word such as `rig` or `mss`) is taken as a string.
pub fn parse_value(text: &str) -> toml::Value {
    let text = text.trim();
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut table) if table.len() == 1 => table.remove("v").unwrap_or_else(|| toml::Value::String(text.to_string())),
        _ => toml::Value::String(text.to_string()),
    }
}

/// Turns serde's wording into the config's: `expected f64` → `expected a number`.
fn plain_words(message: &str) -> String {
    let message = message.trim_end().trim_start_matches("TOML parse error: ").replace('\n', " ");
    [
        ("expected f64", "expected a number"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected a boolean", "expected true or false"),
        ("unknown field", "unknown key"),
    ]
    .iter()
    .fold(message, |m, (from, to)| m.replace(from, to))
}

impl Config {
    /// The config with `KEY=VALUE` overrides applied in order (later ones win). Each key is a
    /// dotted config key (`rig.mass_kg`, `truth.friction.extend.static_force_n`); errors name
    /// the argument and say what is allowed. The result is not validated yet: call
    /// [`crate::config::params::Params::new`].
    pub fn with_overrides(&self, overrides: &[String]) -> Result<Config, OverrideError> {
        let mut config = self.clone();
        for arg in overrides {
            config = config.with_override(arg)?;
        }
        Ok(config)
    }

    /// The config with one `KEY=VALUE` override applied.
    pub fn with_override(&self, arg: &str) -> Result<Config, OverrideError> {
        let Some((key, value)) = arg.split_once('=') else {
            return Err(OverrideError::new(arg, "expected KEY=VALUE, e.g. rig.mass_kg=1.0 (see `pneuservo config default` for the keys)"));
        };
        let key = key.trim();
        let path: Vec<&str> = key.split('.').map(str::trim).collect();
        if path.iter().any(|p| p.is_empty()) {
            return Err(OverrideError::new(arg, "expected KEY=VALUE with a dotted key such as rig.mass_kg"));
        }
        let mut root = toml::Value::try_from(self).map_err(|e| OverrideError::new(arg, format!("the config cannot be written as TOML: {e}")))?;
        let (leaf, sections) = path.split_last().ok_or_else(|| OverrideError::new(arg, "expected KEY=VALUE"))?;
        let mut table = root.as_table_mut().ok_or_else(|| OverrideError::new(arg, "the config is not a table"))?;
        for (depth, section) in sections.iter().enumerate() {
            let entry = table.entry(section.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = entry.as_table_mut().ok_or_else(|| {
                OverrideError::new(arg, format!("unknown key {key}: {} is a value, not a section", path[..=depth].join(".")))
            })?;
        }
        if table.get(*leaf).is_some_and(toml::Value::is_table) {
            return Err(OverrideError::new(arg, format!("{key} is a section: set one of its keys, e.g. {key}.KEY=VALUE")));
        }
        table.insert(leaf.to_string(), parse_value(value));
        Config::deserialize(root).map_err(|e| OverrideError::new(arg, plain_words(&e.to_string())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ControllerKind, SensorProfile};
    use crate::config::params::Params;

    fn set(args: &[&str]) -> Result<Config, OverrideError> {
        Config::default().with_overrides(&args.iter().map(|s| s.to_string()).collect::<Vec<_>>())
    }

    fn err(arg: &str) -> String {
        set(&[arg]).expect_err(arg).to_string()
    }

    #[test]
    fn values_are_toml_or_else_strings() {
        assert_eq!(parse_value("1.5"), toml::Value::Float(1.5));
        assert_eq!(parse_value("5"), toml::Value::Integer(5));
        assert_eq!(parse_value("true"), toml::Value::Boolean(true));
        assert_eq!(parse_value("\"rig\""), toml::Value::String("rig".into()));
        assert_eq!(parse_value("rig"), toml::Value::String("rig".into()));
        assert_eq!(parse_value("1 # x\nb = 2"), toml::Value::String("1 # x\nb = 2".into()));
    }

    #[test]
    fn a_plain_key() {
        let c = set(&["rig.mass_kg=1.0"]).expect("valid");
        assert_eq!(c.rig.mass_kg, 1.0);
        assert_eq!(c, Config { rig: crate::config::RigConfig { mass_kg: 1.0, ..Config::default().rig }, ..Config::default() });
        // An integer where a float is expected, as in a file; later overrides win.
        assert_eq!(set(&["rig.mass_kg=2", "rig.mass_kg = 3"]).expect("valid").rig.mass_kg, 3.0);
        assert_eq!(set(&["timing.period_us=1000"]).expect("valid").timing.period_us, 1000);
        assert!(set(&["rig.rod_atmosphere_force=true"]).expect("valid").rig.rod_atmosphere_force);
    }

    #[test]
    fn an_unset_option_key() {
        let c = set(&["sensors.valve_time_constant_s=0.005", "observer.tau_z_per_s=20"]).expect("valid");
        assert_eq!(c.sensors.valve_time_constant_s, Some(0.005));
        assert_eq!(c.observer.tau_z_per_s, Some(20.0));
        assert_eq!(Params::designed(&c).expect("valid").tau_z_per_s, 20.0);
        assert_eq!(set(&["sensors.adc_bits=10"]).expect("valid").sensors.adc_bits, Some(10));
    }

    #[test]
    fn a_nested_truth_key() {
        let c = set(&["truth.rig.mass_kg=1.0", "truth.friction.extend.static_force_n=39"]).expect("valid");
        assert_eq!(c.truth.rig.mass_kg, Some(1.0));
        assert_eq!(c.truth.friction.extend.static_force_n, Some(39.0));
        let p = Params::designed(&c).expect("valid");
        assert_eq!((p.truth.rig.mass_kg, p.rig.mass_kg), (1.0, 0.5));
        assert_eq!((p.truth.friction.extend.static_force_n, p.friction.extend.static_force_n), (39.0, 30.0));
    }

    #[test]
    fn an_enum_value_bare_or_quoted() {
        let c = set(&["controller.kind=mss", "sensors.profile=\"rig\""]).expect("valid");
        assert_eq!(c.controller.kind, ControllerKind::Mss);
        assert_eq!(c.sensors.profile, SensorProfile::Rig);
        let e = err("controller.kind=pid");
        assert!(e.starts_with("invalid --set controller.kind=pid: ") && e.contains("`mss`") && e.contains("`lugre`"), "{e}");
    }

    #[test]
    fn an_unknown_key_is_named_with_the_allowed_ones() {
        let e = err("rig.mass_kgg=1");
        assert!(e.starts_with("invalid --set rig.mass_kgg=1: unknown key `mass_kgg`"), "{e}");
        assert!(e.contains("`mass_kg`"), "says what is allowed: {e}");
        let e = err("rigg.mass_kg=1");
        assert!(e.starts_with("invalid --set rigg.mass_kg=1: unknown key `rigg`") && e.contains("`truth`"), "{e}");
        let e = err("truth.rig.mass_kgg=1");
        assert!(e.contains("unknown key `mass_kgg`"), "{e}");
        let e = err("rig.mass_kg.x=1");
        assert!(e.contains("rig.mass_kg is a value, not a section"), "{e}");
        let e = err("rig=1");
        assert!(e.contains("rig is a section"), "{e}");
    }

    #[test]
    fn a_bad_type_says_what_is_expected() {
        let e = err("rig.mass_kg=abc");
        assert!(e.starts_with("invalid --set rig.mass_kg=abc: ") && e.contains("expected a number"), "{e}");
        let e = err("sensors.valve_time_constant_s=fast");
        assert!(e.contains("expected a number"), "{e}");
        let e = err("timing.period_us=-5");
        assert!(e.contains("timing.period_us=-5") && e.contains("expected a whole number"), "{e}");
        let e = err("rig.rod_atmosphere_force=1");
        assert!(e.contains("expected true or false"), "{e}");
    }

    #[test]
    fn a_missing_equals_sign() {
        assert!(err("foo").starts_with("invalid --set foo: expected KEY=VALUE"), "{}", err("foo"));
        assert!(err("=1").starts_with("invalid --set =1: expected KEY=VALUE"), "{}", err("=1"));
        assert!(err("rig..mass_kg=1").contains("expected KEY=VALUE"));
    }

    #[test]
    fn the_values_are_validated_afterwards_as_in_a_file() {
        let c = set(&["rig.mass_kg=-1"]).expect("the type is right");
        assert_eq!(Params::new(&c).expect_err("negative mass").to_string(), "invalid config: rig.mass_kg = -1: must be > 0");
        let c = set(&["truth.rig.mass_kg=-1"]).expect("the type is right");
        assert_eq!(Params::new(&c).expect_err("negative mass").to_string(), "invalid config: truth.rig.mass_kg = -1: must be > 0");
    }

    #[test]
    fn no_override_is_the_same_config() {
        let mut c = Config::default();
        c.sensors.profile = SensorProfile::Rig;
        c.truth.rig.mass_kg = Some(0.7);
        assert_eq!(c.with_overrides(&[]).expect("nothing to do"), c);
        assert_eq!(c.with_overrides(&["sensors.seed=1".to_string()]).expect("same value"), c);
    }
}
