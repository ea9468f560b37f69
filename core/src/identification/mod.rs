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
pub use crate::trajectory::{breakaway_plan, friction_experiment};
pub mod breakaway;
pub mod cycle;
pub mod joint_fit;

pub mod presliding;
mod sample;
pub mod segments;
pub mod stribeck_fit;

use thiserror::Error;

use crate::config::{FrictionConfig, LugreSetConfig};
use crate::model::friction::{LugreModel, LugreSet};
pub use self::sample::{IdentSample, PistonForce};
pub use breakaway::BreakawayTest;
pub use segments::FrictionPoint;
pub use stribeck_fit::{Estimate, StribeckFit};

#[derive(Debug, Clone, PartialEq, Error)]
pub enum IdentifyError {
    #[error("cannot fit the {direction} direction: {why}")]
    Direction { direction: &'static str, why: String },
    #[error("no force-controlled break-away tests (ramps of F_d logged by the force loop), so F_st, v_s, n and σ0 cannot be identified")]
    NoBreakaway,
    #[error("too little presliding creep below 0.3 F_st on the slow break-away ramps (<= 4.5 N/s), so σ0 cannot be identified")]
    NoPresliding,
}

/// The result: both directions' static parameters, σ0, and the points and tests they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionIdentification {
    pub extend: StribeckFit,
    pub retract: StribeckFit,
    pub sigma0_n_per_m: Estimate,
    pub points: Vec<FrictionPoint>,
    pub tests: Vec<BreakawayTest>,
    /// The fitted model's break-away of each test (the simulation with the identified set), N.
    pub fitted_breakaways_n: Vec<Option<f64>>,
    /// Tests the fit left out, each with why.
    pub rejected: Vec<String>,
}

/// Rounds of σ0 from the creep and the joint fit (σ0 needs F_st, the fit needs σ0).
const ROUNDS: usize = 2;

/// Identifies the friction from the samples of one or more runs (concatenated; each run's
/// segments and tests are found on their own as long as the reference changes between runs).
/// Per direction: F_cl and σ2 first from the steady points alone (the start), then σ0 from the
/// creep and the joint fit of the steady points and the break-away forces, in turn.
pub fn identify_friction(samples: &[IdentSample], piston: &PistonForce, current: &LugreModel) -> Result<FrictionIdentification, IdentifyError> {
    let points = segments::friction_points(samples, piston);
    let tests = breakaway::breakaway_tests(samples, piston);
    if tests.is_empty() {
        return Err(IdentifyError::NoBreakaway);
    }
    let rejected: Vec<String> = tests.iter().filter_map(BreakawayTest::rejection).collect();
    let usable: Vec<&BreakawayTest> = tests.iter().filter(|t| t.rejection().is_none()).collect();
    let steady = |extend: bool| -> Vec<FrictionPoint> { points.iter().filter(|p| p.is_steady() && (p.velocity_m_s > 0.0) == extend).copied().collect() };
    let mine = |extend: bool| -> Vec<&BreakawayTest> { usable.iter().filter(|t| (t.sign > 0.0) == extend).copied().collect() };
    let side = |direction: &'static str, extend: bool| -> Result<(Vec<FrictionPoint>, LugreSet), IdentifyError> {
        let pts = steady(extend);
        let configured = if extend { &current.extend } else { &current.retract };
        let linear = stribeck_fit::fit_linear(&pts, configured).map_err(|why| IdentifyError::Direction { direction, why })?;
        let highest = mine(extend).iter().filter_map(|t| t.breakaway_n).fold(0.0f64, f64::max);
        let start = LugreSet {
            coulomb_force_n: linear.coulomb_force_n.value,
            viscous_n_s_per_m: linear.viscous_n_s_per_m.value,
            static_force_n: if highest > 0.0 { highest } else { configured.static_force_n },
            ..*configured
        };
        Ok((pts, start))
    };
    let (ext_points, mut ext) = side("extend", true)?;
    let (ret_points, mut ret) = side("retract", false)?;
    let (ext_tests, ret_tests) = (mine(true), mine(false));
    let mut fits = None;
    let mut sigma0 = None;
    for round in 0..ROUNDS {
        let s0 = presliding::bristle_stiffness(&usable, |sign| if sign > 0.0 { ext.static_force_n } else { ret.static_force_n }).ok_or(IdentifyError::NoPresliding)?;
        let fit = |direction: &'static str, pts: &[FrictionPoint], tests: &[&BreakawayTest], start: &LugreSet| {
            joint_fit::fit_joint(pts, tests, start, round == 0, s0.value, current.sigma1_n_s_per_m, piston.mass_kg).map_err(|why| IdentifyError::Direction { direction, why })
        };
        let e = fit("extend", &ext_points, &ext_tests, &ext)?;
        let r = fit("retract", &ret_points, &ret_tests, &ret)?;
        (ext, ret) = (e.set(), r.set());
        fits = Some((e, r));
        sigma0 = Some(s0);
    }
    let ((extend, retract), sigma0_n_per_m) = fits.zip(sigma0).ok_or(IdentifyError::NoBreakaway)?;
    let fitted_breakaways_n = tests
        .iter()
        .map(|t| breakaway::simulated_breakaway_n(t, &if t.sign > 0.0 { extend.set() } else { retract.set() }, sigma0_n_per_m.value, current.sigma1_n_s_per_m, piston.mass_kg))
        .collect();
    Ok(FrictionIdentification { extend, retract, sigma0_n_per_m, points, tests, fitted_breakaways_n, rejected })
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
