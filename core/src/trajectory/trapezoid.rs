//! The trapezoid reference of the friction experiment: constant-velocity travel between two
//! positions, back and forth, with smooth (minimum-jerk) corners and a dwell at each end.
//!
//! One cycle: dwell at `from_m`, travel to `to_m`, dwell at `to_m`, travel back. A travel is a
//! velocity ramp 0 → V of duration T_r (velocity = V · quintic smoothstep, so acceleration and
//! jerk are continuous), cruise at V, and the mirrored ramp V → 0.

use crate::trajectory::reference::{ReferenceSample, TrajectoryBounds};

/// Largest reference acceleration of a corner, m/s².
pub const CORNER_ACCELERATION_M_S2: f64 = 4.0;
/// Shortest corner (velocity ramp), s.
pub const MIN_CORNER_S: f64 = 0.1;
/// Default dwell at each end, s.
pub const DEFAULT_TRAPEZOID_DWELL_S: f64 = 0.5;

/// max over [0, 1] of the smoothstep's first derivative 30τ²(1-τ)².
const MAX_SMOOTHSTEP_RATE: f64 = 1.875;
/// max over [0, 1] of |60τ - 180τ² + 120τ³|.
const MAX_SMOOTHSTEP_CURVATURE: f64 = 5.773_502_691_896_258;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trapezoid {
    pub from_m: f64,
    pub to_m: f64,
    /// Cruise speed V, m/s (> 0).
    pub speed_m_s: f64,
    pub dwell_s: f64,
}

/// Where in its cycle a trapezoid is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrapezoidPhase {
    Dwell,
    Corner,
    Cruise,
}

impl Trapezoid {
    /// Checks the numbers: why not, as text naming the value.
    pub fn new(from_m: f64, to_m: f64, speed_m_s: f64, dwell_s: f64) -> Result<Trapezoid, String> {
        if speed_m_s <= 0.0 {
            return Err(format!("speed V = {speed_m_s} m/s must be > 0"));
        }
        if dwell_s < 0.0 {
            return Err(format!("dwell {dwell_s} s must be >= 0"));
        }
        if from_m == to_m {
            return Err(format!("X0 = X1 = {from_m} m: no travel"));
        }
        let t = Trapezoid { from_m, to_m, speed_m_s, dwell_s };
        let travel = (to_m - from_m).abs();
        // The two corners of a travel cover V T_r.
        if speed_m_s * t.corner_s() >= travel {
            return Err(format!(
                "speed V = {speed_m_s} m/s is too fast for a travel of {travel} m: its corners alone need {} m",
                speed_m_s * t.corner_s()
            ));
        }
        Ok(t)
    }

    /// T_r, s: the corner reaches at most [`CORNER_ACCELERATION_M_S2`], and lasts at least [`MIN_CORNER_S`].
    pub fn corner_s(&self) -> f64 {
        (MAX_SMOOTHSTEP_RATE * self.speed_m_s / CORNER_ACCELERATION_M_S2).max(MIN_CORNER_S)
    }

    /// Duration of the constant-velocity part of one travel, s.
    pub fn cruise_s(&self) -> f64 {
        ((self.to_m - self.from_m).abs() - self.speed_m_s * self.corner_s()) / self.speed_m_s
    }

    fn travel_s(&self) -> f64 {
        2.0 * self.corner_s() + self.cruise_s()
    }

    /// One back-and-forth cycle, s.
    pub fn period_s(&self) -> f64 {
        2.0 * (self.dwell_s + self.travel_s())
    }

    /// The phase at `t_s` (the corners' and the dwells' samples are not constant-velocity).
    pub fn phase(&self, t_s: f64) -> TrapezoidPhase {
        let (_, _, tau) = self.locate(t_s);
        match tau {
            None => TrapezoidPhase::Dwell,
            Some(tt) if tt < self.corner_s() || tt > self.corner_s() + self.cruise_s() => TrapezoidPhase::Corner,
            Some(_) => TrapezoidPhase::Cruise,
        }
    }

    /// (start of the half cycle, its end, time into its travel or None while dwelling).
    fn locate(&self, t_s: f64) -> (f64, f64, Option<f64>) {
        let period = self.period_s();
        let mut t = (t_s.max(0.0)) % period;
        let (mut a, mut b) = (self.from_m, self.to_m);
        if t >= period / 2.0 {
            t -= period / 2.0;
            std::mem::swap(&mut a, &mut b);
        }
        if t < self.dwell_s {
            (a, b, None)
        } else {
            (a, b, Some((t - self.dwell_s).min(self.travel_s())))
        }
    }

    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        let (a, b, tau) = self.locate(t_s);
        let Some(tt) = tau else {
            return ReferenceSample { x_m: a, ..Default::default() };
        };
        let dir = (b - a).signum();
        let v = self.speed_m_s;
        let (tr, tc) = (self.corner_s(), self.cruise_s());
        // Distance covered by a corner: V T_r / 2.
        let ramp = |s: f64| {
            let (s2, s3) = (s * s, s * s * s);
            (
                v * tr * s2 * s2 * (2.5 - 3.0 * s + s2),
                v * s3 * (10.0 - 15.0 * s + 6.0 * s2),
                v / tr * s2 * (30.0 - 60.0 * s + 30.0 * s2),
                v / (tr * tr) * s * (60.0 - 180.0 * s + 120.0 * s2),
            )
        };
        let (d, vel, acc, jerk) = if tt < tr {
            ramp(tt / tr)
        } else if tt <= tr + tc {
            (0.5 * v * tr + v * (tt - tr), v, 0.0, 0.0)
        } else {
            // The end corner mirrors the first in time: distance = total - ramp(1 - s).
            let (d, vel, acc, jerk) = ramp((2.0 * tr + tc - tt) / tr);
            (v * tr + v * tc - d, vel, -acc, jerk)
        };
        ReferenceSample { x_m: a + dir * d, v_m_s: dir * vel, a_m_s2: dir * acc, j_m_s3: dir * jerk }
    }

    pub fn bounds(&self) -> TrajectoryBounds {
        let tr = self.corner_s();
        TrajectoryBounds {
            max_v_m_s: self.speed_m_s,
            max_a_m_s2: MAX_SMOOTHSTEP_RATE * self.speed_m_s / tr,
            max_j_m_s3: MAX_SMOOTHSTEP_CURVATURE * self.speed_m_s / (tr * tr),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_goes_back_and_forth_at_the_cruise_speed() {
        let t = Trapezoid::new(0.05, 0.25, 0.1, 0.5).expect("valid");
        assert_eq!(t.sample(0.2).x_m, 0.05);
        let half = t.period_s() / 2.0;
        let mid = 0.5 + t.corner_s() + t.cruise_s() / 2.0;
        let s = t.sample(mid);
        assert!((s.x_m - 0.15).abs() < 1e-12, "{}", s.x_m);
        assert_eq!((s.v_m_s, s.a_m_s2), (0.1, 0.0));
        assert_eq!(t.phase(mid), TrapezoidPhase::Cruise);
        assert_eq!(t.phase(0.5 + 0.5 * t.corner_s()), TrapezoidPhase::Corner);
        assert!((t.sample(half + 0.1).x_m - 0.25).abs() < 1e-12);
        let back = t.sample(half + mid);
        assert!((back.x_m - 0.15).abs() < 1e-12);
        assert_eq!(back.v_m_s, -0.1);
        assert!((t.sample(t.period_s() + 0.1).x_m - 0.05).abs() < 1e-12);
    }

    #[test]
    fn derivatives_are_continuous_and_consistent() {
        let t = Trapezoid::new(0.25, 0.05, 0.3, 0.2).expect("valid");
        let h = 1e-6;
        let n = 20_000;
        let b = t.bounds();
        let mut prev = t.sample(0.0);
        for i in 1..n {
            let ts = t.period_s() * f64::from(i) / f64::from(n);
            let (m, p, c) = (t.sample(ts - h), t.sample(ts + h), t.sample(ts));
            let fd = |a: f64, b: f64| (b - a) / (2.0 * h);
            assert!((fd(m.x_m, p.x_m) - c.v_m_s).abs() < 1e-6, "v at {ts}");
            assert!((fd(m.v_m_s, p.v_m_s) - c.a_m_s2).abs() < 1e-4, "a at {ts}");
            // No jumps in position, velocity or acceleration between samples.
            assert!((c.x_m - prev.x_m).abs() < 1e-3 && (c.v_m_s - prev.v_m_s).abs() < 0.01 && (c.a_m_s2 - prev.a_m_s2).abs() < 0.2, "jump at {ts}");
            assert!(c.v_m_s.abs() <= b.max_v_m_s * (1.0 + 1e-9) && c.a_m_s2.abs() <= b.max_a_m_s2 * (1.0 + 1e-9));
            assert!(c.j_m_s3.abs() <= b.max_j_m_s3 * (1.0 + 1e-9));
            assert!((0.05 - 1e-12..=0.25 + 1e-12).contains(&c.x_m));
            prev = c;
        }
    }

    #[test]
    fn bad_numbers_are_named() {
        assert!(Trapezoid::new(0.05, 0.25, 0.0, 0.5).expect_err("v").contains("V = 0 m/s"));
        assert!(Trapezoid::new(0.05, 0.25, 0.1, -1.0).expect_err("dwell").contains("dwell -1 s"));
        assert!(Trapezoid::new(0.1, 0.1, 0.1, 0.5).expect_err("same").contains("no travel"));
        assert!(Trapezoid::new(0.1, 0.12, 0.4, 0.5).expect_err("fast").contains("too fast"));
    }
}
