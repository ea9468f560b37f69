//! Friction identification from a run: the static map (per constant-velocity segment), a
//! Levenberg-Marquardt fit of each direction's Stribeck curve, σ0 from the presliding phase.
//! Pure functions of the samples: the log reading, the experiment and the output file are the
//! services' business.
//!
//! Only steady slides count for the static map: on the rig stand-in under plain MSS the piston
//! sticks and slips below ≈ 0.1 m/s, so F_st, v_s and n are then not determined and keep their
//! configured values, flagged as such. Its loop is a spring of K_eff = r1 r2 r3 / (r3 + r1 +
//! r2/M) ≈ 0.9 kN/m in a creep (the law takes the friction-balancing force for acceleration),
//! while sliding steadily against the falling Stribeck curve needs K > (|F'(v)| - D) σ0 v / F(v),
//! 4-12 kN/m between 10 and 30 mm/s; below 5 mm/s the sensors' noise and steps keep the piston
//! dithering faster than it creeps, which relaxes the bristles (a 3 mm/s creep's mean friction
//! is less than half the static curve's) by a motion below the position ADC's step, so even a
//! slow segment that looks steady is not a point of the curve (README, "Identifying your
//! cylinder's friction"; `core/tests/friction_identification.rs`).
//!
//! σ1 (the bristle damping) is not identified: on the rig stand-in its force in presliding is
//! σ1 ẇ ≈ 0.3 N s/m · 1 mm/s ≈ 0.4 mN, far below the pressure sensors' resolution (≈ 0.1 N), so
//! the result keeps the configured value and says so.

/// The experiment's reference is a trajectory; its path here is where the identification reads it.
pub use crate::trajectory::friction_experiment;

pub mod presliding;
mod sample;
pub mod segments;
pub mod stribeck_fit;

use thiserror::Error;

use crate::config::{FrictionConfig, LugreSetConfig};
use crate::model::friction::LugreModel;
pub use self::sample::{IdentSample, PistonForce};
pub use segments::FrictionPoint;
pub use stribeck_fit::{Estimate, StribeckFit};

#[derive(Debug, Clone, PartialEq, Error)]
pub enum IdentifyError {
    #[error("cannot fit the {direction} direction: {why}")]
    Direction { direction: &'static str, why: String },
    #[error("no presliding phase (a continuous reference motion of at most ±5 mm for at least 2 s), so σ0 cannot be identified")]
    NoPresliding,
}

/// The result: both directions' static parameters, σ0, and the points they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionIdentification {
    pub extend: StribeckFit,
    pub retract: StribeckFit,
    pub sigma0_n_per_m: Estimate,
    pub points: Vec<FrictionPoint>,
}

/// Identifies the friction from the samples of one or more runs; what the data do not
/// determine keeps `current`'s value (flagged) (concatenated; each run's
/// segments are found on their own as long as the reference changes between runs).
pub fn identify_friction(samples: &[IdentSample], piston: &PistonForce, current: &LugreModel) -> Result<FrictionIdentification, IdentifyError> {
    let points = segments::friction_points(samples, piston);
    let side = |direction: &'static str, extend: bool| {
        let mine: Vec<FrictionPoint> = points.iter().filter(|p| p.is_steady() && (p.velocity_m_s > 0.0) == extend).copied().collect();
        stribeck_fit::fit_stribeck(&mine, if extend { &current.extend } else { &current.retract }).map_err(|why| IdentifyError::Direction { direction, why })
    };
    let extend = side("extend", true)?;
    let retract = side("retract", false)?;
    let sigma0_n_per_m = presliding::bristle_stiffness(samples, piston).ok_or(IdentifyError::NoPresliding)?;
    Ok(FrictionIdentification { extend, retract, sigma0_n_per_m, points })
}

impl FrictionIdentification {
    /// The `[friction]` section: the identified values, σ1 kept from `current`.
    pub fn to_config(&self, current: &FrictionConfig) -> FrictionConfig {
        let set = |f: &StribeckFit| LugreSetConfig {
            static_force_n: f.static_force_n.value,
            coulomb_force_n: f.coulomb_force_n.value,
            stribeck_velocity_m_s: f.stribeck_velocity_m_s.value,
            stribeck_exponent: f.stribeck_exponent.value,
            viscous_n_s_per_m: f.viscous_n_s_per_m.value,
        };
        FrictionConfig {
            sigma0_n_per_m: self.sigma0_n_per_m.value,
            sigma1_n_s_per_m: current.sigma1_n_s_per_m,
            extend: set(&self.extend),
            retract: set(&self.retract),
        }
    }
}
