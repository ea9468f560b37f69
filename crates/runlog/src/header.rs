//! The start of a log: the magic, the format version and the header (what the run ran with).

use serde::{Deserialize, Serialize};

pub const MAGIC: &[u8; 8] = b"PNEULOG\0";
/// Bumped whenever a byte of the layout or of a logged type changes. 8: the estimator's state
/// carries the bristle-state filter's friction (`format_v7` reads version 7). 7: the measurement and the
/// estimator's state carry the measured supply (`format_v6` reads version 6). 4: the controller's trace
/// carries the supply its B used and the law's mass (`format_v3` reads version 3). 3: the header carries the run's
/// design, the command carries u alone and the status flags share the measurement's bits;
/// version 2 logs (no design, the old records: `format_v2`) are still read.
pub const FORMAT_VERSION: u32 = 8;
/// The version before the design was in the header: read as a header without one.
pub const FORMAT_VERSION_WITHOUT_DESIGN: u32 = 2;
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
    /// The design the run's services ran (None: a version 2 log, designed again on reading).
    pub design: Option<pneuservo_core::config::params::ResolvedDesign>,
}

/// A version 2 header: the same fields but the design.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub(crate) struct LogHeaderWithoutDesign {
    pub format_version: u32,
    pub created_unix_ms: u64,
    pub domain: String,
    pub config_toml: String,
    pub writer: String,
}

impl From<LogHeaderWithoutDesign> for LogHeader {
    fn from(h: LogHeaderWithoutDesign) -> LogHeader {
        LogHeader { format_version: h.format_version, created_unix_ms: h.created_unix_ms, domain: h.domain, config_toml: h.config_toml, writer: h.writer, design: None }
    }
}

impl LogHeader {
    /// The parameters the run ran with: the stored config through the same resolver as every
    /// binary's, with the stored design (a version 2 log: designed again, as its services did).
    pub fn params(&self) -> Result<pneuservo_core::config::params::Params, StoredConfigError> {
        let validated = self.resolved()?.params;
        let design = self.design.unwrap_or_else(|| pneuservo_core::design::resolve(&validated));
        Ok(validated.with_design(&design))
    }

    /// The config stored in the header resolved (every key) and validated (not designed: see
    /// [`LogHeader::params`]), as the services read it.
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
        LogHeader { format_version: FORMAT_VERSION, created_unix_ms: 1, domain: "test".into(), config_toml: String::new(), writer: "test".into(), design: None }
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
