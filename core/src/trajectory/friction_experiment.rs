//! The friction identification experiment as one reference: a hold at X0, then for each speed
//! a few back-and-forth trapezoid cycles (constant-velocity passes in both directions), then a
//! presliding phase, a small sine well below break-away around X0.
//!
//! Spec: `friction:X0,X1,PASSES@V1,V2,...`. Each speed's travel is as long as it takes to cruise
//! for [`CRUISE_TARGET_S`], at most X1 - X0, so the slow passes do not take minutes each.

use std::f64::consts::TAU;

use crate::trajectory::reference::{ReferenceSample, TrajectoryBounds};
use crate::trajectory::trapezoid::Trapezoid;

/// Hold at X0 before the first pass (the cylinder gets there from wherever it is), s.
pub const INITIAL_HOLD_S: f64 = 2.0;
/// Wanted cruise time of one pass, s.
pub const CRUISE_TARGET_S: f64 = 1.5;
/// Dwell at each end of a pass, s.
pub const PASS_DWELL_S: f64 = 0.3;
/// Hold before the presliding sine, s.
pub const PRESLIDING_HOLD_S: f64 = 1.0;
/// Presliding sine: amplitude, m; frequency, Hz; duration, s. The amplitude is the
/// reference's: plain MSS on the rig stand-in is a spring of ≈ 1.5 N/mm, so ±2 mm of reference
/// swings the force by ≈ ±3 N and the piston by ≈ ±0.25 mm, well below break-away (a ±0.2 mm
/// reference would move it by 25 µm, a third of the position ADC's step).
pub const PRESLIDING_AMPLITUDE_M: f64 = 2e-3;
pub const PRESLIDING_FREQUENCY_HZ: f64 = 1.0;
pub const PRESLIDING_S: f64 = 6.0;

/// The experiment's controller, set on `config`: plain MSS (no compensation, so the measured
/// force is the friction's), and the auto design without its delay margin. With the margin the
/// loop is too soft to slide steadily under plain MSS (no constant-velocity segment at all on the
/// rig stand-in); without it, it is the delay-aware design of the gain margin alone, which the
/// slow, bounded references of the experiment do not drive into a limit cycle.
pub fn experiment_controller(config: &mut crate::config::Config) {
    config.controller.kind = crate::config::ControllerKind::Mss;
    config.controller.auto_delay_margin_cycles = 0;
    // The fastest loop the model allows, without a delay margin: no uncertainty box either.
    config.design.uncertainty = crate::config::UncertaintyConfig::model_only(config.rig.supply_pressure_pa);
}


/// Default speeds: 20 log-spaced from 2 mm/s to 0.4 m/s, rounded to 3 significant digits (so the
/// spec stays short).
pub fn default_speeds_m_s() -> Vec<f64> {
    let (lo, hi, n) = (0.002f64, 0.4f64, 20);
    (0..n)
        .map(|i| {
            let v = lo * (hi / lo).powf(f64::from(i) / f64::from(n - 1));
            let scale = 10f64.powi(2 - v.log10().floor() as i32);
            (v * scale).round() / scale
        })
        .collect()
}

#[derive(Debug, Clone, PartialEq)]
pub struct FrictionExperiment {
    pub from_m: f64,
    pub to_m: f64,
    /// Back-and-forth cycles per speed (each gives one pass in each direction).
    pub passes: u32,
    pub speeds_m_s: Vec<f64>,
    /// One trapezoid per speed, validated.
    legs: Vec<Trapezoid>,
}

impl FrictionExperiment {
    pub fn new(from_m: f64, to_m: f64, passes: u32, speeds_m_s: Vec<f64>) -> Result<FrictionExperiment, String> {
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
        Ok(FrictionExperiment { from_m, to_m, passes, speeds_m_s, legs })
    }

    fn leg_s(&self, leg: &Trapezoid) -> f64 {
        leg.period_s() * f64::from(self.passes)
    }

    /// Where the presliding phase starts, s.
    pub fn presliding_start_s(&self) -> f64 {
        INITIAL_HOLD_S + self.legs.iter().map(|l| self.leg_s(l)).sum::<f64>() + PRESLIDING_HOLD_S
    }

    /// The whole experiment, s.
    pub fn duration_s(&self) -> f64 {
        self.presliding_start_s() + PRESLIDING_S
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
        let t = t - PRESLIDING_HOLD_S;
        if !(0.0..=PRESLIDING_S).contains(&t) {
            return hold;
        }
        let (a, w) = (PRESLIDING_AMPLITUDE_M, TAU * PRESLIDING_FREQUENCY_HZ);
        let (sin, cos) = (w * t).sin_cos();
        ReferenceSample { x_m: self.from_m + a * sin, v_m_s: a * w * cos, a_m_s2: -a * w * w * sin, j_m_s3: -a * w * w * w * cos }
    }

    pub fn bounds(&self) -> TrajectoryBounds {
        let w = TAU * PRESLIDING_FREQUENCY_HZ;
        let a = PRESLIDING_AMPLITUDE_M;
        self.legs.iter().map(Trapezoid::bounds).fold(
            TrajectoryBounds { max_v_m_s: a * w, max_a_m_s2: a * w * w, max_j_m_s3: a * w * w * w },
            |b, l| TrajectoryBounds {
                max_v_m_s: b.max_v_m_s.max(l.max_v_m_s),
                max_a_m_s2: b.max_a_m_s2.max(l.max_a_m_s2),
                max_j_m_s3: b.max_j_m_s3.max(l.max_j_m_s3),
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_speeds_span_2_mm_s_to_0_4_m_s() {
        let v = default_speeds_m_s();
        assert_eq!(v.len(), 20);
        assert_eq!((v[0], v[19]), (0.002, 0.4));
        assert!(v.windows(2).all(|w| w[1] > w[0] * 1.25 && w[1] < w[0] * 1.4), "{v:?}");
    }

    #[test]
    fn it_holds_passes_then_presliding() {
        let e = FrictionExperiment::new(0.05, 0.25, 2, vec![0.01, 0.2]).expect("valid");
        assert_eq!(e.sample(1.0).x_m, 0.05);
        // The slow passes travel only 1.5 s worth.
        let slow = &e.legs[0];
        assert!((slow.to_m - 0.05 - 0.01 * (CRUISE_TARGET_S + slow.corner_s())).abs() < 1e-12);
        assert_eq!(e.legs[1].to_m, 0.25);
        let cruise = INITIAL_HOLD_S + PASS_DWELL_S + slow.corner_s() + 0.5;
        assert_eq!(e.sample(cruise).v_m_s, 0.01);
        let p = e.presliding_start_s();
        assert_eq!(e.sample(p - 0.5).x_m, 0.05);
        let s = e.sample(p + 0.25);
        assert!((s.x_m - 0.05 - PRESLIDING_AMPLITUDE_M).abs() < 1e-12);
        assert_eq!(e.sample(e.duration_s() + 1.0).x_m, 0.05);
        assert!(e.bounds().max_v_m_s == 0.2);
    }

    #[test]
    fn bad_numbers_are_named() {
        assert!(FrictionExperiment::new(0.05, 0.25, 0, vec![0.1]).expect_err("passes").contains("PASSES = 0"));
        assert!(FrictionExperiment::new(0.05, 0.25, 1, vec![]).expect_err("none").contains("no speeds"));
        assert!(FrictionExperiment::new(0.05, 0.25, 1, vec![0.1, -0.2]).expect_err("neg").contains("speed -0.2 m/s"));
    }
}
