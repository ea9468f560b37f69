//! Reference trajectories with analytic derivatives up to the third.

use std::f64::consts::TAU;
use std::fmt;

use thiserror::Error;

use crate::friction_experiment::FrictionExperiment;
use crate::trapezoid::{Trapezoid, DEFAULT_TRAPEZOID_DWELL_S};

/// Shortest step ramp, s.
pub const MIN_RAMP_S: f64 = 1e-3;
/// Highest sine frequency, Hz (far above any period the loop runs at).
pub const MAX_FREQUENCY_HZ: f64 = 1000.0;

/// The reference and its derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceSample {
    /// x1d, m.
    pub x_m: f64,
    /// ẋ1d, m/s.
    pub v_m_s: f64,
    /// ẍ1d, m/s².
    pub a_m_s2: f64,
    /// x1d⃛, m/s³.
    pub j_m_s3: f64,
}

/// Bounds of the reference derivatives over the whole trajectory (for the gain design).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrajectoryBounds {
    pub max_v_m_s: f64,
    pub max_a_m_s2: f64,
    pub max_j_m_s3: f64,
}

/// Default dwell of each target in a step sequence, s.
pub const DEFAULT_DWELL_S: f64 = 3.0;

#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// From `from_m` to `target_m`; an ideal step when `ramp_s` is 0, else a quintic
    /// (minimum-jerk) transition over `ramp_s`.
    Step { from_m: f64, target_m: f64, ramp_s: f64 },
    /// Ideal steps to each target in turn, each held for `dwell_s`.
    Steps { targets_m: Vec<f64>, dwell_s: f64 },
    /// x0 + A sin(2π f t).
    Sine { offset_m: f64, amplitude_m: f64, frequency_hz: f64 },
    /// Constant-velocity travel X0 ↔ X1, smooth corners, dwells at the ends.
    Trapezoid(Trapezoid),
    /// The friction identification experiment.
    Friction(FrictionExperiment),
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrajectoryError {
    #[error("invalid trajectory `{spec}`: {why}; expected step:X[,RAMP_S[,FROM]], steps:X1,X2,...[@DWELL_S], sine:X0,A,F, trapezoid:X0,X1,V[,DWELL_S] or friction:X0,X1,PASSES@V1,V2,...")]
    Syntax { spec: String, why: String },
    #[error("trajectory `{spec}` leaves the stroke: {what} = {value} m is outside [0, {stroke_m}] m")]
    OutsideStroke { spec: String, what: &'static str, value: f64, stroke_m: f64 },
}

/// How the metrics read a run of this trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MetricShape {
    /// The final step: from `from_m` to `to_m`, taken at `at_s`.
    Step { from_m: f64, to_m: f64, at_s: f64 },
    Sine { period_s: f64 },
}

impl Trajectory {
    /// Parses `step:0.25`, `step:0.25,0.2` (0.2 s ramp), `steps:0.01,0.05@2`, `sine:0.15,0.1,0.5`.
    pub fn parse(spec: &str) -> Result<Trajectory, TrajectoryError> {
        let syntax = |why: String| TrajectoryError::Syntax { spec: spec.to_string(), why };
        let (kind, args) = spec.split_once(':').ok_or_else(|| syntax("missing `:`".into()))?;
        let numbers = |text: &str| -> Result<Vec<f64>, TrajectoryError> {
            text.split(',')
                .map(|n| {
                    let v: f64 = n.trim().parse().map_err(|_| syntax(format!("`{n}` is not a number")))?;
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(syntax(format!("`{n}` is not finite")))
                    }
                })
                .collect()
        };
        let t = match kind.trim() {
            "step" => match numbers(args)?.as_slice() {
                [x] => Trajectory::Step { from_m: 0.0, target_m: *x, ramp_s: 0.0 },
                [x, r] => Trajectory::Step { from_m: 0.0, target_m: *x, ramp_s: *r },
                [x, r, f] => Trajectory::Step { from_m: *f, target_m: *x, ramp_s: *r },
                _ => return Err(syntax("step takes 1 to 3 numbers".into())),
            },
            "steps" => {
                let (list, dwell) = match args.split_once('@') {
                    Some((l, d)) => (l, numbers(d)?.first().copied().unwrap_or(DEFAULT_DWELL_S)),
                    None => (args, DEFAULT_DWELL_S),
                };
                let targets_m = numbers(list)?;
                if dwell <= 0.0 {
                    return Err(syntax(format!("dwell {dwell} s must be > 0")));
                }
                Trajectory::Steps { targets_m, dwell_s: dwell }
            }
            "sine" => match numbers(args)?.as_slice() {
                [x0, a, f] => Trajectory::Sine { offset_m: *x0, amplitude_m: *a, frequency_hz: *f },
                _ => return Err(syntax("sine takes X0,A,F".into())),
            },
            "trapezoid" => {
                let (x0, x1, v, dwell) = match numbers(args)?.as_slice() {
                    [x0, x1, v] => (*x0, *x1, *v, DEFAULT_TRAPEZOID_DWELL_S),
                    [x0, x1, v, d] => (*x0, *x1, *v, *d),
                    _ => return Err(syntax("trapezoid takes X0,X1,V[,DWELL_S]".into())),
                };
                Trajectory::Trapezoid(Trapezoid::new(x0, x1, v, dwell).map_err(syntax)?)
            }
            "friction" => {
                let (head, speeds) = args.split_once('@').ok_or_else(|| syntax("missing `@V1,V2,...`".into()))?;
                let (x0, x1, passes) = match numbers(head)?.as_slice() {
                    [x0, x1, p] if p.fract() == 0.0 && *p >= 0.0 && *p <= 1000.0 => (*x0, *x1, *p as u32),
                    [_, _, p] => return Err(syntax(format!("PASSES = {p} must be a whole number up to 1000"))),
                    _ => return Err(syntax("friction takes X0,X1,PASSES@V1,V2,...".into())),
                };
                Trajectory::Friction(FrictionExperiment::new(x0, x1, passes, numbers(speeds)?).map_err(syntax)?)
            }
            other => return Err(syntax(format!("unknown kind `{other}`"))),
        };
        match &t {
            // A ramp of a few femtoseconds overflows its derivatives (NaN at t = 0).
            Trajectory::Step { ramp_s, .. } if *ramp_s < 0.0 || (*ramp_s > 0.0 && *ramp_s < MIN_RAMP_S) => {
                return Err(syntax(format!("ramp {ramp_s} s must be 0 (an ideal step) or >= {MIN_RAMP_S} s")))
            }
            Trajectory::Sine { frequency_hz, .. } if *frequency_hz <= 0.0 || *frequency_hz > MAX_FREQUENCY_HZ => {
                return Err(syntax(format!("frequency {frequency_hz} Hz must be > 0 and <= {MAX_FREQUENCY_HZ}")))
            }
            Trajectory::Sine { amplitude_m, .. } if *amplitude_m < 0.0 => return Err(syntax(format!("amplitude {amplitude_m} m must be >= 0"))),
            _ => {}
        }
        Ok(t)
    }

    /// A reference outside the stroke is an error, not a clamp.
    pub fn check_stroke(&self, stroke_m: f64) -> Result<(), TrajectoryError> {
        let check = |what: &'static str, value: f64| {
            if (0.0..=stroke_m).contains(&value) {
                Ok(())
            } else {
                Err(TrajectoryError::OutsideStroke { spec: self.to_string(), what, value, stroke_m })
            }
        };
        match self {
            Trajectory::Step { from_m, target_m, .. } => {
                check("target", *target_m)?;
                check("start", *from_m)
            }
            Trajectory::Steps { targets_m, .. } => targets_m.iter().try_for_each(|x| check("target", *x)),
            Trajectory::Sine { offset_m, amplitude_m, .. } => {
                check("lowest point", offset_m - amplitude_m)?;
                check("highest point", offset_m + amplitude_m)
            }
            Trajectory::Trapezoid(t) => check("X0", t.from_m).and_then(|()| check("X1", t.to_m)),
            Trajectory::Friction(e) => {
                let a = crate::friction_experiment::PRESLIDING_AMPLITUDE_M;
                check("X1", e.to_m)?;
                check("X0 - presliding amplitude", e.from_m - a)?;
                check("X0 + presliding amplitude", e.from_m + a)
            }
        }
    }

    /// The reference at `t_s` seconds after the trajectory starts.
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        match self {
            Trajectory::Step { from_m, target_m, ramp_s } => {
                if *ramp_s <= 0.0 || t_s >= *ramp_s {
                    ReferenceSample { x_m: *target_m, ..Default::default() }
                } else {
                    let t = t_s.max(0.0);
                    let d = target_m - from_m;
                    let (r, r2, r3) = (*ramp_s, ramp_s * ramp_s, ramp_s * ramp_s * ramp_s);
                    let s = t / r;
                    let (s2, s3) = (s * s, s * s * s);
                    ReferenceSample {
                        x_m: from_m + d * s3 * (10.0 - 15.0 * s + 6.0 * s2),
                        v_m_s: d / r * s2 * (30.0 - 60.0 * s + 30.0 * s2),
                        a_m_s2: d / r2 * s * (60.0 - 180.0 * s + 120.0 * s2),
                        j_m_s3: d / r3 * (60.0 - 360.0 * s + 360.0 * s2),
                    }
                }
            }
            Trajectory::Steps { targets_m, dwell_s } => {
                let index = ((t_s / dwell_s).floor().max(0.0) as usize).min(targets_m.len().saturating_sub(1));
                ReferenceSample { x_m: targets_m.get(index).copied().unwrap_or(0.0), ..Default::default() }
            }
            Trajectory::Sine { offset_m, amplitude_m, frequency_hz } => {
                let w = TAU * frequency_hz;
                let (sin, cos) = (w * t_s).sin_cos();
                ReferenceSample {
                    x_m: offset_m + amplitude_m * sin,
                    v_m_s: amplitude_m * w * cos,
                    a_m_s2: -amplitude_m * w * w * sin,
                    j_m_s3: -amplitude_m * w * w * w * cos,
                }
            }
            Trajectory::Trapezoid(t) => t.sample(t_s),
            Trajectory::Friction(e) => e.sample(t_s),
        }
    }

    pub fn bounds(&self) -> TrajectoryBounds {
        match self {
            Trajectory::Step { from_m, target_m, ramp_s } if *ramp_s > 0.0 => {
                let d = (target_m - from_m).abs();
                TrajectoryBounds {
                    max_v_m_s: 1.875 * d / ramp_s,
                    max_a_m_s2: 10.0 / 3f64.sqrt() * d / (ramp_s * ramp_s),
                    max_j_m_s3: 60.0 * d / (ramp_s * ramp_s * ramp_s),
                }
            }
            Trajectory::Step { .. } | Trajectory::Steps { .. } => TrajectoryBounds::default(),
            Trajectory::Sine { amplitude_m, frequency_hz, .. } => {
                let w = TAU * frequency_hz;
                TrajectoryBounds { max_v_m_s: amplitude_m * w, max_a_m_s2: amplitude_m * w * w, max_j_m_s3: amplitude_m * w * w * w }
            }
            Trajectory::Trapezoid(t) => t.bounds(),
            Trajectory::Friction(e) => e.bounds(),
        }
    }

    /// Steps: 3 s (a sequence: its dwell per target); sines: three periods, at least 6 s;
    /// trapezoids: two back-and-forth cycles; the friction experiment: all of it.
    pub fn default_duration_s(&self) -> f64 {
        match self {
            Trajectory::Step { ramp_s, .. } => 3.0 + ramp_s,
            Trajectory::Steps { targets_m, dwell_s } => dwell_s * targets_m.len() as f64,
            Trajectory::Sine { frequency_hz, .. } => (3.0 / frequency_hz).max(6.0),
            Trajectory::Trapezoid(t) => 2.0 * t.period_s(),
            Trajectory::Friction(e) => e.duration_s(),
        }
    }

    pub fn metric_shape(&self, initial_position_m: f64) -> MetricShape {
        match self {
            Trajectory::Step { from_m, target_m, ramp_s } => {
                let from = if *ramp_s > 0.0 { *from_m } else { initial_position_m };
                MetricShape::Step { from_m: from, to_m: *target_m, at_s: 0.0 }
            }
            Trajectory::Steps { targets_m, dwell_s } => {
                let n = targets_m.len();
                let from = if n >= 2 { targets_m[n - 2] } else { initial_position_m };
                MetricShape::Step { from_m: from, to_m: targets_m.last().copied().unwrap_or(0.0), at_s: dwell_s * (n.max(1) - 1) as f64 }
            }
            Trajectory::Sine { frequency_hz, .. } => MetricShape::Sine { period_s: 1.0 / frequency_hz },
            // Tracking error over the last cycle(s), as for a sine.
            Trajectory::Trapezoid(t) => MetricShape::Sine { period_s: t.period_s() / 2.0 },
            Trajectory::Friction(e) => MetricShape::Sine { period_s: e.duration_s() / 2.0 },
        }
    }
}

impl fmt::Display for Trajectory {
    /// The canonical spec, parseable by [`Trajectory::parse`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Trajectory::Step { from_m, target_m, ramp_s } if *ramp_s > 0.0 || *from_m != 0.0 => {
                write!(f, "step:{target_m},{ramp_s},{from_m}")
            }
            Trajectory::Step { target_m, .. } => write!(f, "step:{target_m}"),
            Trajectory::Steps { targets_m, dwell_s } => {
                let list: Vec<String> = targets_m.iter().map(|x| x.to_string()).collect();
                write!(f, "steps:{}@{dwell_s}", list.join(","))
            }
            Trajectory::Sine { offset_m, amplitude_m, frequency_hz } => write!(f, "sine:{offset_m},{amplitude_m},{frequency_hz}"),
            Trajectory::Trapezoid(t) => write!(f, "trapezoid:{},{},{},{}", t.from_m, t.to_m, t.speed_m_s, t.dwell_s),
            Trajectory::Friction(e) => {
                let list: Vec<String> = e.speeds_m_s.iter().map(|v| v.to_string()).collect();
                write!(f, "friction:{},{},{}@{}", e.from_m, e.to_m, e.passes, list.join(","))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(t: &Trajectory, times: &[f64]) {
        let h = 1e-5;
        for &ts in times {
            let (m, p, c) = (t.sample(ts - h), t.sample(ts + h), t.sample(ts));
            let fd = |a: f64, b: f64| (b - a) / (2.0 * h);
            let scale = |x: f64| 1e-5 * x.abs().max(1.0);
            assert!((fd(m.x_m, p.x_m) - c.v_m_s).abs() < scale(c.v_m_s), "v at {ts}");
            assert!((fd(m.v_m_s, p.v_m_s) - c.a_m_s2).abs() < scale(c.a_m_s2), "a at {ts}");
            assert!((fd(m.a_m_s2, p.a_m_s2) - c.j_m_s3).abs() < scale(c.j_m_s3), "j at {ts}");
        }
    }

    #[test]
    fn derivatives_agree_with_finite_differences() {
        check_derivatives(&Trajectory::parse("sine:0.15,0.1,0.5").expect("ok"), &[0.1, 0.37, 1.2, 5.0]);
        check_derivatives(&Trajectory::parse("sine:0.15,0.1,1").expect("ok"), &[0.05, 0.8]);
        check_derivatives(&Trajectory::parse("step:0.25,0.4").expect("ok"), &[0.05, 0.13, 0.2, 0.33]);
        let steps = Trajectory::parse("steps:0.01,0.05@2").expect("ok");
        assert_eq!(steps.sample(1.9).x_m, 0.01);
        assert_eq!(steps.sample(2.1).x_m, 0.05);
        assert_eq!(steps.sample(100.0).x_m, 0.05);
    }

    #[test]
    fn bounds_cover_the_samples() {
        for spec in ["sine:0.15,0.1,0.5", "step:0.25,0.3"] {
            let t = Trajectory::parse(spec).expect("ok");
            let b = t.bounds();
            for i in 0..10_000 {
                let s = t.sample(f64::from(i) * 1e-4);
                assert!(s.v_m_s.abs() <= b.max_v_m_s * (1.0 + 1e-9));
                assert!(s.a_m_s2.abs() <= b.max_a_m_s2 * (1.0 + 1e-9));
                assert!(s.j_m_s3.abs() <= b.max_j_m_s3 * (1.0 + 1e-9));
            }
        }
    }

    #[test]
    fn references_outside_the_stroke_are_errors() {
        for spec in ["step:0.35", "step:-0.01", "sine:0.15,0.2,0.5", "steps:0.1,0.4"] {
            let t = Trajectory::parse(spec).expect("parses");
            let err = t.check_stroke(0.3).expect_err("outside");
            assert!(err.to_string().contains("outside [0, 0.3]"), "{err}");
        }
        assert!(Trajectory::parse("sine:0.15,0.1,0.5").expect("ok").check_stroke(0.3).is_ok());
    }

    #[test]
    fn bad_specs_say_what_is_wrong_and_canonical_specs_round_trip() {
        for spec in ["ramp:0.1", "step:abc", "sine:0.1,0.1", "sine:0.15,0.1,0", "step", "step:nan", "step:0,1e-300", "sine:0.15,0.1,1e300"] {
            assert!(Trajectory::parse(spec).is_err(), "{spec}");
        }
        for (spec, says) in [
            ("trapezoid:0.05,0.25", "X0,X1,V[,DWELL_S]"),
            ("trapezoid:0.05,0.25,-0.1", "V = -0.1 m/s"),
            ("trapezoid:0.05,0.25,0.1,-2", "dwell -2 s"),
            ("trapezoid:0.05,0.06,0.4", "too fast"),
            ("friction:0.05,0.25,1.5@0.1", "PASSES = 1.5"),
            ("friction:0.05,0.25,2", "missing `@"),
        ] {
            let err = Trajectory::parse(spec).expect_err(spec).to_string();
            assert!(err.contains(says) && err.contains(spec), "{spec}: {err}");
        }
        assert_eq!(Trajectory::parse("trapezoid:0.05,0.25,0.1").expect("ok"), Trajectory::Trapezoid(Trapezoid::new(0.05, 0.25, 0.1, 0.5).expect("ok")));
        let e = Trajectory::parse("trapezoid:0.05,0.35,0.1").expect("parses").check_stroke(0.3).expect_err("outside").to_string();
        assert!(e.contains("X1 = 0.35 m"), "{e}");
        for spec in ["step:0.25", "step:0.25,0.2,0.05", "steps:0.01,0.05,0.1@3", "sine:0.15,0.1,0.5", "trapezoid:0.05,0.25,0.1,0.3", "friction:0.05,0.25,2@0.002,0.4"] {
            let t = Trajectory::parse(spec).expect("ok");
            assert_eq!(Trajectory::parse(&t.to_string()).expect("ok"), t);
        }
        assert_eq!(Trajectory::parse("sine:0.15,0.1,0.1").expect("ok").default_duration_s(), 30.0);
        assert_eq!(Trajectory::parse("sine:0.15,0.1,1").expect("ok").default_duration_s(), 6.0);
    }
}
