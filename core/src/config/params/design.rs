//! The auto design's inputs and results as plain data: the shape it keeps (validated with the
//! rest of the parameters) and what it chose. The search itself is `crate::design`, a step of its
//! own after validation; its result is serialisable so that a launcher can resolve it once per
//! run and hand every process the same numbers.

use serde::{Deserialize, Serialize};

use super::uncertainty::UncertaintyBox;

/// Shape of the auto design, with its defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AutoShape {
    /// r2 / (M r1), dimensionless.
    pub velocity_ratio: f64,
    /// r3 / r1, dimensionless.
    pub force_ratio: f64,
    /// κ in σ0 τz = κ r1² r2, dimensionless (0: no integral action).
    pub integral_ratio: f64,
    /// Gain margin g the design keeps (B × g and B / g still stable), >= 1 (1: none).
    pub gain_margin: f64,
    /// Delay margin: the loop stays stable with this many more periods of dead time than the
    /// model has (a USB board, a busy PC or a slower valve than the data sheet all add delay).
    pub delay_margin_cycles: usize,
}

/// The rates of the law, 1/s or N/m per unit: what the design chooses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LoopRates {
    /// τ1/θ1, 1/s.
    pub r1_per_s: f64,
    /// τ2/θ2, N s/m.
    pub r2_n_s_per_m: f64,
    /// τ3/θ3, 1/s.
    pub r3_per_s: f64,
    /// Observer gain τz, 1/s (0 for plain MSS).
    pub tau_z_per_s: f64,
}

/// What the auto design chose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AutoDesign {
    pub rates: LoopRates,
    /// The scale ω = τ1/θ1, 1/s.
    pub omega_per_s: f64,
    /// Whether the result is stable with `delay_margin_cycles` (false: no ω in the searched
    /// range is, even without a delay margin).
    pub stable: bool,
    /// The delay margin the design kept: the shape's, or fewer periods when no ω was stable
    /// with it.
    pub delay_margin_cycles: usize,
    /// The part of `[design.uncertainty]` the design is stable over: the whole box, or a smaller
    /// one around the model when no ω holds it all (None: the box was the model alone, or not
    /// even the model is stable and this is the least-unstable ω).
    pub box_held: Option<UncertaintyBox>,
    /// No ω is stable at the stroke ends (x = 0 and x = L, a chamber at its dead volume): the
    /// design is the fastest stable at the interior positions, and `stable` says so for those.
    pub ends_given_up: bool,
}

/// Everything the design step decides, for [`super::Params::with_design`]: the stages read
/// nothing else that is designed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResolvedDesign {
    /// The auto design's result; None when nothing was designed (profile `tuned` or `paper`, or
    /// every rate and τz given explicitly).
    pub auto: Option<AutoDesign>,
    /// The observer gain τz the observer runs, 1/s: the design's, or the configured or profile value.
    pub tau_z_per_s: f64,
}
