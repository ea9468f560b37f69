//! The checks every configuration value goes through, and the error that names its key (its own
//! module, so that every section's owner — `params`, `daq`, `realtime` — validates without a circle).

use thiserror::Error;

/// A configuration value outside what is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid config: {key} = {value}: {allowed}")]
pub struct ParamError {
    /// The dotted key, e.g. `rig.mass_kg`.
    pub key: String,
    /// The offending value as written.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl ParamError {
    pub fn new(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ParamError {
        ParamError { key: key.to_string(), value: value.to_string(), allowed: allowed.into() }
    }
}

pub(crate) fn finite(key: &str, v: f64) -> Result<f64, ParamError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, "must be a finite number"))
    }
}

pub(crate) fn positive(key: &str, v: f64) -> Result<f64, ParamError> {
    if finite(key, v)? > 0.0 {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, "must be > 0"))
    }
}

pub(crate) fn non_negative(key: &str, v: f64) -> Result<f64, ParamError> {
    if finite(key, v)? >= 0.0 {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, "must be >= 0"))
    }
}

pub(crate) fn within(key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ParamError> {
    if (lo..=hi).contains(&finite(key, v)?) {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, format!("must be within [{lo}, {hi}]")))
    }
}

pub(crate) fn within_u32(key: &str, v: u32, lo: u32, hi: u32) -> Result<u32, ParamError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(ParamError::new(key, v, format!("must be within [{lo}, {hi}]")))
    }
}
