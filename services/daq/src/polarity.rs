//! The valve-polarity part of `rig check --move`: does a positive valve command (u1 = 2.5 + u,
//! u2 = 2.5 - u) make the position reading grow?
//!
//! A single short pulse from wherever the piston happens to be says little: at an end stop it
//! cannot move, a pulse right after another one fights the pressure the first left behind, and one
//! sample is one sample of noise. So:
//! * the valves are held safe until the reading is still, then many samples are averaged;
//! * the first pulse goes toward the far side of the stroke as the reading sees it, and the next
//!   one back; if one of them did not move (the piston was at a stop: the reading may be the wrong
//!   way round), a third one goes that way again from where the other left it;
//! * a pulse is a ramp of the command from [`RAMP_START_V`] to [`RAMP_END_V`] that stops as soon
//!   as the (averaged) reading has moved twice the threshold either way, so the piston moves a few
//!   millimetres whatever its friction and supply pressure; then the valves are safe again;
//! * each pulse is judged by the settled position after it against the settled one before it: it
//!   moved if they differ by the threshold, [`MOTION_M`] or more where the reading is noisy
//!   ([`NOISE_FACTOR`] σ of a mean of [`FAST_SAMPLES`], σ from successive differences of the
//!   settled samples, so that a slow drift does not count as noise).
//!
//! The verdict needs a pulse of each sign that moved: `ok` if both moved the reading the way of
//! their command, `reversed` if both moved it the other way (a reversed sensor, or the valves
//! swapped), `inconsistent` otherwise, `no motion` if fewer than two pulses moved (no supply, a
//! valve not wired, the piston blocked).

use pneuservo_core::model::gas::VALVE_NEUTRAL_V;
use pneuservo_core::config::params::Params;
use pneuservo_runtime::clock::safe_voltages;
use pneuservo_runtime::signals::{monotonic_ns, sleep_until_ns};
use pneuservo_runtime::stop::Stop;
use serde::Serialize;

use crate::board::{BoardError, DaqBoard};

/// Valve command at the start and the end of a pulse's ramp, V around 2.5.
pub const RAMP_START_V: f64 = 0.2;
pub const RAMP_END_V: f64 = 1.0;
/// How long the ramp lasts at most, s.
pub const RAMP_S: f64 = 2.0;
/// The motion a pulse must cause to count as a move, m (at least [`NOISE_FACTOR`] σ of the
/// position reading's mean over [`FAST_SAMPLES`]); twice that ends the pulse.
pub const MOTION_M: f64 = 0.001;
pub const NOISE_FACTOR: f64 = 10.0;
/// Samples averaged while a pulse watches for motion, and for a settled position.
pub const FAST_SAMPLES: usize = 8;
pub const SETTLED_SAMPLES: usize = 64;
/// Still: the reading's spread over this window below half the motion threshold.
pub const STILL_WINDOW_S: f64 = 0.05;
/// Longest wait for the piston to come to rest after a pulse, s.
pub const SETTLE_MAX_S: f64 = 1.5;

/// One pulse: its direction, how far the command ramped, and the settled positions around it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Pulse {
    /// +1: extend command (u > 0), -1: retract.
    pub direction: i8,
    /// The command when the pulse ended, V around 2.5.
    pub u_end_v: f64,
    pub seconds: f64,
    pub before_m: f64,
    pub after_m: f64,
    /// after - before, m.
    pub motion_m: f64,
    pub moved: bool,
    /// Whether the reading was still before the samples of `after_m` were taken.
    pub settled: bool,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Polarity {
    pub pulses: Vec<Pulse>,
    /// Motion of the first extend / retract pulse that moved (0 if none did), m.
    pub extend_motion_m: f64,
    pub retract_motion_m: f64,
    /// The motion a pulse had to cause, m.
    pub threshold_m: f64,
    /// `ok`, `reversed`, `inconsistent` or `no motion`.
    pub verdict: String,
}

/// Paces the reads at the loop period.
struct Pacer<'s> {
    next_ns: u64,
    period_ns: u64,
    stop: &'s Stop,
}

impl Pacer<'_> {
    fn tick(&mut self) -> Result<(), BoardError> {
        if self.stop.requested() {
            return Err(BoardError::Interrupted);
        }
        sleep_until_ns(self.next_ns, self.stop);
        // A late wake-up does not make the next reads come in a burst.
        self.next_ns = (self.next_ns + self.period_ns).max(monotonic_ns());
        Ok(())
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The verdict of a set of pulses (see the module's text).
pub fn verdict(pulses: &[Pulse]) -> &'static str {
    let moved: Vec<&Pulse> = pulses.iter().filter(|p| p.moved).collect();
    let has = |d: i8| moved.iter().any(|p| p.direction == d);
    if !(has(1) && has(-1)) {
        return "no motion";
    }
    let along = |p: &&Pulse| p.motion_m * f64::from(p.direction) > 0.0;
    if moved.iter().all(along) {
        "ok"
    } else if !moved.iter().any(along) {
        "reversed"
    } else {
        "inconsistent"
    }
}

struct Check<'a> {
    board: &'a mut DaqBoard,
    pacer: Pacer<'a>,
    safe: (f64, f64),
    threshold_m: f64,
    still_samples: usize,
    settle_max: usize,
    ramp_cycles: usize,
}

impl Check<'_> {
    fn position(&mut self) -> Result<f64, BoardError> {
        self.pacer.tick()?;
        Ok(self.board.read()?.sensors.position_m)
    }

    /// Holds the valves safe until the reading is still (or [`SETTLE_MAX_S`]), then averages
    /// [`SETTLED_SAMPLES`]: (mean, whether it came to rest, the samples).
    fn settle(&mut self) -> Result<(f64, bool, Vec<f64>), BoardError> {
        self.board.write(self.safe.0, self.safe.1)?;
        let mut window = std::collections::VecDeque::with_capacity(self.still_samples);
        let mut still = false;
        for _ in 0..self.settle_max {
            if window.len() == self.still_samples {
                window.pop_front();
            }
            window.push_back(self.position()?);
            let (lo, hi) = window.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            if window.len() == self.still_samples && hi - lo < self.threshold_m / 2.0 {
                still = true;
                break;
            }
        }
        let mut samples = Vec::with_capacity(SETTLED_SAMPLES);
        for _ in 0..SETTLED_SAMPLES {
            samples.push(self.position()?);
        }
        Ok((mean(&samples), still, samples))
    }

    /// Ramps the command in `direction` from `before` until the reading moved, then settles.
    fn pulse(&mut self, direction: i8, before_m: f64) -> Result<(Pulse, f64), BoardError> {
        let mut recent = std::collections::VecDeque::with_capacity(FAST_SAMPLES);
        let mut u = 0.0;
        let started = monotonic_ns();
        for k in 0..self.ramp_cycles {
            u = f64::from(direction) * (RAMP_START_V + (RAMP_END_V - RAMP_START_V) * k as f64 / self.ramp_cycles as f64);
            self.board.write(VALVE_NEUTRAL_V + u, VALVE_NEUTRAL_V - u)?;
            if recent.len() == FAST_SAMPLES {
                recent.pop_front();
            }
            recent.push_back(self.position()?);
            if recent.len() == FAST_SAMPLES && (mean(recent.make_contiguous()) - before_m).abs() >= 2.0 * self.threshold_m {
                break;
            }
        }
        let seconds = monotonic_ns().saturating_sub(started) as f64 * 1e-9;
        let (after_m, settled, _) = self.settle()?;
        let motion_m = after_m - before_m;
        let pulse = Pulse { direction, u_end_v: u, seconds, before_m, after_m, motion_m, moved: motion_m.abs() >= self.threshold_m, settled };
        Ok((pulse, after_m))
    }
}

/// The noise of a reading that may drift slowly: σ of successive differences / √2.
pub fn noise_of(samples: &[f64]) -> f64 {
    let d: Vec<f64> = samples.windows(2).map(|w| w[1] - w[0]).collect();
    let m = mean(&d);
    (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / d.len().max(1) as f64).sqrt() / std::f64::consts::SQRT_2
}

/// Runs the pulses on `board`. The valves are safe when it returns, as far as the board answers.
pub fn check_polarity(board: &mut DaqBoard, params: &Params, stop: &Stop) -> Result<Polarity, BoardError> {
    let safe = safe_voltages(params.safety.safe_state);
    let period_ns = params.period.ns;
    let cycles = |s: f64| ((s / params.period.s).ceil() as usize).max(1);
    let mut check = Check {
        board,
        pacer: Pacer { next_ns: monotonic_ns() + period_ns, period_ns, stop },
        safe,
        threshold_m: MOTION_M,
        still_samples: cycles(STILL_WINDOW_S).max(2),
        settle_max: cycles(SETTLE_MAX_S),
        ramp_cycles: cycles(RAMP_S),
    };
    let result = run_pulses(&mut check, params.rig.stroke_m);
    let safe_again = check.board.write(safe.0, safe.1);
    let pulses = result?;
    safe_again?;
    let first = |d: i8| pulses.iter().find(|p| p.direction == d && p.moved).map_or(0.0, |p| p.motion_m);
    Ok(Polarity { extend_motion_m: first(1), retract_motion_m: first(-1), threshold_m: check.threshold_m, verdict: verdict(&pulses).to_string(), pulses })
}

fn run_pulses(check: &mut Check<'_>, stroke_m: f64) -> Result<Vec<Pulse>, BoardError> {
    let (mut x, _, samples) = check.settle()?;
    check.threshold_m = MOTION_M.max(NOISE_FACTOR * noise_of(&samples) / (FAST_SAMPLES as f64).sqrt());
    // Toward the far side first, as the reading sees it.
    let first: i8 = if x <= stroke_m / 2.0 { 1 } else { -1 };
    let mut pulses = Vec::new();
    for direction in [first, -first] {
        let (p, after) = check.pulse(direction, x)?;
        x = after;
        pulses.push(p);
    }
    // One of them did not move: again the way that did not, from where the other left it.
    if let Some(direction) = match (pulses[0].moved, pulses[1].moved) {
        (false, true) => Some(first),
        (true, false) => Some(-first),
        _ => None,
    } {
        pulses.push(check.pulse(direction, x)?.0);
    }
    Ok(pulses)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pulse(direction: i8, motion_m: f64) -> Pulse {
        Pulse { direction, u_end_v: 0.3, seconds: 0.1, before_m: 0.1, after_m: 0.1 + motion_m, motion_m, moved: motion_m.abs() >= MOTION_M, settled: true }
    }

    #[test]
    fn a_slow_drift_is_not_noise() {
        let drift: Vec<f64> = (0..64).map(|k| 1e-5 * k as f64).collect();
        assert!(noise_of(&drift) < 1e-12, "{}", noise_of(&drift));
        let alternating: Vec<f64> = (0..64).map(|k| if k % 2 == 0 { 1e-4 } else { -1e-4 }).collect();
        assert!((noise_of(&alternating) / (2e-4 / std::f64::consts::SQRT_2) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn a_pulse_of_each_sign_that_moved_decides() {
        assert_eq!(verdict(&[pulse(1, 0.004), pulse(-1, -0.003)]), "ok");
        assert_eq!(verdict(&[pulse(-1, 0.004), pulse(1, -0.003)]), "reversed");
        // The first pulse pushed into a stop; the other two decide.
        assert_eq!(verdict(&[pulse(-1, 0.0), pulse(1, -0.005), pulse(-1, 0.004)]), "reversed");
        assert_eq!(verdict(&[pulse(1, 0.0), pulse(-1, -0.005), pulse(1, 0.004)]), "ok");
        assert_eq!(verdict(&[pulse(1, 0.004), pulse(-1, 0.003)]), "inconsistent");
        assert_eq!(verdict(&[pulse(1, 0.004), pulse(-1, 0.0), pulse(1, 0.0)]), "no motion");
        assert_eq!(verdict(&[pulse(1, 0.0002), pulse(-1, -0.0002)]), "no motion");
    }
}
