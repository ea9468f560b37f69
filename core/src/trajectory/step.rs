//! A move from one position to another: quintic (minimum-jerk) in `ramp_s`, or an ideal step
//! when `ramp_s` is 0. `Trajectory::Step` and the friction experiment's move to its centre use
//! it, so the experiment needs nothing of the `Trajectory` that contains it.

use crate::trajectory::reference::{ReferenceSample, TrajectoryBounds};

/// A move from `from_m` to `target_m` in `ramp_s` (0: at once).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    pub from_m: f64,
    pub target_m: f64,
    pub ramp_s: f64,
}

impl Move {
    /// The reference `t_s` after the move starts.
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        let Move { from_m, target_m, ramp_s } = *self;
        if ramp_s <= 0.0 || t_s >= ramp_s {
            return ReferenceSample { x_m: target_m, ..Default::default() };
        }
        let t = t_s.max(0.0);
        let d = target_m - from_m;
        let (r, r2, r3) = (ramp_s, ramp_s * ramp_s, ramp_s * ramp_s * ramp_s);
        let s = t / r;
        let (s2, s3) = (s * s, s * s * s);
        ReferenceSample {
            x_m: from_m + d * s3 * (10.0 - 15.0 * s + 6.0 * s2),
            v_m_s: d / r * s2 * (30.0 - 60.0 * s + 30.0 * s2),
            a_m_s2: d / r2 * s * (60.0 - 180.0 * s + 120.0 * s2),
            j_m_s3: d / r3 * (60.0 - 360.0 * s + 360.0 * s2),
        }
    }

    /// Peak |v|, |a|, |j| of the quintic (an ideal step has none the law could follow).
    pub fn bounds(&self) -> TrajectoryBounds {
        if self.ramp_s <= 0.0 {
            return TrajectoryBounds::default();
        }
        let (d, r) = ((self.target_m - self.from_m).abs(), self.ramp_s);
        TrajectoryBounds { max_v_m_s: 1.875 * d / r, max_a_m_s2: 10.0 / 3f64.sqrt() * d / (r * r), max_j_m_s3: 60.0 * d / (r * r * r) }
    }
}
