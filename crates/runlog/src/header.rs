//! The start of a log: the magic, the format version and the header (what the run ran with).

use serde::{Deserialize, Serialize};

pub const MAGIC: &[u8; 8] = b"PNEULOG\0";
/// Bumped whenever a byte of the layout or of a logged type changes. 3: the command carries u
/// alone and the status flags share the measurement's bits; version 2 is still read
/// (`format_v2`).
pub const FORMAT_VERSION: u32 = 3;
/// Magic and version, before the header frame.
pub const PREAMBLE_LEN: usize = 12;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogHeader {
    pub format_version: u32,
    /// Wall-clock start of the log, ms since the Unix epoch.
    pub created_unix_ms: u64,
    pub domain: String,
    /// The config as the services read it (empty: the built-in defaults).
    pub config_toml: String,
    /// `pneuservo-logger <version>`.
    pub writer: String,
}

impl LogHeader {
    /// The validated parameters of the config stored in the header: what the run ran with,
    /// through the same resolver as every binary's config.
    pub fn params(&self) -> Result<pneuservo_core::config::params::Params, StoredConfigError> {
        Ok(self.resolved()?.params)
    }

    /// The config stored in the header resolved (every key) and validated, as the services read it.
    pub fn resolved(&self) -> Result<pneuservo_core::config::resolve::Resolved, StoredConfigError> {
        use pneuservo_core::config::resolve::{resolve, ConfigOrigin};
        let origin = ConfigOrigin::File { name: "stored in the log", text: &self.config_toml };
        Ok(resolve(origin, |_| {}, &[])?)
    }
}

/// The config stored in a log header does not parse or validate (a log of another version).
#[derive(Debug, thiserror::Error)]
#[error("the run's config: {0}")]
pub struct StoredConfigError(#[from] pneuservo_core::config::resolve::ConfigError);

/// The version in a preamble, or why `bytes` does not start with one.
pub(crate) fn preamble_version(bytes: &[u8]) -> Result<u32, PreambleError> {
    let magic_part = &bytes[..bytes.len().min(MAGIC.len())];
    if magic_part != &MAGIC[..magic_part.len()] {
        return Err(PreambleError::Magic);
    }
    match bytes.get(MAGIC.len()..PREAMBLE_LEN) {
        Some(v) => Ok(u32::from_le_bytes([v[0], v[1], v[2], v[3]])),
        None => Err(PreambleError::Short { len: bytes.len() }),
    }
}

pub(crate) enum PreambleError {
    Magic,
    Short { len: usize },
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A header for tests: the built-in config.
    pub(crate) fn header() -> LogHeader {
        LogHeader { format_version: FORMAT_VERSION, created_unix_ms: 1, domain: "test".into(), config_toml: String::new(), writer: "test".into() }
    }

    #[test]
    fn a_preamble_is_the_magic_then_the_version() {
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        assert!(matches!(preamble_version(&bytes), Ok(FORMAT_VERSION)));
        assert!(matches!(preamble_version(&bytes[..5]), Err(PreambleError::Short { len: 5 })));
        assert!(matches!(preamble_version(b"PNEUX"), Err(PreambleError::Magic)));
        assert!(header().params().is_ok());
    }
}
