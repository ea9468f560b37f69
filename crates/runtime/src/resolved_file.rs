//! The run's design, resolved once: `pneuservo up` runs the design step for the config and writes
//! the result here (`--resolved FILE` to every service), so every process runs the same τz and
//! rates without re-running the search, and no two of them can disagree. The file names the
//! config it was resolved for; a service whose own config differs refuses it.

use std::path::Path;

use pneuservo_core::config::params::{Params, ResolvedDesign};
use pneuservo_core::config::Config;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The file's content: the design and the config it is the design of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResolvedFile {
    pub design: ResolvedDesign,
    pub config: Config,
    /// The live change (`pneuservo set`) the config is at (0: the run's first config).
    #[serde(default)]
    pub change_generation: u64,
}

/// A resolved-design file that cannot be used; the text names the file and why.
#[derive(Debug, Error)]
pub enum ResolvedFileError {
    #[error("cannot read the resolved design {file}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write the resolved design {file}")]
    Write {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("the resolved design {file} does not parse: {message}")]
    Parse { file: String, message: String },
    #[error("the resolved design {file} was resolved for another config than this process's (--config and --set must be the launcher's)")]
    OtherConfig { file: String },
}

impl ResolvedFile {
    /// The design of `params`, which were validated from `config` and designed.
    pub fn of(config: &Config, params: &Params) -> ResolvedFile {
        ResolvedFile { design: params.design(), config: config.clone(), change_generation: 0 }
    }

    pub fn to_toml_string(&self) -> String {
        // Plain structs of numbers, strings and bools: serialising cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    pub fn write(&self, path: &Path) -> Result<(), ResolvedFileError> {
        let text = format!("# The run's design, resolved once by the launcher (what every service runs).\n{}", self.to_toml_string());
        std::fs::write(path, text).map_err(|source| ResolvedFileError::Write { file: path.display().to_string(), source })
    }

    pub fn read(path: &Path) -> Result<ResolvedFile, ResolvedFileError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ResolvedFileError::Read { file: file.clone(), source })?;
        toml::from_str(&text).map_err(|e| ResolvedFileError::Parse { file, message: e.to_string() })
    }

    /// `params` (validated from `config`) with this design in, if it is `config`'s.
    pub fn apply(&self, path: &Path, config: &Config, params: Params) -> Result<Params, ResolvedFileError> {
        if &self.config != config {
            return Err(ResolvedFileError::OtherConfig { file: path.display().to_string() });
        }
        Ok(params.with_design(&self.design))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_design_round_trips_exactly_and_belongs_to_its_config() {
        let config = Config::default();
        let params = Params::designed(&config).expect("valid");
        assert!(params.controller.auto.is_some(), "the default profile designs");
        let path = std::env::temp_dir().join(format!("pneuservo-resolved-test-{}.toml", std::process::id()));
        ResolvedFile::of(&config, &params).write(&path).expect("write");
        let read = ResolvedFile::read(&path).expect("read");
        let validated = Params::new(&config).expect("valid");
        assert_eq!(read.apply(&path, &config, validated.clone()).expect("same config"), params);
        let mut other = config.clone();
        other.rig.mass_kg = 0.7;
        let e = read.apply(&path, &other, validated).expect_err("another config").to_string();
        assert!(e.contains("another config") && e.contains(&path.display().to_string()), "{e}");
        std::fs::write(&path, "design = 1\n").expect("write");
        assert!(ResolvedFile::read(&path).expect_err("bad").to_string().contains("does not parse"));
        let _ = std::fs::remove_file(path);
    }
}
