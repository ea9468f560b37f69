//! Reading a config file for [`pneuservo_core::config::resolve`], the one resolver every binary uses
//! (file, then the binary's flags, then `--set`, then validation), then the design step: `core`
//! does no I/O, so the reading is here, where every binary can reach it. The design is the one a
//! launcher resolved for the run (`--resolved FILE`, [`crate::resolved_file`]) or, for a process
//! started alone, resolved here.

use std::path::Path;

use pneuservo_core::config::Config;
use pneuservo_core::config::params::Params;
use pneuservo_core::config::resolve::{self, ConfigError, ConfigOrigin};
use thiserror::Error;

/// A config that cannot be read or resolved; the text names the file, the key and the value.
#[derive(Debug, Error)]
pub enum ConfigFileError {
    #[error("cannot read config file {file}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Resolved(#[from] crate::resolved_file::ResolvedFileError),
}

/// Where the design of a loaded config comes from.
#[derive(Debug, Clone, Copy)]
pub enum DesignSource<'a> {
    /// Run the design step here.
    Resolve,
    /// The design a launcher resolved for the run (`--resolved FILE`).
    Pinned(&'a Path),
}

impl DesignSource<'_> {
    fn apply(self, config: &Config, validated: Params) -> Result<Params, ConfigFileError> {
        match self {
            DesignSource::Resolve => {
                let design = pneuservo_core::design::resolve(&validated);
                Ok(validated.with_design(&design))
            }
            DesignSource::Pinned(path) => Ok(crate::resolved_file::ResolvedFile::read(path)?.apply(path, config, validated)?),
        }
    }
}

/// A config as read, resolved and validated.
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    pub config: Config,
    /// What ran, as TOML: the file's text as written if nothing was applied on top of it, else
    /// the resolved config (empty for the plain defaults).
    pub toml: String,
    /// Validated and designed.
    pub params: Params,
}

/// The file's text, or `None` for the defaults.
pub fn read_text(path: Option<&Path>) -> Result<Option<String>, ConfigFileError> {
    path.map(|p| std::fs::read_to_string(p).map_err(|source| ConfigFileError::Read { file: p.display().to_string(), source })).transpose()
}

/// Reads `paths` in order, each layered over the ones before (none: the defaults; one: as
/// [`load_with`]), applies `flags` then the `--set` overrides, validates.
pub fn load_layers(paths: &[std::path::PathBuf], flags: impl FnOnce(&mut Config), overrides: &[String]) -> Result<LoadedConfig, ConfigFileError> {
    if paths.len() < 2 {
        return load_with(paths.first().map(|p| p.as_path()), flags, overrides);
    }
    let files = paths
        .iter()
        .map(|p| Ok((p.display().to_string(), read_text(Some(p))?.unwrap_or_default())))
        .collect::<Result<Vec<(String, String)>, ConfigFileError>>()?;
    let resolved = resolve::resolve(ConfigOrigin::Layers(&files), flags, overrides)?;
    let params = DesignSource::Resolve.apply(&resolved.config, resolved.params)?;
    Ok(LoadedConfig { toml: resolved.config.to_toml_string(), config: resolved.config, params })
}

/// Reads `path` (none: the defaults), applies `flags` then the `--set` overrides, validates and designs.
pub fn load_with(path: Option<&Path>, flags: impl FnOnce(&mut Config), overrides: &[String]) -> Result<LoadedConfig, ConfigFileError> {
    load_designed(path, flags, overrides, DesignSource::Resolve)
}

/// As [`load_with`], the design taken from `design`.
pub fn load_designed(path: Option<&Path>, flags: impl FnOnce(&mut Config), overrides: &[String], design: DesignSource<'_>) -> Result<LoadedConfig, ConfigFileError> {
    let text = read_text(path)?;
    let name = path.map(|p| p.display().to_string()).unwrap_or_default();
    let origin = match &text {
        Some(text) => ConfigOrigin::File { name: &name, text },
        None => ConfigOrigin::Defaults,
    };
    let resolved = resolve::resolve(origin, flags, overrides)?;
    let toml = if resolved.changed { resolved.config.to_toml_string() } else { text.unwrap_or_default() };
    let params = design.apply(&resolved.config, resolved.params)?;
    Ok(LoadedConfig { config: resolved.config, toml, params })
}

/// Reads `path` (none: the defaults), applies the `--set` overrides, validates and designs.
pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<LoadedConfig, ConfigFileError> {
    load_with(path, |_| {}, overrides)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!("pneuservo-config-file-{}-{name}.toml", std::process::id()));
        std::fs::write(&path, text).expect("write");
        path
    }

    #[test]
    fn the_text_is_kept_unless_something_was_applied() {
        let path = write("kept", "# a comment\n[rig]\nmass_kg = 0.6\n");
        let loaded = load(Some(&path), &[]).expect("valid");
        assert_eq!((loaded.config.rig.mass_kg, loaded.toml.as_str()), (0.6, "# a comment\n[rig]\nmass_kg = 0.6\n"));
        let loaded = load(Some(&path), &["rig.mass_kg=0.7".into()]).expect("valid");
        assert_eq!(Config::from_toml_str(&loaded.toml).expect("parses"), loaded.config);
        assert_eq!(loaded.params.rig.mass_kg, 0.7);
        assert_eq!(load(None, &[]).expect("defaults").toml, "");
        let _ = std::fs::remove_file(path);
    }

    #[test]
    fn errors_name_the_file() {
        let e = load(Some(Path::new("/nonexistent/x.toml")), &[]).expect_err("missing").to_string();
        assert_eq!(e, "cannot read config file /nonexistent/x.toml");
        let path = write("bad", "[safety]\nmax_missed_cycles = 0\n");
        let e = load(Some(&path), &[]).expect_err("invalid").to_string();
        assert!(e.contains(&path.display().to_string()) && e.contains("safety.max_missed_cycles = 0"), "{e}");
        let _ = std::fs::remove_file(path);
    }
}
