//! Live parameter changes of a running set (`pneuservo set KEY=VALUE...`): which keys may change
//! while the loop runs, the change as a config layer, and the one check every process applies to
//! it (the same TOML rules and [`Params::new`] as a file, then "nothing a restart needs changed").
//!
//! A change is a [`ChangeDocument`]: the keys as a TOML fragment of the config (`layer`, what
//! [`Config::layered`] takes) and the design resolved once for the result (`design`), so every
//! process runs the very same rates. Replaying the layers on the run's first config gives its
//! config at any cycle ([`config_at`]).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::config::overrides::parse_value;
use crate::config::params::{Params, ResolvedDesign};
use crate::config::Config;

/// The sections whose keys may change live: the controller (kind, gain profile and shape,
/// `u_limit_v`), the friction observer (τz, bound) and the safety limits.
pub const LIVE_SECTIONS: [&str; 3] = ["controller", "observer", "safety"];

/// A key that cannot change live, or a value that does not pass; `key` is the dotted key.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{key}: {reason}")]
pub struct Refusal {
    pub key: String,
    pub reason: String,
}

impl Refusal {
    fn new(key: &str, reason: impl Into<String>) -> Refusal {
        Refusal { key: key.to_string(), reason: reason.into() }
    }
}

/// Why the keys of a section need a restart.
fn restart_reason(section: &str) -> &'static str {
    match section {
        "rig" => "the rig's geometry and supply are the model every process was built from",
        "friction" => "the friction model is built into the estimator and the observer's state",
        "timing" => "the control period paces the clock master and every filter",
        "sensors" => "the sensors and valves are built into the estimator and the design",
        "estimator" => "the state estimator's filter state is built from it",
        "plant" | "truth" => "the simulated plant is built once",
        "daq" => "the board and its channel map are opened once",
        "realtime" => "each process sets its scheduling once, at start",
        "design" => "the uncertainty box is searched once per run",
        "logger" | "viewer" => "read once when the process starts",
        _ => "not a live key",
    }
}

/// Whether `key` (dotted) may change live; the refusal says why not and what may.
pub fn classify(key: &str) -> Result<(), Refusal> {
    let section = key.split('.').next().unwrap_or(key);
    if LIVE_SECTIONS.contains(&section) && key.contains('.') {
        return Ok(());
    }
    Err(Refusal::new(
        key,
        format!("needs a restart ({}); live keys: {}.*", restart_reason(section), LIVE_SECTIONS.join(".*, ")),
    ))
}

/// A change as it travels and is logged: the keys as a config fragment, and the design resolved
/// for the result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChangeDocument {
    pub layer: toml::Table,
    pub design: ResolvedDesign,
}

impl ChangeDocument {
    pub fn to_toml_string(&self) -> String {
        // A table of plain values and a struct of numbers: serialising cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    pub fn from_toml_str(text: &str) -> Result<ChangeDocument, Refusal> {
        toml::from_str(text).map_err(|e| Refusal::new("change", format!("does not parse: {}", e.message())))
    }

    /// The layer as a TOML document, as a config file would hold it.
    pub fn layer_toml(&self) -> String {
        toml::to_string(&self.layer).unwrap_or_default()
    }

    /// The changed keys with their values, `observer.tau_z_per_s = 20.0, controller.kind = "mss"`.
    pub fn summary(&self) -> String {
        let mut pairs = Vec::new();
        leaf_pairs(&self.layer, "", &mut pairs);
        pairs.join(", ")
    }

    /// The layer's keys, dotted (`controller.kind`), in order.
    pub fn keys(&self) -> Vec<String> {
        let mut keys = Vec::new();
        leaf_keys(&self.layer, "", &mut keys);
        keys
    }
}

fn leaf_pairs(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in table {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(t) => leaf_pairs(t, &key, out),
            _ => out.push(format!("{key} = {v}")),
        }
    }
}

fn leaf_keys(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in table {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(t) => leaf_keys(t, &key, out),
            _ => out.push(key),
        }
    }
}

/// `KEY=VALUE` arguments as a config layer: each key checked live and against the config's
/// keys and types (as `--set`), every bad one refused at once.
pub fn layer_of(current: &Config, sets: &[String]) -> Result<toml::Table, Vec<Refusal>> {
    let mut layer = toml::Table::new();
    let mut refused = Vec::new();
    if sets.is_empty() {
        refused.push(Refusal::new("KEY=VALUE", "nothing to change: give at least one, e.g. observer.tau_z_per_s=20"));
    }
    for arg in sets {
        let Some((key, value)) = arg.split_once('=') else {
            refused.push(Refusal::new(arg, "expected KEY=VALUE, e.g. observer.tau_z_per_s=20"));
            continue;
        };
        let key = key.trim();
        if let Err(e) = current.with_override(arg) {
            refused.push(Refusal::new(key, e.reason));
            continue;
        }
        if let Err(r) = classify(key) {
            refused.push(r);
            continue;
        }
        insert_dotted(&mut layer, key, parse_value(value));
    }
    if refused.is_empty() {
        Ok(layer)
    } else {
        Err(refused)
    }
}

fn insert_dotted(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').map(str::trim).collect();
    let Some(leaf) = parts.pop() else { return };
    let mut t = table;
    for p in parts {
        let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        let toml::Value::Table(inner) = entry else { return };
        t = inner;
    }
    t.insert(leaf.to_string(), value);
}

/// The parts of the parameters a change must leave as they are (a restart's).
fn pinned_difference(old: &Params, new: &Params) -> Option<&'static str> {
    let pinned: [(&str, bool); 10] = [
        ("the state estimator (the profile's estimator or its tuning)", old.estimator == new.estimator),
        ("the rig", old.rig == new.rig),
        ("the friction model", old.friction == new.friction),
        ("the simulated plant", old.truth == new.truth && old.plant == new.plant),
        ("the sensors", old.sensors == new.sensors),
        ("the period", old.period == new.period),
        ("the board", old.daq == new.daq),
        ("the real-time set-up", old.realtime == new.realtime),
        ("the uncertainty box", old.uncertainty == new.uncertainty),
        ("the logger or the viewer", old.flush_interval_ms == new.flush_interval_ms && old.viewer_window_s == new.viewer_window_s),
    ];
    pinned.into_iter().find(|(_, same)| !same).map(|(what, _)| what)
}

/// The config and validated (not designed) parameters after `layer` on `current`, whose
/// parameters are `current_params`: the layer's keys live, the result valid, nothing a restart
/// needs changed.
pub fn check(current: &Config, current_params: &Params, layer: &toml::Table) -> Result<(Config, Params), Refusal> {
    let doc_keys = {
        let mut keys = Vec::new();
        leaf_keys(layer, "", &mut keys);
        keys
    };
    for key in &doc_keys {
        classify(key)?;
    }
    let text = toml::to_string(layer).map_err(|e| Refusal::new("change", e.to_string()))?;
    let config = current.layered(&text).map_err(|e| Refusal::new(doc_keys.first().map_or("change", String::as_str), e.message().replace('\n', " ")))?;
    let params = Params::new(&config).map_err(|e| Refusal::new(&e.key, format!("= {}: {}", e.value, e.allowed)))?;
    if let Some(what) = pinned_difference(current_params, &params) {
        return Err(Refusal::new(&doc_keys.join(", "), format!("changes {what}, which needs a restart")));
    }
    Ok((config, params))
}

/// `doc` applied to the running `current` config and parameters: the new config and the
/// parameters the processes run (with the document's design).
pub fn apply(current: &Config, current_params: &Params, doc: &ChangeDocument) -> Result<(Config, Params), Refusal> {
    let (config, params) = check(current, current_params, &doc.layer)?;
    Ok((config, params.with_design(&doc.design)))
}

/// One logged change: its generation, the cycle it took effect at and its document's layer.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedChange<'a> {
    pub generation: u64,
    pub start_seq: u64,
    pub layer: &'a toml::Table,
}

/// The run's config at cycle `k`: `first` (the log header's) with the layer of every change in
/// force by `k` on top, by the services' rule (a generation not newer than one taken is ignored).
pub fn config_at(first: &Config, changes: &[LoggedChange<'_>], k: u64) -> Result<Config, Refusal> {
    let mut taken: Vec<&LoggedChange<'_>> = Vec::new();
    for c in changes {
        if taken.iter().any(|t| t.generation >= c.generation) {
            continue;
        }
        taken.push(c);
    }
    taken.sort_by_key(|c| c.generation);
    taken.into_iter().filter(|c| c.start_seq <= k).try_fold(first.clone(), |config, c| {
        let text = toml::to_string(c.layer).map_err(|e| Refusal::new("change", e.to_string()))?;
        config.layered(&text).map_err(|e| Refusal::new("change", e.message().to_string()))
    })
}

#[cfg(test)]
mod tests;
