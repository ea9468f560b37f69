//! Values that are valid but unlikely for a real cylinder: a stroke in millimetres typed as
//! metres, a temperature in °C typed as kelvin, the two areas swapped. `Params::new` accepts
//! them (a user may mean them); `config check` and `up` print these warnings so a slip is seen
//! before it reaches a valve.

use crate::config::{Config, RigConfig};

/// One implausible value: the key, the value and why it looks wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct Implausible {
    pub key: &'static str,
    pub value: f64,
    pub why: String,
}

impl std::fmt::Display for Implausible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} = {}: {}", self.key, self.value, self.why)
    }
}

/// A range outside which a value is implausible, and what it probably is instead.
struct Range {
    key: &'static str,
    value: fn(&RigConfig) -> f64,
    lo: f64,
    hi: f64,
    unit: &'static str,
    hint: &'static str,
}

fn ranges() -> [Range; 6] {
    [
        Range {
            key: "rig.stroke_m",
            value: |r| r.stroke_m,
            lo: 0.005,
            hi: 3.0,
            unit: "m",
            hint: "a stroke in millimetres typed as metres?",
        },
        Range {
            key: "rig.mass_kg",
            value: |r| r.mass_kg,
            lo: 0.01,
            hi: 500.0,
            unit: "kg",
            hint: "grams typed as kilograms?",
        },
        Range {
            key: "rig.temperature_k",
            value: |r| r.temperature_k,
            lo: 200.0,
            hi: 400.0,
            unit: "K",
            hint: "degrees Celsius typed as kelvin?",
        },
        Range {
            key: "rig.supply_pressure_pa",
            value: |r| r.supply_pressure_pa,
            lo: 1.5e5,
            hi: 1.2e6,
            unit: "Pa absolute",
            hint: "bar or MPa typed as pascals, or a gauge value?",
        },
        Range {
            key: "rig.atmosphere_pa",
            value: |r| r.atmosphere_pa,
            lo: 7.0e4,
            hi: 1.1e5,
            unit: "Pa absolute",
            hint: "bar or kPa typed as pascals?",
        },
        Range {
            key: "rig.area1_m2",
            value: |r| r.area1_m2,
            lo: 1.0e-5,
            hi: 0.05,
            unit: "m²",
            hint: "mm² or cm² typed as m²?",
        },
    ]
}

/// Every implausible value of the model (`[rig]`); empty for the defaults.
pub fn implausible(config: &Config) -> Vec<Implausible> {
    let mut found: Vec<Implausible> = ranges()
        .iter()
        .filter_map(|range| {
            let value = (range.value)(&config.rig);
            (value < range.lo || value > range.hi).then(|| Implausible {
                key: range.key,
                value,
                why: format!(
                    "outside {} to {} {} for a pneumatic cylinder ({})",
                    range.lo, range.hi, range.unit, range.hint
                ),
            })
        })
        .collect();
    let r = &config.rig;
    if r.area2_m2 >= r.area1_m2 {
        found.push(Implausible {
            key: "rig.area2_m2",
            value: r.area2_m2,
            why: format!(
                "not below rig.area1_m2 = {}: the rod side's annulus is the cap side's area less the rod's (the two swapped?)",
                r.area1_m2
            ),
        });
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_plausible() {
        assert_eq!(implausible(&Config::default()), vec![]);
    }

    #[test]
    fn slips_of_unit_and_swapped_areas_are_named() {
        let mut c = Config::default();
        c.rig.stroke_m = 300.0;
        c.rig.temperature_k = 22.0;
        c.rig.area2_m2 = 6.0e-4;
        let keys: Vec<&str> = implausible(&c).iter().map(|i| i.key).collect();
        assert_eq!(keys, ["rig.stroke_m", "rig.temperature_k", "rig.area2_m2"]);
        let text = implausible(&c)[1].to_string();
        assert!(
            text.starts_with("rig.temperature_k = 22: outside 200 to 400 K") && text.contains("Celsius"),
            "{text}"
        );
    }
}
