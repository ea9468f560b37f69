//! The one config resolver: text (or the defaults), then the caller's flags, then `--set`, then
//! validation. Every binary goes through it, so a file, a flag and an override are checked by
//! the same rules and every error names where the config came from, the key and the value.
//!
//! Reading the file is the caller's part (`core` does no I/O): `pneuservo_runtime::config_file`
//! reads it and calls [`resolve`].

use thiserror::Error;

use crate::config::Config;
use crate::config::overrides::OverrideError;
use crate::config::params::{ParamError, Params};

/// Where a config came from, for the error messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigOrigin<'a> {
    /// No file: the built-in defaults.
    Defaults,
    /// A file; the name as the user wrote it.
    File { name: &'a str, text: &'a str },
    /// Several files (name, text), each layered over the ones before it (later ones win).
    Layers(&'a [(String, String)]),
}

/// A config that cannot be resolved: the text says which file, which key and what is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    #[error("invalid config file {file}: {source}")]
    Parse {
        file: String,
        #[source]
        source: toml::de::Error,
    },
    #[error(transparent)]
    Override(#[from] OverrideError),
    /// Out of range; `file` is `None` for the defaults.
    #[error("{}{source}", file.as_ref().map(|f| format!("config file {f}: ")).unwrap_or_default())]
    Invalid {
        file: Option<String>,
        #[source]
        source: ParamError,
    },
    /// Out of range after `--set`: the key the error names was set on the command line (or the
    /// file alone is valid, so the command line made it invalid); `set` is what was given. The
    /// error is in the text and not a `source`, so a `{:#}` chain prints it once.
    #[error("--set {set}: {error}")]
    InvalidSet { set: String, error: ParamError },
}

/// A config resolved and validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub config: Config,
    pub params: Params,
    /// Whether the flags or overrides changed what the file (or the defaults) said.
    pub changed: bool,
}

/// The config of `origin`, parsed (unknown keys are an error naming the key), not yet validated.
pub fn parse(origin: ConfigOrigin<'_>) -> Result<Config, ConfigError> {
    match origin {
        ConfigOrigin::Defaults => Ok(Config::default()),
        ConfigOrigin::File { name, text } => {
            Config::from_toml_str(text).map_err(|source| ConfigError::Parse { file: name.to_string(), source })
        }
        ConfigOrigin::Layers(files) => files.iter().try_fold(Config::default(), |below, (name, text)| {
            below.layered(text).map_err(|source| ConfigError::Parse { file: name.clone(), source })
        }),
    }
}

/// The config of `origin`, with `flags` applied (a binary's dedicated options such as
/// `--profile`), then the `--set KEY=VALUE` overrides (later ones win), then validated once.
pub fn resolve(origin: ConfigOrigin<'_>, flags: impl FnOnce(&mut Config), overrides: &[String]) -> Result<Resolved, ConfigError> {
    let parsed = parse(origin)?;
    let mut flagged = parsed.clone();
    flags(&mut flagged);
    let config = flagged.with_overrides(overrides)?;
    let params = validate(origin, &config).map_err(|e| blame_overrides(e, &flagged, overrides))?;
    Ok(Resolved { changed: config != parsed, config, params })
}

/// The key of a `KEY=VALUE` override.
fn override_key(arg: &str) -> &str {
    arg.split_once('=').map_or(arg, |(k, _)| k).trim()
}

/// An invalid value that came from `--set` is blamed on it, not on the file: the last override
/// of the key (or of a table holding it, or a key within it), else, when the config without the
/// overrides is valid, all of them.
fn blame_overrides(e: ConfigError, without: &Config, overrides: &[String]) -> ConfigError {
    let ConfigError::Invalid { source, file } = e else { return e };
    let key = source.key.as_str();
    let within = |outer: &str, inner: &str| inner == outer || inner.strip_prefix(outer).is_some_and(|rest| rest.starts_with('.'));
    let set = overrides.iter().rev().find(|o| {
        let k = override_key(o);
        within(k, key) || within(key, k)
    });
    match set {
        Some(arg) => ConfigError::InvalidSet { set: arg.trim().to_string(), error: source },
        None if !overrides.is_empty() && Params::new(without).is_ok() => ConfigError::InvalidSet { set: overrides.join(" --set "), error: source },
        None => ConfigError::Invalid { file, source },
    }
}

/// Validates a config that came from `origin`; the error names the file.
pub fn validate(origin: ConfigOrigin<'_>, config: &Config) -> Result<Params, ConfigError> {
    let file = match origin {
        ConfigOrigin::Defaults => None,
        ConfigOrigin::File { name, .. } => Some(name.to_string()),
        ConfigOrigin::Layers(files) => Some(files.iter().map(|(name, _)| name.as_str()).collect::<Vec<_>>().join(" + ")),
    };
    Params::new(config).map_err(|source| ConfigError::Invalid { file, source })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ControllerKind, GainProfile};

    fn file(text: &str) -> ConfigOrigin<'_> {
        ConfigOrigin::File { name: "my.toml", text }
    }

    #[test]
    fn the_defaults_resolve_to_the_default_params() {
        let r = resolve(ConfigOrigin::Defaults, |_| {}, &[]).expect("defaults");
        assert_eq!(r.config, Config::default());
        assert_eq!(r.params, Params::new(&Config::default()).expect("valid"));
        assert!(!r.changed);
        assert!(!resolve(ConfigOrigin::Defaults, |_| {}, &["sensors.seed=1".into()]).expect("same value").changed);
    }

    #[test]
    fn file_then_flags_then_set() {
        let flags = |c: &mut Config| {
            c.controller.kind = ControllerKind::Mss;
            c.controller.profile = GainProfile::Paper;
        };
        let r = resolve(file("[rig]\nmass_kg = 0.6\n[controller]\nkind = \"lugre\"\n"), flags, &["controller.profile=tuned".into()]).expect("valid");
        assert_eq!(r.config.rig.mass_kg, 0.6);
        assert_eq!(r.config.controller.kind, ControllerKind::Mss, "the flag beats the file");
        assert_eq!(r.config.controller.profile, GainProfile::Tuned, "--set beats the flag");
        assert!(r.changed);
    }

    #[test]
    fn layered_files_later_win_and_errors_name_their_file() {
        let files = [("a.toml".to_string(), "[rig]\nmass_kg = 0.6\nstroke_m = 0.4\n".to_string()), ("b.toml".to_string(), "[rig]\nmass_kg = 0.7\n".to_string())];
        let r = resolve(ConfigOrigin::Layers(&files), |_| {}, &[]).expect("valid");
        assert_eq!((r.config.rig.mass_kg, r.config.rig.stroke_m), (0.7, 0.4));
        let bad = [files[0].clone(), ("b.toml".to_string(), "[rig]\nmass_kgg = 1\n".to_string())];
        let e = resolve(ConfigOrigin::Layers(&bad), |_| {}, &[]).expect_err("unknown key").to_string();
        assert!(e.starts_with("invalid config file b.toml: ") && e.contains("mass_kgg"), "{e}");
        let negative = [files[0].clone(), ("b.toml".to_string(), "[rig]\nmass_kg = -1.0\n".to_string())];
        let e = resolve(ConfigOrigin::Layers(&negative), |_| {}, &[]).expect_err("negative").to_string();
        assert_eq!(e, "config file a.toml + b.toml: invalid config: rig.mass_kg = -1: must be > 0");
    }

    #[test]
    fn errors_name_the_file_the_key_and_the_value() {
        let e = resolve(file("[rig]\nmass_kgg = 1\n"), |_| {}, &[]).expect_err("unknown key").to_string();
        assert!(e.starts_with("invalid config file my.toml: ") && e.contains("mass_kgg"), "{e}");
        let e = resolve(file("[rig]\nmass_kg = -0.5\n"), |_| {}, &[]).expect_err("negative").to_string();
        assert_eq!(e, "config file my.toml: invalid config: rig.mass_kg = -0.5: must be > 0");
        let e = resolve(ConfigOrigin::Defaults, |_| {}, &["rig.mass_kg=-1".into()]).expect_err("negative").to_string();
        assert_eq!(e, "--set rig.mass_kg=-1: invalid config: rig.mass_kg = -1: must be > 0");
        let e = resolve(file(""), |_| {}, &["rig.mass_kgg=1".into()]).expect_err("unknown").to_string();
        assert!(e.starts_with("invalid --set rig.mass_kgg=1: unknown key `mass_kgg`"), "{e}");
    }

    #[test]
    fn a_bad_value_from_set_is_blamed_on_set_not_on_the_file() {
        let e = resolve(file(""), |_| {}, &["rig.mass_kg=0.6".into(), "daq.position.range_v=[10.0,-10.0]".into()]).expect_err("reversed range").to_string();
        assert!(e.starts_with("--set daq.position.range_v=[10.0,-10.0]: invalid config: daq.position.range_v = [10, -10]"), "{e}");
        assert!(!e.contains("my.toml"), "{e}");
        // The text has it all; no source for a `{:#}` chain to print a second time.
        let e = resolve(file(""), |_| {}, &["rig.mass_kg=-1".into()]).expect_err("negative");
        assert!(std::error::Error::source(&e).is_none(), "{e}");
        // A table set whole, and a key the override made invalid elsewhere.
        let e = resolve(file(""), |_| {}, &["daq.valve2.channel=0".into()]).expect_err("both valves on AO0").to_string();
        assert!(e.starts_with("--set daq.valve2.channel=0: ") && e.contains("daq.valve1.channel"), "{e}");
        let e = resolve(file("[daq.valve2]\nchannel = 0\nrange_v = [0.0, 5.0]\ngain = 1.0\noffset = 0.0\n"), |_| {}, &["daq.valve1.channel=5".into()]);
        assert!(e.is_ok(), "the override made it valid: {e:?}");
        let e = resolve(file("[rig]\nmass_kg = -0.5\n"), |_| {}, &["rig.stroke_m=0.3".into()]).expect_err("the file's value").to_string();
        assert!(e.starts_with("config file my.toml: "), "a value of the file stays the file's: {e}");
    }
}
