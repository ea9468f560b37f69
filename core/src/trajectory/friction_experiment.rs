//! The friction identification experiment as one reference: a hold at X0, then for each speed
//! a few back-and-forth trapezoid cycles (constant-velocity passes in both directions), then,
//! if rates are given, a move to the middle of X0..X1 and the force-controlled break-away ramps
//! ([`BreakawayPlan`]; the law runs its force loop there, `force_loop`).
//!
//! Spec: `friction:X0,X1,PASSES@V1,V2,...[/F_MAX@R1,R2,...]`. Each speed's travel is as long as
//! it takes to cruise for [`CRUISE_TARGET_S`], at most X1 - X0, so slow passes do not take
//! minutes each. Stage 1 of `experiment friction` is the fast passes (plain MSS) and the ramps;
//! stage 2 is passes only, under MSS + LuGre with stage 1's friction in the model.

use crate::trajectory::breakaway_plan::{BreakawayPlan, ForceTest, PlanPhase};
use crate::trajectory::reference::{ReferenceSample, TrajectoryBounds};
use crate::trajectory::step::Move;
use crate::trajectory::trapezoid::Trapezoid;

/// Hold at X0 before the first pass (the cylinder gets there from wherever it is), s.
pub const INITIAL_HOLD_S: f64 = 2.0;
/// Wanted cruise time of one pass, s.
pub const CRUISE_TARGET_S: f64 = 1.5;
/// Dwell at each end of a pass, s.
pub const PASS_DWELL_S: f64 = 0.3;
/// Time the position loop takes to bring the piston from X0 to the break-away tests' centre, s.
pub const MOVE_TO_CENTRE_S: f64 = 2.0;
/// Hold at the end, s.
pub const FINAL_HOLD_S: f64 = 1.0;

/// Which run of the experiment a controller is set up for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExperimentStage {
    /// Fast passes and break-away ramps: plain MSS (the measured force is the friction's).
    PassesAndRamps,
    /// Compensated passes: MSS + LuGre with the stage-1 friction in `[friction]`.
    CompensatedPasses,
}

/// The experiment's controller, set on `config`. Stage 1: plain MSS on the auto design without
/// its delay margin (with the margin the loop is too soft to follow the fast passes steadily).
/// Stage 2: MSS + LuGre on the configured design (delay margin kept): with a roughly right
/// friction model it slides steadily on the falling Stribeck branch, where plain MSS cannot.
/// Both keep the friction's scale fixed (`controller.adapt_friction = false`).
pub fn experiment_controller(config: &mut crate::config::Config, stage: ExperimentStage) {
    // The passes measure the friction against the configured map: a scale estimated online
    // would move the map under the measurement.
    config.controller.adapt_friction = Some(false);
    match stage {
        ExperimentStage::PassesAndRamps => {
            config.controller.kind = crate::config::ControllerKind::Mss;
            config.controller.auto_delay_margin_cycles = 0;
            // The fastest loop the model allows, without a delay margin: no uncertainty box either.
            config.design.uncertainty = crate::config::UncertaintyConfig::model_only(config.rig.supply_pressure_pa);
        }
        ExperimentStage::CompensatedPasses => config.controller.kind = crate::config::ControllerKind::Lugre,
    }
}

fn log_spaced(lo: f64, hi: f64, n: i32) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let v = lo * (hi / lo).powf(f64::from(i) / f64::from(n - 1));
            let scale = 10f64.powi(2 - v.log10().floor() as i32);
            (v * scale).round() / scale
        })
        .collect()
}

/// Stage 1's passes: 5 log-spaced from 0.1 to 0.4 m/s, rounded to 3 significant digits (slower
/// passes read below the static curve under plain MSS: no usable point of it).
pub fn default_speeds_m_s() -> Vec<f64> {
    log_spaced(0.1, 0.4, 5)
}

/// Stage 2's passes: 8 log-spaced from 18 to 300 mm/s.
pub fn compensated_speeds_m_s() -> Vec<f64> {
    log_spaced(0.018, 0.3, 8)
}

#[derive(Debug, Clone, PartialEq)]
pub struct FrictionExperiment {
    pub from_m: f64,
    pub to_m: f64,
    /// Back-and-forth cycles per speed (each gives one pass in each direction).
    pub passes: u32,
    pub speeds_m_s: Vec<f64>,
    /// The break-away ramps after the passes, if any.
    pub ramps: Option<BreakawayPlan>,
    /// One trapezoid per speed, validated.
    legs: Vec<Trapezoid>,
}

impl FrictionExperiment {
    pub fn new(from_m: f64, to_m: f64, passes: u32, speeds_m_s: Vec<f64>, ramps: Option<(f64, Vec<f64>)>) -> Result<FrictionExperiment, String> {
        if passes == 0 {
            return Err("PASSES = 0: at least one pass per speed".into());
        }
        if speeds_m_s.is_empty() {
            return Err("no speeds after `@`".into());
        }
        let max_travel = to_m - from_m;
        let legs = speeds_m_s
            .iter()
            .map(|&v| {
                let probe = Trapezoid { from_m, to_m, speed_m_s: v.abs(), dwell_s: PASS_DWELL_S };
                let travel = (v.abs() * (CRUISE_TARGET_S + probe.corner_s())).min(max_travel.abs());
                Trapezoid::new(from_m, from_m + max_travel.signum() * travel, v, PASS_DWELL_S).map_err(|e| format!("speed {v} m/s: {e}"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let ramps = ramps.map(|(bound, rates)| BreakawayPlan::new(0.5 * (from_m + to_m), bound, rates)).transpose()?;
        Ok(FrictionExperiment { from_m, to_m, passes, speeds_m_s, ramps, legs })
    }

    fn leg_s(&self, leg: &Trapezoid) -> f64 {
        leg.period_s() * f64::from(self.passes)
    }

    /// Where the passes end, s.
    pub fn passes_end_s(&self) -> f64 {
        INITIAL_HOLD_S + self.legs.iter().map(|l| self.leg_s(l)).sum::<f64>()
    }

    /// Where the break-away plan's t = 0 lies, s.
    fn ramps_start_s(&self) -> f64 {
        self.passes_end_s() + MOVE_TO_CENTRE_S
    }

    /// The whole experiment, s.
    pub fn duration_s(&self) -> f64 {
        match &self.ramps {
            Some(plan) => self.ramps_start_s() + plan.duration_s(),
            None => self.passes_end_s() + FINAL_HOLD_S,
        }
    }

    /// The break-away test running at `t_s`, if any.
    pub fn force_test_at(&self, t_s: f64) -> Option<ForceTest> {
        let plan = self.ramps.as_ref()?;
        match plan.phase(t_s - self.ramps_start_s()) {
            PlanPhase::Test(test) if t_s >= self.ramps_start_s() => Some(test),
            _ => None,
        }
    }

    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        let hold = ReferenceSample { x_m: self.from_m, ..Default::default() };
        let mut t = t_s - INITIAL_HOLD_S;
        if t < 0.0 {
            return hold;
        }
        for leg in &self.legs {
            let d = self.leg_s(leg);
            if t < d {
                return leg.sample(t);
            }
            t -= d;
        }
        let Some(plan) = &self.ramps else { return hold };
        if t < MOVE_TO_CENTRE_S {
            return Move { from_m: self.from_m, target_m: plan.centre_m, ramp_s: MOVE_TO_CENTRE_S }.sample(t);
        }
        ReferenceSample { x_m: plan.centre_m, ..Default::default() }
    }

    pub fn bounds(&self) -> TrajectoryBounds {
        let start = match &self.ramps {
            Some(plan) => Move { from_m: self.from_m, target_m: plan.centre_m, ramp_s: MOVE_TO_CENTRE_S }.bounds(),
            None => TrajectoryBounds::default(),
        };
        self.legs.iter().map(Trapezoid::bounds).fold(start, |b, l| TrajectoryBounds {
            max_v_m_s: b.max_v_m_s.max(l.max_v_m_s),
            max_a_m_s2: b.max_a_m_s2.max(l.max_a_m_s2),
            max_j_m_s3: b.max_j_m_s3.max(l.max_j_m_s3),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_speeds_span_the_fast_passes_and_the_compensated_ones() {
        let v = default_speeds_m_s();
        assert_eq!((v.len(), v[0], v[4]), (5, 0.1, 0.4));
        let c = compensated_speeds_m_s();
        assert_eq!((c.len(), c[0], c[7]), (8, 0.018, 0.3));
        assert!(c.windows(2).all(|w| w[1] > w[0] * 1.4 && w[1] < w[0] * 1.6), "{c:?}");
    }

    #[test]
    fn it_holds_passes_then_moves_to_the_centre_for_the_ramps() {
        let e = FrictionExperiment::new(0.05, 0.25, 2, vec![0.01, 0.2], Some((45.0, vec![8.0]))).expect("valid");
        assert_eq!(e.sample(1.0).x_m, 0.05);
        let slow = &e.legs[0];
        assert!((slow.to_m - 0.05 - 0.01 * (CRUISE_TARGET_S + slow.corner_s())).abs() < 1e-12);
        assert_eq!(e.legs[1].to_m, 0.25);
        let cruise = INITIAL_HOLD_S + PASS_DWELL_S + slow.corner_s() + 0.5;
        assert_eq!(e.sample(cruise).v_m_s, 0.01);
        assert!(e.force_test_at(cruise).is_none());
        let ramps = e.passes_end_s() + MOVE_TO_CENTRE_S;
        assert!((e.sample(ramps - 1.0).x_m - 0.1).abs() < 1e-12, "half way");
        assert_eq!(e.sample(ramps + 0.5).x_m, 0.15);
        let test = e.force_test_at(ramps + crate::trajectory::breakaway_plan::RECENTRE_S + 0.5).expect("a test");
        assert_eq!((test.index, test.sign, test.rate_n_s), (0, 1.0, 8.0));
        assert!(e.force_test_at(e.duration_s() + 1.0).is_none());
        assert!(e.bounds().max_v_m_s == 0.2);
        let plain = FrictionExperiment::new(0.05, 0.25, 2, vec![0.2], None).expect("valid");
        assert!(plain.ramps.is_none() && (plain.duration_s() - plain.passes_end_s() - FINAL_HOLD_S).abs() < 1e-12);
    }

    #[test]
    fn bad_numbers_are_named() {
        assert!(FrictionExperiment::new(0.05, 0.25, 0, vec![0.1], None).expect_err("passes").contains("PASSES = 0"));
        assert!(FrictionExperiment::new(0.05, 0.25, 1, vec![], None).expect_err("none").contains("no speeds"));
        assert!(FrictionExperiment::new(0.05, 0.25, 1, vec![0.1, -0.2], None).expect_err("neg").contains("speed -0.2 m/s"));
        assert!(FrictionExperiment::new(0.05, 0.25, 1, vec![0.1], Some((40.0, vec![0.0]))).expect_err("rate").contains("ramp rate 0 N/s"));
    }
}
