//! `[[truth.drift]]`: truth values that change during a simulated run, so that online adaptation
//! can be tested on a supply that sags or friction that grows. Each entry ramps one quantity of
//! the simulated plant linearly from its `[truth]` value to `to`, starting `start_s` into the
//! run and taking `over_s`; the value then stays. The controller never sees these: they are the
//! plant's, like the rest of `[truth]`.
//!
//! ```toml
//! [[truth.drift]]
//! key = "rig.supply_pressure_pa"   # or "rig.mass_kg", "friction.scale"
//! to = 400000.0
//! start_s = 10.0
//! over_s = 30.0
//! ```

use serde::{Deserialize, Serialize};

use crate::config::validate::{finite, non_negative, ParamError};

/// What a drift entry changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DriftKey {
    /// The plant's supply pressure, Pa absolute.
    #[serde(rename = "rig.supply_pressure_pa")]
    SupplyPressurePa,
    /// The plant's moving mass, kg.
    #[serde(rename = "rig.mass_kg")]
    MassKg,
    /// × the plant's F_st and F_cl of both directions (1 = the `[truth]` values).
    #[serde(rename = "friction.scale")]
    FrictionScale,
}

impl DriftKey {
    pub const NAMES: &'static str = "\"rig.supply_pressure_pa\", \"rig.mass_kg\" or \"friction.scale\"";
}

/// One `[[truth.drift]]` entry as written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriftConfig {
    pub key: DriftKey,
    /// The value at the end of the ramp (Pa, kg, or the friction scale).
    pub to: f64,
    /// When the ramp starts, s into the run (default 0).
    #[serde(default)]
    pub start_s: f64,
    /// How long the ramp takes, s (0: a step at `start_s`).
    pub over_s: f64,
}

/// A validated drift: the value of `key` at time t is `from` + (to - from) · clamp((t - start) / over, 0, 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drift {
    pub key: DriftKey,
    pub from: f64,
    pub to: f64,
    pub start_s: f64,
    pub over_s: f64,
}

impl Drift {
    /// `from`: the `[truth]` value of the key (for the friction scale, 1). `atmosphere_pa`: a
    /// supply must stay above it.
    pub fn new(index: usize, c: &DriftConfig, from: f64, atmosphere_pa: f64) -> Result<Drift, ParamError> {
        let key = |name: &str| format!("truth.drift[{index}].{name}");
        let to = finite(&key("to"), c.to)?;
        let lowest = match c.key {
            DriftKey::SupplyPressurePa => atmosphere_pa,
            DriftKey::MassKg | DriftKey::FrictionScale => 0.0,
        };
        if to <= lowest {
            return Err(ParamError::new(&key("to"), to, format!("must be > {lowest} for this key")));
        }
        Ok(Drift { key: c.key, from, to, start_s: non_negative(&key("start_s"), c.start_s)?, over_s: non_negative(&key("over_s"), c.over_s)? })
    }

    /// The value at `t_s` into the run.
    pub fn value_at(&self, t_s: f64) -> f64 {
        let progress = if self.over_s > 0.0 { ((t_s - self.start_s) / self.over_s).clamp(0.0, 1.0) } else if t_s >= self.start_s { 1.0 } else { 0.0 };
        self.from + (self.to - self.from) * progress
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_holds_before_and_after() {
        let c = DriftConfig { key: DriftKey::SupplyPressurePa, to: 4e5, start_s: 10.0, over_s: 20.0 };
        let d = Drift::new(0, &c, 6e5, 1e5).expect("valid");
        assert_eq!((d.value_at(0.0), d.value_at(10.0), d.value_at(20.0), d.value_at(30.0), d.value_at(99.0)), (6e5, 6e5, 5e5, 4e5, 4e5));
        let step = Drift::new(0, &DriftConfig { over_s: 0.0, ..c }, 6e5, 1e5).expect("valid");
        assert_eq!((step.value_at(9.99), step.value_at(10.0)), (6e5, 4e5));
    }

    #[test]
    fn bad_values_name_their_key() {
        let c = DriftConfig { key: DriftKey::SupplyPressurePa, to: 0.9e5, start_s: 0.0, over_s: 1.0 };
        let e = Drift::new(2, &c, 5e5, 1e5).expect_err("below the atmosphere");
        assert!(e.to_string().contains("truth.drift[2].to"), "{e}");
        let e = Drift::new(0, &DriftConfig { key: DriftKey::FrictionScale, to: 1.5, start_s: 0.0, over_s: -1.0 }, 1.0, 1e5).expect_err("negative");
        assert!(e.to_string().contains("truth.drift[0].over_s"), "{e}");
    }
}
