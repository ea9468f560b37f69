//! The figures of docs/design.md §5: one definition for tests, benchmarks and the report.

use serde::Serialize;

use crate::trajectory::MetricShape;

/// What the metrics need of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricSample {
    pub t_s: f64,
    /// Reference x1d, m.
    pub x_ref_m: f64,
    /// Position, m: the true one where a simulator ran, else the measured one.
    pub x_m: f64,
    /// Command after saturation, V.
    pub u_v: f64,
    pub saturated: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// 10 %-90 % rise time of the (final) step, s; None for sines or when never reached.
    pub rise_time_s: Option<f64>,
    /// Steady-state peak |error|, m.
    pub ss_peak_error_m: f64,
    /// Steady-state RMS error, m.
    pub ss_rms_error_m: f64,
    /// Mean |u_k - u_{k-1}| in the steady-state window, V.
    pub mean_abs_du_v: f64,
    /// Fraction of saturated samples in the steady-state window.
    pub saturated_fraction: f64,
    pub cycles: usize,
    /// The end of the run's last cycle, s.
    pub end_s: f64,
    /// Length of the steady-state window, s.
    pub window_s: f64,
    /// Set when the run (or the time since the trajectory in force started) is shorter than the
    /// trajectory needs: the window then lies in the transient and is no steady state.
    pub short_run: Option<ShortRun>,
}

/// A run too short for its trajectory's steady state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShortRun {
    /// How long the trajectory in force ran, s.
    pub ran_s: f64,
    /// How long it needs: its transient plus the window (the trajectory's default length), s.
    pub needs_s: f64,
}

impl std::fmt::Display for ShortRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the trajectory ran {:.3} s, shorter than the {:.3} s it needs (transient + steady-state window): the window lies in the transient, not in the steady state",
            self.ran_s, self.needs_s
        )
    }
}

/// The metrics as `--json` prints them (docs/design.md §7): errors in mm, plus cycles and wall time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricsSummary {
    pub rise_time_s: Option<f64>,
    pub ss_peak_error_mm: f64,
    pub ss_rms_error_mm: f64,
    pub mean_abs_du_v: f64,
    pub saturated_fraction: f64,
    pub cycles: u64,
    pub wall_s: f64,
    /// False when the run was shorter than its trajectory needs ([`ShortRun`]).
    pub steady_state_valid: bool,
    /// Why not, in words (null when valid).
    pub steady_state_warning: Option<String>,
}

impl Metrics {
    /// The summary of a run of `cycles` cycles that took `wall_s` seconds of wall time.
    pub fn summary(&self, cycles: u64, wall_s: f64) -> MetricsSummary {
        MetricsSummary {
            rise_time_s: self.rise_time_s,
            ss_peak_error_mm: self.ss_peak_error_m * 1e3,
            ss_rms_error_mm: self.ss_rms_error_m * 1e3,
            mean_abs_du_v: self.mean_abs_du_v,
            saturated_fraction: self.saturated_fraction,
            cycles,
            wall_s,
            steady_state_valid: self.short_run.is_none(),
            steady_state_warning: self.short_run.map(|r| r.to_string()),
        }
    }

    /// Marks the metrics as no steady state if the trajectory in force, started at `since_s`,
    /// ran less than the `needs_s` it needs (its default length) before the run's end.
    pub fn require_length(mut self, since_s: f64, needs_s: f64, ts_s: f64) -> Metrics {
        let ran_s = self.end_s - since_s;
        // Half a period of slack for the rounding of the run's cycle count.
        if ran_s < needs_s - 0.5 * ts_s {
            self.short_run = Some(ShortRun { ran_s, needs_s });
        }
        self
    }
}

/// Steady-state window length for a shape: steps the last 1 s, sines the last two full periods.
pub fn window_s(shape: &MetricShape) -> f64 {
    match shape {
        MetricShape::Step { .. } => 1.0,
        MetricShape::Sine { period_s } => 2.0 * period_s,
    }
}

fn first_crossing(samples: &[MetricSample], after_s: f64, level: f64, rising: bool) -> Option<f64> {
    samples
        .iter()
        .filter(|s| s.t_s >= after_s)
        .find(|s| if rising { s.x_m >= level } else { s.x_m <= level })
        .map(|s| s.t_s)
}

/// Computes the metrics of a run of `samples` (one per cycle, period `ts_s`, in time order).
/// The window is the last [`window_s`] of time, read from the samples' cycle times: cycles
/// missing from the run (missed, left out) do not move it into the past.
pub fn compute(samples: &[MetricSample], shape: &MetricShape, ts_s: f64) -> Metrics {
    // The end of the last cycle: cycle k covers [k Ts, (k + 1) Ts).
    let end_s = samples.iter().map(|s| s.t_s).fold(f64::NEG_INFINITY, f64::max) + ts_s;
    let end_s = if end_s.is_finite() { end_s } else { 0.0 };
    let window = window_s(shape);
    // Half a period of slack so that rounding of k·Ts never drops the first sample of the window.
    let start_s = end_s - window - 0.5 * ts_s;
    let in_window: Vec<&MetricSample> = samples.iter().filter(|s| s.t_s > start_s).collect();
    let error = |s: &MetricSample| match shape {
        MetricShape::Step { to_m, .. } => s.x_m - to_m,
        MetricShape::Sine { .. } => s.x_m - s.x_ref_m,
    };
    let n = in_window.len().max(1) as f64;
    let ss_peak_error_m = in_window.iter().map(|s| error(s).abs()).fold(0.0, f64::max);
    let ss_rms_error_m = (in_window.iter().map(|s| error(s).powi(2)).sum::<f64>() / n).sqrt();
    let du: Vec<f64> = in_window.windows(2).map(|w| (w[1].u_v - w[0].u_v).abs()).collect();
    let mean_abs_du_v = if du.is_empty() { 0.0 } else { du.iter().sum::<f64>() / du.len() as f64 };
    let saturated_fraction = in_window.iter().filter(|s| s.saturated).count() as f64 / n;
    let rise_time_s = match shape {
        MetricShape::Step { from_m, to_m, at_s } => {
            let d = to_m - from_m;
            let rising = d >= 0.0;
            let t10 = first_crossing(samples, *at_s, from_m + 0.1 * d, rising);
            let t90 = first_crossing(samples, *at_s, from_m + 0.9 * d, rising);
            match (t10, t90) {
                (Some(a), Some(b)) if d != 0.0 => Some(b - a),
                _ => None,
            }
        }
        MetricShape::Sine { .. } => None,
    };
    Metrics { rise_time_s, ss_peak_error_m, ss_rms_error_m, mean_abs_du_v, saturated_fraction, cycles: samples.len(), window_s: window, end_s, short_run: None }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_metrics_on_a_known_response() {
        let ts = 0.001;
        // Linear rise from 0 to 0.2 over 1 s, then held 1 mm short with a +-0.5 V dither.
        let samples: Vec<MetricSample> = (0..3000)
            .map(|k| {
                let t = f64::from(k) * ts;
                let x = if t < 1.0 { 0.2 * t } else { 0.199 };
                MetricSample { t_s: t, x_ref_m: 0.2, x_m: x, u_v: if k % 2 == 0 { 0.5 } else { -0.5 }, saturated: k % 4 == 0 }
            })
            .collect();
        let m = compute(&samples, &MetricShape::Step { from_m: 0.0, to_m: 0.2, at_s: 0.0 }, ts);
        assert!((m.rise_time_s.expect("rises") - 0.8).abs() < 2e-3);
        assert!((m.ss_peak_error_m - 0.001).abs() < 1e-12);
        assert!((m.ss_rms_error_m - 0.001).abs() < 1e-12);
        assert!((m.mean_abs_du_v - 1.0).abs() < 1e-12);
        assert!((m.saturated_fraction - 0.25).abs() < 1e-3);
        assert_eq!(m.cycles, 3000);
    }

    #[test]
    fn sine_metrics_use_the_last_two_periods() {
        let ts = 0.001;
        let f = 0.5;
        let samples: Vec<MetricSample> = (0..6000)
            .map(|k| {
                let t = f64::from(k) * ts;
                let r = 0.15 + 0.1 * (std::f64::consts::TAU * f * t).sin();
                // Large error in the first 2 s, a 2 mm amplitude sine error afterwards.
                let e = if t < 2.0 { 0.05 } else { 0.002 * (std::f64::consts::TAU * f * t).cos() };
                MetricSample { t_s: t, x_ref_m: r, x_m: r + e, u_v: 0.0, saturated: false }
            })
            .collect();
        let m = compute(&samples, &MetricShape::Sine { period_s: 2.0 }, ts);
        assert_eq!(m.window_s, 4.0);
        assert!((m.ss_peak_error_m - 0.002).abs() < 1e-9);
        assert!((m.ss_rms_error_m - 0.002 / 2f64.sqrt()).abs() < 1e-6);
        assert!(m.rise_time_s.is_none());
    }

    #[test]
    fn the_window_is_the_last_second_of_time_even_with_missed_cycles() {
        let ts = 0.001;
        // 10 s of a step held at 0.2 m, with 2 mm of error from 5 s to 8.5 s, and the cycles of
        // 8.5 s to 9.5 s missing (a fault): the last second of time holds only 0.5 s of samples,
        // all of them on target; a window of the last 1000 samples would reach into the fault.
        let samples: Vec<MetricSample> = (0..10_000)
            .map(|k| f64::from(k) * ts)
            .filter(|t| !(8.5..9.5).contains(t))
            .map(|t| {
                let x = if (5.0..8.5).contains(&t) { 0.202 } else { 0.2 };
                MetricSample { t_s: t, x_ref_m: 0.2, x_m: x, u_v: 0.0, saturated: false }
            })
            .collect();
        let m = compute(&samples, &MetricShape::Step { from_m: 0.2, to_m: 0.2, at_s: 0.0 }, ts);
        assert!(m.ss_peak_error_m < 1e-12, "the window reached back to {}", m.ss_peak_error_m);
        assert!((m.end_s - 10.0).abs() < 1e-9);
    }

    #[test]
    fn a_run_shorter_than_its_trajectory_needs_is_no_steady_state() {
        let ts = 0.001;
        let samples: Vec<MetricSample> =
            (0..20_000).map(|k| MetricSample { t_s: f64::from(k) * ts, x_ref_m: 0.0, x_m: 0.0, u_v: 0.0, saturated: false }).collect();
        let m = compute(&samples, &MetricShape::Sine { period_s: 10.0 }, ts);
        let short = m.require_length(0.0, 30.0, ts);
        assert_eq!(short.short_run, Some(ShortRun { ran_s: m.end_s, needs_s: 30.0 }));
        assert!(!short.summary(20_000, 1.0).steady_state_valid);
        assert!(short.short_run.expect("short").to_string().contains("transient"));
        // Long enough, to the cycle; and a trajectory that started late is judged from its start.
        assert_eq!(m.require_length(0.0, 20.0, ts).short_run, None);
        assert!(m.require_length(5.0, 20.0, ts).short_run.is_some());
    }
}
