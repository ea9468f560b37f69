//! The uncertainty box the `auto` design holds (`[design.uncertainty]`): ranges of the supply
//! pressure, moving mass, friction, valve lag and dead time around the model, and the plants at
//! its vertices and inside it that the design checks.

use crate::config::{UncertaintyConfig, DEFAULT_SUPPLY_RANGE_PA};
use crate::config::validate::{within, within_u32, ParamError};

/// One plant of the box, as the model's values changed by these.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantVariant {
    /// Supply pressure, Pa absolute.
    pub supply_pa: f64,
    /// × the model's mass.
    pub mass_scale: f64,
    /// × the model's F_st and F_cl.
    pub friction_scale: f64,
    /// × the model's valve time constant.
    pub valve_lag_scale: f64,
    /// Periods of dead time beyond the model's.
    pub extra_dead_time_periods: usize,
}

impl std::fmt::Display for PlantVariant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "supply {:.2} bar abs, mass x{:.3}, friction x{:.3}, valve lag x{:.3}, +{} period(s) dead time",
            self.supply_pa / 1e5,
            self.mass_scale,
            self.friction_scale,
            self.valve_lag_scale,
            self.extra_dead_time_periods
        )
    }
}

/// The box, validated: every range contains the model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UncertaintyBox {
    /// The model's supply pressure, Pa absolute (the box's centre for the supply).
    pub model_supply_pa: f64,
    pub supply_pa: [f64; 2],
    pub mass_scale: [f64; 2],
    pub friction_scale: [f64; 2],
    pub valve_lag_scale: [f64; 2],
    pub extra_dead_time_periods: usize,
}

/// One range of the box, by its config name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    Supply,
    Mass,
    Friction,
    ValveLag,
    DeadTime,
}

impl Range {
    pub const ALL: [Range; 5] = [Range::Supply, Range::Mass, Range::Friction, Range::ValveLag, Range::DeadTime];

    pub fn name(self) -> &'static str {
        match self {
            Range::Supply => "supply pressure",
            Range::Mass => "mass",
            Range::Friction => "friction",
            Range::ValveLag => "valve lag",
            Range::DeadTime => "extra dead time",
        }
    }
}

impl UncertaintyBox {
    /// Checks `c` against the model's supply `model_supply_pa` and atmosphere `atmosphere_pa`;
    /// `ideal_valves`: the model's valves have no lag and no dead time (the extra dead time's
    /// default is then 0).
    pub fn new(c: &UncertaintyConfig, model_supply_pa: f64, atmosphere_pa: f64, ideal_valves: bool) -> Result<UncertaintyBox, ParamError> {
        let key = |leaf: &str| format!("design.uncertainty.{leaf}");
        let supply_min = c.supply_pressure_min_pa.unwrap_or(DEFAULT_SUPPLY_RANGE_PA[0].min(model_supply_pa));
        let supply_max = c.supply_pressure_max_pa.unwrap_or(DEFAULT_SUPPLY_RANGE_PA[1].max(model_supply_pa));
        if !(supply_min.is_finite() && supply_min > atmosphere_pa && supply_min <= model_supply_pa) {
            return Err(ParamError::new(
                &key("supply_pressure_min_pa"),
                supply_min,
                format!("must be > rig.atmosphere_pa ({atmosphere_pa}) and <= rig.supply_pressure_pa ({model_supply_pa}): the box must contain the model"),
            ));
        }
        if !(supply_max.is_finite() && supply_max >= model_supply_pa && supply_max <= 1e8) {
            return Err(ParamError::new(
                &key("supply_pressure_max_pa"),
                supply_max,
                format!("must be >= rig.supply_pressure_pa ({model_supply_pa}) and <= 1e8: the box must contain the model"),
            ));
        }
        let lower = |leaf: &str, v: f64, lo: f64| within(&key(leaf), v, lo, 1.0);
        let upper = |leaf: &str, v: f64, hi: f64| within(&key(leaf), v, 1.0, hi);
        Ok(UncertaintyBox {
            model_supply_pa,
            supply_pa: [supply_min, supply_max],
            mass_scale: [lower("mass_scale_min", c.mass_scale_min, 0.01)?, upper("mass_scale_max", c.mass_scale_max, 1000.0)?],
            friction_scale: [lower("friction_scale_min", c.friction_scale_min, 0.01)?, upper("friction_scale_max", c.friction_scale_max, 100.0)?],
            valve_lag_scale: [lower("valve_lag_scale_min", c.valve_lag_scale_min, 0.0)?, upper("valve_lag_scale_max", c.valve_lag_scale_max, 100.0)?],
            extra_dead_time_periods: within_u32(&key("extra_dead_time_periods"), c.extra_dead_time_periods.unwrap_or(if ideal_valves { 0 } else { 1 }), 0, 10)? as usize,
        })
    }

    /// The model itself.
    pub fn model(&self) -> PlantVariant {
        PlantVariant { supply_pa: self.model_supply_pa, mass_scale: 1.0, friction_scale: 1.0, valve_lag_scale: 1.0, extra_dead_time_periods: 0 }
    }

    /// Whether the box is the model alone.
    pub fn is_model_only(&self) -> bool {
        self.vertices().iter().all(|v| *v == self.model())
    }

    /// Every vertex (2^5 at most; a range that is one value gives one), then two interior
    /// plants: the model and the box's centre (every range at its geometric middle, the most
    /// dead time).
    pub fn plants(&self) -> Vec<PlantVariant> {
        let mut out = self.vertices();
        let mid = |[lo, hi]: [f64; 2]| (lo.max(1e-9) * hi).sqrt();
        let m = self.model();
        let interior = [
            m,
            PlantVariant {
                supply_pa: mid(self.supply_pa),
                mass_scale: mid(self.mass_scale),
                friction_scale: mid(self.friction_scale),
                valve_lag_scale: mid(self.valve_lag_scale),
                extra_dead_time_periods: self.extra_dead_time_periods,
            },
        ];
        for p in interior {
            if !out.contains(&p) {
                out.push(p);
            }
        }
        out
    }

    /// The box's vertices, without repeats.
    pub fn vertices(&self) -> Vec<PlantVariant> {
        let mut out: Vec<PlantVariant> = Vec::new();
        for bits in 0..32u32 {
            let pick = |i: u32, r: [f64; 2]| r[((bits >> i) & 1) as usize];
            let v = PlantVariant {
                supply_pa: pick(0, self.supply_pa),
                mass_scale: pick(1, self.mass_scale),
                friction_scale: pick(2, self.friction_scale),
                valve_lag_scale: pick(3, self.valve_lag_scale),
                extra_dead_time_periods: if (bits >> 4) & 1 == 1 { self.extra_dead_time_periods } else { 0 },
            };
            if !out.contains(&v) {
                out.push(v);
            }
        }
        out
    }

    /// The box shrunk towards the model: each range's ends moved to the model by the fraction
    /// `1 - t` in log scale (t = 1: the box, t = 0: the model); the dead time rounded down.
    pub fn shrunk(&self, t: f64) -> UncertaintyBox {
        let toward = |v: f64, centre: f64| if v <= 0.0 { centre + (v - centre) * t } else { centre * (v / centre).powf(t) };
        let range = |[lo, hi]: [f64; 2], centre: f64| [toward(lo, centre), toward(hi, centre)];
        UncertaintyBox {
            model_supply_pa: self.model_supply_pa,
            supply_pa: range(self.supply_pa, self.model_supply_pa),
            mass_scale: range(self.mass_scale, 1.0),
            friction_scale: range(self.friction_scale, 1.0),
            valve_lag_scale: range(self.valve_lag_scale, 1.0),
            extra_dead_time_periods: (self.extra_dead_time_periods as f64 * t + 1e-9).floor() as usize,
        }
    }

    /// This box with the range `r` set to `value` (as [`UncertaintyBox::range`] gives it).
    pub fn with_range(&self, r: Range, [lo, hi]: [f64; 2]) -> UncertaintyBox {
        let mut b = *self;
        match r {
            Range::Supply => b.supply_pa = [lo, hi],
            Range::Mass => b.mass_scale = [lo, hi],
            Range::Friction => b.friction_scale = [lo, hi],
            Range::ValveLag => b.valve_lag_scale = [lo, hi],
            Range::DeadTime => b.extra_dead_time_periods = hi.round() as usize,
        }
        b
    }

    /// The range `r` as (low, high) in its own units (supply in Pa, the others as scales or periods).
    pub fn range(&self, r: Range) -> [f64; 2] {
        match r {
            Range::Supply => self.supply_pa,
            Range::Mass => self.mass_scale,
            Range::Friction => self.friction_scale,
            Range::ValveLag => self.valve_lag_scale,
            Range::DeadTime => [0.0, self.extra_dead_time_periods as f64],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::config::params::Params;

    fn default_box() -> UncertaintyBox {
        UncertaintyBox::new(&UncertaintyConfig::default(), 5e5, 1e5, false).expect("valid")
    }

    #[test]
    fn the_default_box_is_the_documented_one_with_32_vertices() {
        let b = default_box();
        assert_eq!(b.supply_pa, [3e5, 8e5]);
        assert_eq!((b.mass_scale, b.friction_scale, b.valve_lag_scale, b.extra_dead_time_periods), ([0.5, 10.0], [0.5, 2.0], [0.5, 2.0], 1));
        assert_eq!(b.vertices().len(), 32);
        assert!(b.plants().len() > 32);
        assert!(!b.is_model_only());
        // A supply outside the default range widens it to contain the model.
        let high = UncertaintyBox::new(&UncertaintyConfig::default(), 9e5, 1e5, false).expect("valid");
        assert_eq!(high.supply_pa, [3e5, 9e5]);
    }

    #[test]
    fn shrinking_goes_to_the_model() {
        let b = default_box();
        let model = b.shrunk(0.0);
        assert!(model.is_model_only(), "{model:?}");
        assert_eq!(model.vertices(), vec![b.model()]);
        let half = b.shrunk(0.5);
        assert!((half.mass_scale[1] - 10f64.sqrt()).abs() < 1e-12);
        assert!((half.supply_pa[1] - (5e5f64 * 8e5).sqrt()).abs() < 1e-6);
        assert_eq!(half.extra_dead_time_periods, 0);
        assert_eq!(b.shrunk(1.0), b);
    }

    #[test]
    fn a_box_without_the_model_is_an_error_naming_the_key() {
        type Case = (&'static str, fn(&mut Config), &'static str);
        let cases: [Case; 6] = [
            ("supply above the model", |c| c.design.uncertainty.supply_pressure_min_pa = Some(6e5), "design.uncertainty.supply_pressure_min_pa"),
            ("supply max below", |c| c.design.uncertainty.supply_pressure_max_pa = Some(4e5), "design.uncertainty.supply_pressure_max_pa"),
            ("mass min above 1", |c| c.design.uncertainty.mass_scale_min = 1.5, "design.uncertainty.mass_scale_min"),
            ("mass max below 1", |c| c.design.uncertainty.mass_scale_max = 0.9, "design.uncertainty.mass_scale_max"),
            ("friction", |c| c.design.uncertainty.friction_scale_max = f64::NAN, "design.uncertainty.friction_scale_max"),
            ("dead time", |c| c.design.uncertainty.extra_dead_time_periods = Some(11), "design.uncertainty.extra_dead_time_periods"),
        ];
        for (what, edit, key) in cases {
            let mut c = Config::default();
            c.controller.profile = crate::config::GainProfile::Tuned;
            edit(&mut c);
            let e = Params::new(&c).expect_err(what);
            assert_eq!(e.key, key, "{what}: {e}");
        }
        let mut c = Config::default();
        c.controller.profile = crate::config::GainProfile::Tuned;
        c.design.uncertainty.supply_pressure_min_pa = Some(6e5);
        let e = Params::new(&c).expect_err("outside").to_string();
        assert!(e.contains("must contain the model") && e.contains("600000"), "{e}");
    }
}
