//! The documented default configuration, as `pneuservo config default` prints it: the comments
//! of `default_config.toml` (unit, range and meaning of every key) with each value taken from
//! [`Config::default`]. The template holds no value of its own (`key =` then the comment), so
//! a default is written once, in its struct's `Default`; the tests check that the two agree key
//! by key (every default documented, every documented key a default).

use std::sync::OnceLock;

use crate::config::Config;

/// `default_config.toml`: the comments, and `key =` where the value goes.
pub const TEMPLATE: &str = include_str!("../default_config.toml");

/// The complete default configuration, commented.
pub fn default_config_toml() -> &'static str {
    static TEXT: OnceLock<String> = OnceLock::new();
    TEXT.get_or_init(|| render(TEMPLATE, &defaults_table()))
}

fn defaults_table() -> toml::Table {
    match toml::Value::try_from(Config::default()) {
        Ok(toml::Value::Table(t)) => t,
        // Plain structs of numbers, strings and bools always serialise to a table.
        _ => toml::Table::new(),
    }
}

/// A template line that takes a value: `key =`, then blanks and a comment or nothing.
fn value_slot(line: &str) -> Option<(&str, &str)> {
    let (key, rest) = line.split_once(" =")?;
    let is_key = !key.is_empty() && key.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    (is_key && (rest.trim().is_empty() || rest.trim_start().starts_with('#'))).then_some((key, rest))
}

/// The `[a.b]` of a section header line.
fn section_of(line: &str) -> Option<&str> {
    line.strip_prefix('[')?.split_once(']').map(|(name, _)| name)
}

fn lookup<'a>(table: &'a toml::Table, section: &str, key: &str) -> Option<&'a toml::Value> {
    let mut t = table;
    for part in section.split('.').filter(|p| !p.is_empty()) {
        t = t.get(part)?.as_table()?;
    }
    t.get(key)
}

/// `template` with the value of `defaults` after every `key =`, the comment kept in its column.
/// A slot without a default is left empty (the tests reject that).
fn render(template: &str, defaults: &toml::Table) -> String {
    let mut out = String::with_capacity(template.len() + 1024);
    let mut section = "";
    for line in template.lines() {
        if let Some(s) = section_of(line) {
            section = s;
        }
        match value_slot(line).and_then(|(key, rest)| lookup(defaults, section, key).map(|v| (key, rest, v))) {
            Some((key, rest, value)) => {
                let assignment = format!("{key} = {value}");
                let comment = rest.trim_start();
                if comment.is_empty() {
                    out.push_str(&assignment);
                } else {
                    let column = key.len() + 2 + (rest.len() - comment.len());
                    out.push_str(&format!("{assignment:<width$} {comment}", width = column.max(assignment.len() + 1) - 1));
                }
            }
            None => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_printed_default_is_the_default() {
        let parsed = Config::from_toml_str(default_config_toml()).expect("default config parses");
        assert_eq!(parsed, Config::default());
    }

    #[test]
    fn every_default_is_documented_and_every_documented_key_is_a_default() {
        let defaults = defaults_table();
        let mut section = String::new();
        let mut documented = Vec::new();
        for line in TEMPLATE.lines() {
            if let Some(s) = section_of(line) {
                section = s.to_string();
            }
            if let Some((key, _)) = value_slot(line) {
                assert!(lookup(&defaults, &section, key).is_some(), "default_config.toml documents {section}.{key}, which has no default");
                documented.push(format!("{section}.{key}"));
            }
            // One source: no value of its own in the template.
            let code = line.split('#').next().unwrap_or("").trim();
            assert!(code.is_empty() || code.ends_with('=') || section_of(code).is_some(), "default_config.toml writes `{code}` in [{section}]: the value belongs in the struct's Default");
        }
        let full = Config::default().to_toml_string();
        let mut section = String::new();
        for line in full.lines() {
            if let Some(s) = section_of(line) {
                section = s.to_string();
            }
            let Some((key, _)) = line.split_once(" = ") else { continue };
            let commented = TEMPLATE.lines().any(|d| d.trim_start_matches("# ").starts_with(&format!("{key} = ")));
            assert!(documented.contains(&format!("{section}.{key}")) || commented, "{section}.{key} is not documented in default_config.toml");
        }
    }

    #[test]
    fn a_value_goes_into_its_slot_and_the_comment_stays_in_its_column() {
        let defaults: toml::Table = toml::from_str("[a]\nx_m = 2.5\nname = \"auto\"\n[a.b]\nr = [0.0, 10.0]\n").expect("table");
        let text = render("[a]        # s\nx_m =      # metres\nname =\n[a.b]\nr =  # range\nmissing =  # none\n", &defaults);
        assert_eq!(text, "[a]        # s\nx_m = 2.5  # metres\nname = \"auto\"\n[a.b]\nr = [0.0, 10.0] # range\nmissing =  # none\n");
    }
}
