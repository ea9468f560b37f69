//! The processes' own sections: the watchdog's safe state, the logger and the viewer bridge.

use serde::{Deserialize, Serialize};

/// What the valves do when the loop fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SafeState {
    /// Both valves at 2.5 V: all ports closed, the piston holds.
    Closed,
    /// Both valves at 0 V: both chambers vent to atmosphere.
    Venting,
}

/// The clock master's watchdog (plant simulator and DAQ bridge).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Consecutive cycles without a fresh command before the valves go to the safe state (1 to 10000).
    pub max_missed_cycles: u32,
    pub safe_state: SafeState,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig { max_missed_cycles: 10, safe_state: SafeState::Closed }
    }
}

/// The logger process.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoggerConfig {
    /// Flush the log file at least this often, ms (1 to 10000).
    pub flush_interval_ms: u32,
}

impl Default for LoggerConfig {
    fn default() -> Self {
        LoggerConfig { flush_interval_ms: 200 }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ViewerConfig {
    /// Live views show the last this many seconds of cycle time in every time-series view,
    /// scrolling like a scope, so the axes fit the recent signal rather than the start
    /// transient; s, 0 (the whole run) to 3600. Default 5.
    pub window_s: f64,
}

impl Default for ViewerConfig {
    fn default() -> Self {
        ViewerConfig { window_s: 5.0 }
    }
}
