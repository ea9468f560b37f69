//! The profiles' defaults in one table: what an unset key of `[sensors]` takes for
//! `sensors.profile` (`paper`, `rig`), and what the keys the gain profile decides take for
//! `controller.profile` (`auto`, `tuned`, `paper`). `Params::new` reads its defaults from here;
//! [`rows`] lists the table with units and ranges, and a test checks the default config text
//! (`pneuservo config default`) and the config structs' docs against it key by key.

use super::{GainProfile, InputGainChoice, ObserverVelocityChoice, SensorProfile};

/// What an unset `[sensors]` key takes under one sensor profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorDefaults {
    pub velocity_measured: bool,
    pub valve_time_constant_s: f64,
    pub valve_dead_time_s: f64,
    pub adc_bits: u32,
    pub dac_bits: u32,
    pub position_noise_m: f64,
    pub pressure_noise_pa: f64,
    pub position_offset_m: f64,
    pub pressure_offset_pa: f64,
}

impl SensorDefaults {
    /// Ideal: exact measurements, ideal valves.
    pub const PAPER: SensorDefaults = SensorDefaults {
        velocity_measured: true,
        valve_time_constant_s: 0.0,
        valve_dead_time_s: 0.0,
        adc_bits: 0,
        dac_bits: 0,
        position_noise_m: 0.0,
        pressure_noise_pa: 0.0,
        position_offset_m: 0.0,
        pressure_offset_pa: 0.0,
    };
    /// Our stand-in for the experiment.
    pub const RIG: SensorDefaults = SensorDefaults {
        velocity_measured: false,
        valve_time_constant_s: 0.003,
        valve_dead_time_s: 0.00116,
        adc_bits: 12,
        dac_bits: 12,
        position_noise_m: 2e-5,
        pressure_noise_pa: 300.0,
        position_offset_m: 0.0,
        pressure_offset_pa: 0.0,
    };

    pub fn of(profile: SensorProfile) -> &'static SensorDefaults {
        match profile {
            SensorProfile::Paper => &SensorDefaults::PAPER,
            SensorProfile::Rig => &SensorDefaults::RIG,
        }
    }
}

/// What the keys the gain profile decides take under one `controller.profile`, when unset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainDefaults {
    /// Observer gain τz, 1/s.
    pub tau_z_per_s: f64,
    /// τz is designed with the rates (`crate::design`); `tau_z_per_s` is then what stands
    /// until the design replaces it.
    pub tau_z_designed: bool,
    /// `observer.friction_bound_n` as a multiple of (max F_st + max σ2 α1); `None`: no bound.
    pub friction_bound_factor: Option<f64>,
    pub input_gain: InputGainChoice,
    pub friction_feedforward: bool,
    /// `controller.pneumatic_estimate_weight` when the model's valves have a lag or a dead time
    /// (without either, the estimate's: 1).
    pub pneumatic_estimate_weight_delayed: f64,
    /// `controller.adapt_supply`.
    pub adapt_supply: bool,
    /// `controller.adapt_mass`.
    pub adapt_mass: bool,
    /// `controller.adapt_friction`.
    pub adapt_friction: bool,
    /// `estimator.kind = "auto"` without a velocity sensor: Kalman (else the differentiator).
    pub kalman_estimator: bool,
    pub kalman_friction_model: bool,
    /// `estimator.kalman_bristle_state` (with the friction model).
    pub kalman_bristle_state: bool,
    /// `controller.disturbance_compensation` with `controller.kind = "lugre"` (plain MSS: false).
    pub disturbance_compensation_with_lugre: bool,
    /// `observer.velocity`.
    pub observer_velocity: ObserverVelocityChoice,
}

impl GainDefaults {
    pub const AUTO: GainDefaults = GainDefaults {
        tau_z_per_s: 50.0,
        tau_z_designed: true,
        friction_bound_factor: Some(2.0),
        input_gain: InputGainChoice::State,
        friction_feedforward: true,
        pneumatic_estimate_weight_delayed: 0.2,
        adapt_supply: true,
        adapt_mass: true,
        adapt_friction: true,
        kalman_estimator: true,
        kalman_friction_model: true,
        kalman_bristle_state: true,
        disturbance_compensation_with_lugre: true,
        observer_velocity: ObserverVelocityChoice::BeyondStribeck,
    };
    pub const TUNED: GainDefaults = GainDefaults {
        tau_z_per_s: 50.0,
        tau_z_designed: false,
        friction_bound_factor: None,
        input_gain: InputGainChoice::Constant,
        friction_feedforward: false,
        pneumatic_estimate_weight_delayed: 1.0,
        adapt_supply: false,
        adapt_mass: false,
        adapt_friction: false,
        kalman_estimator: false,
        kalman_friction_model: false,
        kalman_bristle_state: false,
        disturbance_compensation_with_lugre: false,
        observer_velocity: ObserverVelocityChoice::Estimate,
    };
    pub const PAPER: GainDefaults = GainDefaults { tau_z_per_s: 5000.0, ..GainDefaults::TUNED };

    pub fn of(profile: GainProfile) -> &'static GainDefaults {
        match profile {
            GainProfile::Auto => &GainDefaults::AUTO,
            GainProfile::Tuned => &GainDefaults::TUNED,
            GainProfile::Paper => &GainDefaults::PAPER,
        }
    }
}

/// One row of the table as the docs state it.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileRow {
    /// The dotted key, e.g. `sensors.adc_bits`.
    pub key: &'static str,
    /// Its unit ("" for none).
    pub unit: &'static str,
    /// What is allowed, as the docs word it ("" for any finite value or any choice).
    pub range: &'static str,
    /// The defaults, as the docs word them: `paper: 0, rig: 12`.
    pub values: String,
}

/// A number as the docs write it: `0`, `12`, `0.003`, `2e-5`.
pub fn doc_number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else if v.abs() < 1e-3 {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// How the config spells a value of one of its enums: its serde name, so a renamed variant
/// cannot leave the documentation behind.
fn config_word<T: serde::Serialize>(value: T) -> String {
    match toml::Value::try_from(value) {
        Ok(toml::Value::String(word)) => word,
        other => format!("{other:?}"),
    }
}

/// `auto: X, tuned/paper: Y`: the gain profiles, those with the same value joined.
fn by_gain_profile(value: impl Fn(&GainDefaults) -> String) -> String {
    let profiles = [("auto", GainDefaults::AUTO), ("tuned", GainDefaults::TUNED), ("paper", GainDefaults::PAPER)];
    let mut groups: Vec<(Vec<&str>, String)> = Vec::new();
    for (name, d) in profiles {
        let v = value(&d);
        match groups.iter_mut().find(|(_, g)| *g == v) {
            Some((names, _)) => names.push(name),
            None => groups.push((vec![name], v)),
        }
    }
    groups.iter().map(|(names, v)| format!("{}: {v}", names.join("/"))).collect::<Vec<_>>().join(", ")
}

/// The table, row by row, with units and ranges.
pub fn rows() -> Vec<ProfileRow> {
    let (p, r) = (SensorDefaults::PAPER, SensorDefaults::RIG);
    let sensor = |key, unit, range, paper: String, rig: String| ProfileRow { key, unit, range, values: format!("paper: {paper}, rig: {rig}") };
    let gain = |key, unit, range, value: &dyn Fn(&GainDefaults) -> String| ProfileRow { key, unit, range, values: by_gain_profile(value) };
    vec![
        sensor("sensors.velocity_measured", "", "", p.velocity_measured.to_string(), r.velocity_measured.to_string()),
        sensor("sensors.valve_time_constant_s", "s", "0 to 10", doc_number(p.valve_time_constant_s), doc_number(r.valve_time_constant_s)),
        sensor("sensors.valve_dead_time_s", "s", "0 to 1", doc_number(p.valve_dead_time_s), doc_number(r.valve_dead_time_s)),
        sensor("sensors.adc_bits", "bits", "0 (ideal) or 1 to 24", p.adc_bits.to_string(), r.adc_bits.to_string()),
        sensor("sensors.dac_bits", "bits", "0 (ideal) or 1 to 24", p.dac_bits.to_string(), r.dac_bits.to_string()),
        sensor("sensors.position_noise_m", "m", ">= 0", doc_number(p.position_noise_m), doc_number(r.position_noise_m)),
        sensor("sensors.pressure_noise_pa", "Pa", ">= 0", doc_number(p.pressure_noise_pa), doc_number(r.pressure_noise_pa)),
        sensor("sensors.position_offset_m", "m", "", doc_number(p.position_offset_m), doc_number(r.position_offset_m)),
        sensor("sensors.pressure_offset_pa", "Pa", "", doc_number(p.pressure_offset_pa), doc_number(r.pressure_offset_pa)),
        gain("observer.tau_z_per_s", "1/s", ">= 0", &|d| {
            if d.tau_z_designed { "designed".into() } else { doc_number(d.tau_z_per_s) }
        }),
        gain("observer.friction_bound_n", "N", "> 0", &|d| match d.friction_bound_factor {
            Some(k) => format!("{} × (max F_st + max σ2 alpha1_m_s)", doc_number(k)),
            None => "none".into(),
        }),
        gain("observer.velocity", "", "", &|d| config_word(d.observer_velocity)),
        gain("controller.input_gain", "", "", &|d| config_word(d.input_gain)),
        gain("controller.friction_feedforward", "", "", &|d| d.friction_feedforward.to_string()),
        gain("controller.pneumatic_estimate_weight", "", "0 to 1", &|d| match d.pneumatic_estimate_weight_delayed {
            w if w == 1.0 => "1".into(),
            w => format!("{} with valve lag or dead time, else 1", doc_number(w)),
        }),
        gain("controller.adapt_supply", "", "", &|d| d.adapt_supply.to_string()),
        gain("controller.adapt_mass", "", "", &|d| d.adapt_mass.to_string()),
        gain("controller.adapt_friction", "", "", &|d| d.adapt_friction.to_string()),
        gain("controller.disturbance_compensation", "", "", &|d| {
            if d.disturbance_compensation_with_lugre { "true with kind \"lugre\"".into() } else { "false".into() }
        }),
        gain("estimator.kalman_friction_model", "", "", &|d| d.kalman_friction_model.to_string()),
        gain("estimator.kalman_bristle_state", "", "", &|d| {
            if d.kalman_bristle_state { "true with the friction model".into() } else { "false".into() }
        }),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::default_config_toml;

    /// The line of `key` (set or commented out) in its section of `text`.
    fn toml_line<'a>(text: &'a str, key: &str) -> Option<&'a str> {
        let (section, leaf) = key.rsplit_once('.')?;
        let mut in_section = false;
        for line in text.lines() {
            if line.starts_with('[') {
                in_section = line.split(']').next() == Some(&format!("[{section}"));
                continue;
            }
            let bare = line.trim_start_matches("# ");
            if in_section && bare.starts_with(&format!("{leaf} = ")) {
                return Some(line);
            }
        }
        None
    }

    /// What the docs say after the description: `, UNIT, RANGE; VALUES`.
    fn stated(row: &ProfileRow) -> String {
        let unit_range: String = [row.unit, row.range].iter().filter(|s| !s.is_empty()).map(|s| format!(", {s}")).collect();
        format!("{unit_range}; {}", row.values)
    }

    #[test]
    fn the_default_config_text_states_the_table() {
        for row in rows() {
            let line = toml_line(default_config_toml(), row.key).unwrap_or_else(|| panic!("{} is not in default_config.toml", row.key));
            let comment = line.split_once(" # ").map(|(_, c)| c.trim()).unwrap_or_else(|| panic!("{}: no comment", row.key));
            assert!(comment.ends_with(&stated(&row)), "{}: default_config.toml says `{comment}`, the table `…{}`", row.key, stated(&row));
        }
    }

    #[test]
    fn the_commented_out_sensor_values_are_the_default_profile() {
        let paper = crate::config::Config::default();
        assert_eq!(paper.sensors.profile, SensorProfile::Paper);
        let d = SensorDefaults::of(paper.sensors.profile);
        let numbers = [
            ("sensors.valve_time_constant_s", d.valve_time_constant_s),
            ("sensors.valve_dead_time_s", d.valve_dead_time_s),
            ("sensors.adc_bits", f64::from(d.adc_bits)),
            ("sensors.dac_bits", f64::from(d.dac_bits)),
            ("sensors.position_noise_m", d.position_noise_m),
            ("sensors.pressure_noise_pa", d.pressure_noise_pa),
            ("sensors.position_offset_m", d.position_offset_m),
            ("sensors.pressure_offset_pa", d.pressure_offset_pa),
        ];
        for (key, value) in numbers {
            let line = toml_line(default_config_toml(), key).expect("documented");
            let written = line.trim_start_matches("# ").split_once(" = ").and_then(|(_, v)| v.split_whitespace().next()).expect("a value");
            assert_eq!(written.parse::<f64>().expect("a number"), value, "{key}: `{line}`");
        }
        assert!(toml_line(default_config_toml(), "sensors.velocity_measured").expect("documented").contains(&format!("= {}", d.velocity_measured)));
    }

    #[test]
    fn the_config_docs_state_the_table() {
        for row in rows() {
            let (section, leaf) = row.key.split_once('.').expect("dotted");
            let (file, source) = if section == "sensors" { ("sensors.rs", include_str!("sensors.rs")) } else { ("controller.rs", include_str!("controller.rs")) };
            let lines: Vec<&str> = source.lines().collect();
            let at = lines.iter().position(|l| l.trim().starts_with(&format!("pub {leaf}:"))).unwrap_or_else(|| panic!("{leaf}"));
            let doc = lines[..at].iter().rev().take_while(|l| l.trim().starts_with("///")).map(|l| l.trim().trim_start_matches("/// ")).collect::<Vec<_>>();
            let doc = doc.into_iter().rev().collect::<Vec<_>>().join(" ");
            assert!(doc.ends_with(&format!("{}.", row.values)), "config/{file}, {leaf}: `{doc}` does not end with `{}.`", row.values);
        }
    }

    #[test]
    fn doc_numbers() {
        assert_eq!([doc_number(0.0), doc_number(12.0), doc_number(0.003), doc_number(2e-5), doc_number(0.00116)], ["0", "12", "0.003", "2e-5", "0.00116"]);
    }
}
