//! A trajectory's text form: `--trajectory` specs parsed with errors that say what is wrong and
//! what is expected, the canonical spec written back (it parses to the same trajectory), and the
//! check that the reference stays within the stroke.

use std::fmt;

use thiserror::Error;

use super::Trajectory;
use crate::trajectory::friction_experiment::FrictionExperiment;
use crate::trajectory::trapezoid::{Trapezoid, DEFAULT_TRAPEZOID_DWELL_S};

/// Shortest step ramp, s.
pub const MIN_RAMP_S: f64 = 1e-3;
/// Highest sine frequency, Hz (far above any period the loop runs at).
pub const MAX_FREQUENCY_HZ: f64 = 1000.0;

/// Default dwell of each target in a step sequence, s.
pub const DEFAULT_DWELL_S: f64 = 3.0;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrajectoryError {
    #[error("invalid trajectory `{spec}`: {why}; expected step:X[,RAMP_S[,FROM]], steps:X1,X2,...[@DWELL_S], sine:X0,A,F, trapezoid:X0,X1,V[,DWELL_S] or friction:X0,X1,PASSES@V1,V2,...[/F_MAX@R1,R2,...]")]
    Syntax { spec: String, why: String },
    #[error("trajectory `{spec}` leaves the stroke: {what} = {value} m is outside [0, {stroke_m}] m")]
    OutsideStroke { spec: String, what: &'static str, value: f64, stroke_m: f64 },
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
                let (head, rest) = args.split_once('@').ok_or_else(|| syntax("missing `@V1,V2,...`".into()))?;
                let (speeds, ramps) = match rest.split_once('/') {
                    Some((speeds, ramps)) => {
                        let (bound, rates) = ramps.split_once('@').ok_or_else(|| syntax("the ramps take /F_MAX@R1,R2,...".into()))?;
                        let bound = match numbers(bound)?.as_slice() {
                            [b] => *b,
                            _ => return Err(syntax("the ramps take /F_MAX@R1,R2,...".into())),
                        };
                        if rates.trim().is_empty() {
                            return Err(syntax("no ramp rates after `/F_MAX@`".into()));
                        }
                        (speeds, Some((bound, numbers(rates)?)))
                    }
                    None => (rest, None),
                };
                let (x0, x1, passes) = match numbers(head)?.as_slice() {
                    [x0, x1, p] if p.fract() == 0.0 && *p >= 0.0 && *p <= 1000.0 => (*x0, *x1, *p as u32),
                    [_, _, p] => return Err(syntax(format!("PASSES = {p} must be a whole number up to 1000"))),
                    _ => return Err(syntax("friction takes X0,X1,PASSES@V1,V2,...".into())),
                };
                Trajectory::Friction(FrictionExperiment::new(x0, x1, passes, numbers(speeds)?, ramps).map_err(syntax)?)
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
            Trajectory::Friction(e) => check("X0", e.from_m).and_then(|()| check("X1", e.to_m)),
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
                write!(f, "friction:{},{},{}@{}", e.from_m, e.to_m, e.passes, list.join(","))?;
                match &e.ramps {
                    Some(plan) => {
                        let rates: Vec<String> = plan.rates_n_s.iter().map(|r| r.to_string()).collect();
                        write!(f, "/{}@{}", plan.force_bound_n, rates.join(","))
                    }
                    None => Ok(()),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::trapezoid::Trapezoid;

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
            ("friction:0.05,0.25,2@0.1/45", "/F_MAX@R1"),
            ("friction:0.05,0.25,2@0.1/45@", "ramp rates"),
        ] {
            let err = Trajectory::parse(spec).expect_err(spec).to_string();
            assert!(err.contains(says) && err.contains(spec), "{spec}: {err}");
        }
        assert_eq!(Trajectory::parse("trapezoid:0.05,0.25,0.1").expect("ok"), Trajectory::Trapezoid(Trapezoid::new(0.05, 0.25, 0.1, 0.5).expect("ok")));
        let e = Trajectory::parse("trapezoid:0.05,0.35,0.1").expect("parses").check_stroke(0.3).expect_err("outside").to_string();
        assert!(e.contains("X1 = 0.35 m"), "{e}");
        for spec in ["step:0.25", "step:0.25,0.2,0.05", "steps:0.01,0.05,0.1@3", "sine:0.15,0.1,0.5", "trapezoid:0.05,0.25,0.1,0.3", "friction:0.05,0.25,2@0.002,0.4", "friction:0.05,0.25,2@0.1,0.4/45@2,4,8"] {
            let t = Trajectory::parse(spec).expect("ok");
            assert_eq!(Trajectory::parse(&t.to_string()).expect("ok"), t);
        }
        assert_eq!(Trajectory::parse("sine:0.15,0.1,0.1").expect("ok").default_duration_s(), 30.0);
        assert_eq!(Trajectory::parse("sine:0.15,0.1,1").expect("ok").default_duration_s(), 6.0);
    }
}
