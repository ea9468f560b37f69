//! The one rule for a command on its way to a valve: a finite value is clamped to its limits,
//! anything else (NaN, ±inf) becomes the safe value. Each process applies it once, where its
//! value leaves for a valve: the controller in its law (u), the plant simulator and the DAQ
//! board where they apply the valve voltages. So they cannot disagree on what a non-finite
//! command turns into, and it never reaches a valve.

use crate::model::gas::VALVE_NEUTRAL_V;

/// The control law's safe u, V: zero, so both valves sit at [`VALVE_NEUTRAL_V`].
pub const SAFE_U_V: f64 = 0.0;

/// The limits and the safe value of one command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandLimit {
    pub min: f64,
    pub max: f64,
    /// What a non-finite command becomes.
    pub safe: f64,
}

impl CommandLimit {
    /// A valve's input: 0-5 V, neutral (closed) when not finite.
    pub const VALVE_V: CommandLimit = CommandLimit { min: 0.0, max: 5.0, safe: VALVE_NEUTRAL_V };

    /// The control law's u: within ±`limit_v`, [`SAFE_U_V`] when not finite.
    pub fn symmetric(limit_v: f64) -> CommandLimit {
        CommandLimit { min: -limit_v, max: limit_v, safe: SAFE_U_V }
    }

    /// The command clamped to the limits, or `None` if it is not finite (for a caller that
    /// treats the two differently, e.g. quantises only a real command).
    pub fn clamp_finite(&self, value: f64) -> Option<f64> {
        is_finite(value).then(|| value.clamp(self.min, self.max))
    }

    /// The command clamped to the limits, or the safe value if it is not finite.
    pub fn apply(&self, value: f64) -> f64 {
        self.clamp_finite(value).unwrap_or(self.safe)
    }
}

/// Whether a command may be used at all: a finite number.
pub fn is_finite(value: f64) -> bool {
    value.is_finite()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_commands_are_clamped_and_the_rest_is_safe() {
        let valve = CommandLimit::VALVE_V;
        assert_eq!([valve.apply(1.25), valve.apply(-1.0), valve.apply(7.0)], [1.25, 0.0, 5.0]);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(valve.apply(bad), VALVE_NEUTRAL_V, "{bad}");
            assert_eq!(valve.clamp_finite(bad), None, "{bad}");
            assert_eq!(CommandLimit::symmetric(2.5).apply(bad), SAFE_U_V, "{bad}");
        }
        let u = CommandLimit::symmetric(2.0);
        assert_eq!([u.apply(3.0), u.apply(-3.0), u.apply(0.5)], [2.0, -2.0, 0.5]);
        assert_eq!(u.clamp_finite(-3.0), Some(-2.0));
    }
}
