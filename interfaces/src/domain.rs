//! Domains: all services of one run share an iceoryx2 prefix, so tests and a live rig never see
//! each other (docs/design.md §6).

use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, FilePath, SemanticString};

/// The default domain (`--domain`).
pub const DEFAULT_DOMAIN: &str = "pneuservo";

/// Longest domain name accepted.
pub const MAX_DOMAIN_LEN: usize = 40;

#[derive(Debug, thiserror::Error)]
pub enum DomainError {
    #[error("invalid --domain `{0}`: use 1 to {MAX_DOMAIN_LEN} characters of A-Z a-z 0-9 _ -")]
    Name(String),
    #[error("cannot read the iceoryx2 config `{path}`: {why}")]
    IceoryxConfig { path: String, why: String },
}

/// Checks a domain name: it becomes part of file names in /dev/shm and /tmp/iceoryx2.
pub fn check_domain(domain: &str) -> Result<(), DomainError> {
    let ok = !domain.is_empty()
        && domain.len() <= MAX_DOMAIN_LEN
        && domain.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(DomainError::Name(domain.to_string()))
    }
}

/// The iceoryx2 prefix of a domain: `<domain>_`.
pub fn prefix(domain: &str) -> String {
    format!("{domain}_")
}

/// The iceoryx2 config of a domain: the file `iceoryx2_config` if given (deploy/iceoryx2.toml),
/// else iceoryx2's defaults, with the prefix set to the domain's.
pub fn iceoryx2_config(domain: &str, iceoryx2_config: Option<&std::path::Path>) -> Result<Config, DomainError> {
    check_domain(domain)?;
    let mut config = match iceoryx2_config {
        Some(path) => {
            let err = |why: String| DomainError::IceoryxConfig { path: path.display().to_string(), why };
            let text = path.to_str().ok_or_else(|| err("path is not UTF-8".into()))?;
            let file = FilePath::new(text.as_bytes()).map_err(|e| err(format!("{e:?}")))?;
            Config::from_file(&file).map_err(|e| err(format!("{e:?}")))?
        }
        None => Config::default(),
    };
    config.global.prefix = FileName::new(prefix(domain).as_bytes()).map_err(|_| DomainError::Name(domain.to_string()))?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_names_are_checked() {
        assert!(check_domain("pneuservo").is_ok());
        assert!(check_domain("test-1_a").is_ok());
        for bad in ["", "a/b", "a b", "x.y", &"d".repeat(41)] {
            assert!(check_domain(bad).is_err(), "{bad}");
        }
        let c = iceoryx2_config("t1", None).expect("config");
        assert_eq!(c.global.prefix.as_bytes(), b"t1_");
    }
}
