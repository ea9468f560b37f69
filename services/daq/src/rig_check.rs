//! `pneuservo rig check`: bring-up of a rig with the valves held in the safe state. Reads every
//! input at the loop period for a few seconds (per channel mean, σ, min/max in units and counts;
//! flags a rail, a reading outside the calibrated range, a constant channel), measures how late
//! the timer wakes at that period (the `clock_probe` measurement), and with `move` gives small,
//! bounded valve pulses each way to check the valve polarity ([`crate::polarity`]). The wiring
//! (channel flags, polarity) decides the verdict; the timer is reported apart, as a warning.

use pneuservo_core::config::daq::ChannelRole;
use pneuservo_core::config::params::Params;
use pneuservo_runtime::clock::safe_voltages;
use pneuservo_runtime::signals::{monotonic_ns, sleep_until_ns, tighten_timer_slack};
use pneuservo_runtime::stop::Stop;
use serde::Serialize;

use crate::board::{BoardError, DaqBoard};
use crate::polarity::check_polarity;
pub use crate::polarity::Polarity;

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ChannelStats {
    pub key: String,
    pub unit: String,
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    pub counts_mean: f64,
    pub counts_std: f64,
    pub counts_min: u32,
    pub counts_max: u32,
    pub maxdata: u32,
    /// `ok`, or what is wrong: `rail`, `out of range`, `constant`.
    pub flags: Vec<String>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TimerStats {
    pub period_us: f64,
    pub wakeups: u64,
    pub late_p50_us: f64,
    pub late_p99_us: f64,
    pub late_p999_us: f64,
    pub late_max_us: f64,
    pub late_over_half_period: u64,
    pub late_over_period: u64,
    /// `ok`, `marginal` (some wake-ups later than half a period) or `too late` (later than a period).
    pub verdict: String,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RigCheckReport {
    pub board: String,
    pub safe_valves_v: [f64; 2],
    pub seconds: f64,
    pub channels: Vec<ChannelStats>,
    pub timer: TimerStats,
    pub polarity: Option<Polarity>,
    /// The wiring: no channel flagged and, with `--move`, the polarity `ok`. Decides the exit code.
    pub wiring_ok: bool,
    /// The timer: no wake-up later than half a period. A warning only: it says how the PC keeps
    /// time at the loop period, not how the rig is wired.
    pub timer_ok: bool,
    /// What is not right but does not fail the check (the timer).
    pub warnings: Vec<String>,
    /// The same as `wiring_ok`.
    pub ok: bool,
}

fn stats(values: &[f64]) -> (f64, f64, f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, var.sqrt(), min, max)
}

fn quantile_us(sorted_ns: &[u64], q: f64) -> f64 {
    if sorted_ns.is_empty() {
        return 0.0;
    }
    sorted_ns[((sorted_ns.len() - 1) as f64 * q) as usize] as f64 / 1e3
}

/// Runs the check on an open board; the valves end in the safe state whatever happens.
pub fn rig_check(board: &mut DaqBoard, params: &Params, seconds: f64, move_valves: bool, stop: &Stop) -> Result<RigCheckReport, BoardError> {
    let (s1, s2) = safe_voltages(params.safety.safe_state);
    board.write(s1, s2)?;
    let result = measure(board, params, seconds, move_valves, stop);
    let safe = board.write(s1, s2);
    let mut report = result?;
    safe?;
    report.safe_valves_v = [s1, s2];
    Ok(report)
}

fn measure(board: &mut DaqBoard, params: &Params, seconds: f64, move_valves: bool, stop: &Stop) -> Result<RigCheckReport, BoardError> {
    tighten_timer_slack();
    let period_ns = params.period.ns;
    let cycles = ((seconds * 1e9) as u64 / period_ns).max(2);
    // Position, p1, p2 and the supply where there is a channel for it.
    let inputs: Vec<_> = board.inputs().iter().chain(board.supply()).copied().collect();
    let n = inputs.len();
    let mut units = vec![Vec::new(); n];
    let mut codes = vec![Vec::new(); n];
    let mut raw_min = vec![u32::MAX; n];
    let mut raw_max = vec![0u32; n];
    let mut maxdata = vec![0u32; n];
    let mut late = Vec::with_capacity(cycles as usize);
    let t0 = monotonic_ns() + period_ns;
    for k in 0..cycles {
        let deadline = t0 + k * period_ns;
        sleep_until_ns(deadline, stop);
        late.push(monotonic_ns().saturating_sub(deadline));
        let r = board.read()?;
        for (i, (value, raw)) in r.samples().enumerate() {
            units[i].push(value);
            codes[i].push(f64::from(raw.code));
            raw_min[i] = raw_min[i].min(raw.code);
            raw_max[i] = raw_max[i].max(raw.code);
            maxdata[i] = raw.maxdata;
        }
    }
    let mut channels = Vec::new();
    for (i, c) in inputs.iter().enumerate() {
        let (mean, std, min, max) = stats(&units[i]);
        let (counts_mean, counts_std, _, _) = stats(&codes[i]);
        let mut flags = Vec::new();
        if raw_min[i] == 0 || raw_max[i] >= maxdata[i] {
            flags.push("rail".to_string());
        }
        if min < c.valid_min || max > c.valid_max {
            flags.push("out of range".to_string());
        }
        if raw_min[i] == raw_max[i] {
            flags.push("constant".to_string());
        }
        channels.push(ChannelStats {
            key: c.role.key().to_string(),
            unit: c.role.unit().to_string(),
            mean,
            std,
            min,
            max,
            counts_mean,
            counts_std,
            counts_min: raw_min[i],
            counts_max: raw_max[i],
            maxdata: maxdata[i],
            flags,
        });
    }
    late.sort_unstable();
    let over = |ns: u64| late.iter().filter(|&&l| l > ns).count() as u64;
    let (over_half, over_period) = (over(period_ns / 2), over(period_ns));
    let timer = TimerStats {
        period_us: period_ns as f64 / 1e3,
        wakeups: late.len() as u64,
        late_p50_us: quantile_us(&late, 0.5),
        late_p99_us: quantile_us(&late, 0.99),
        late_p999_us: quantile_us(&late, 0.999),
        late_max_us: quantile_us(&late, 1.0),
        late_over_half_period: over_half,
        late_over_period: over_period,
        verdict: if over_period > 0 { "too late" } else if over_half > 0 { "marginal" } else { "ok" }.to_string(),
    };
    let polarity = if move_valves { Some(check_polarity(board, params, stop)?) } else { None };
    let wiring_ok = channels.iter().all(|c| c.flags.is_empty()) && polarity.as_ref().is_none_or(|p| p.verdict == "ok");
    let timer_ok = timer.verdict == "ok";
    let mut warnings = Vec::new();
    if !timer_ok {
        warnings.push(format!(
            "timer {}: {} of {} wake-ups later than half the {:.0} µs period (max {:.0} µs); the loop would miss cycles: see docs/timing.md (isolated CPU, SCHED_FIFO)",
            timer.verdict, timer.late_over_half_period, timer.wakeups, timer.period_us, timer.late_max_us
        ));
    }
    let seconds = cycles as f64 * params.period.s;
    Ok(RigCheckReport { board: board.describe(), safe_valves_v: [0.0; 2], seconds, channels, timer, polarity, wiring_ok, timer_ok, warnings, ok: wiring_ok })
}

/// How a channel's values are shown: scale from SI, unit, decimals of the mean and of σ.
fn display_unit(key: &str) -> (f64, &'static str, usize, usize) {
    if key == ChannelRole::Position.key() {
        (1e3, "mm", 3, 4)
    } else {
        (1e-3, "kPa", 2, 3)
    }
}

impl RigCheckReport {
    /// The table a terminal shows (positions in mm, pressures in kPa absolute, σ in the same unit).
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "board {}: valves held at {:.2} / {:.2} V, {:.1} s at the loop period\n{:<13} {:>14} {:>14} {:>14} {:>14}   {:>22}  verdict\n",
            self.board, self.safe_valves_v[0], self.safe_valves_v[1], self.seconds, "channel", "mean", "σ", "min", "max", "counts mean/σ/min/max"
        );
        for c in &self.channels {
            let verdict = if c.flags.is_empty() { "ok".to_string() } else { c.flags.join(", ").to_uppercase() };
            let (scale, unit, d, ds) = display_unit(&c.key);
            let cell = |v: f64, d: usize| format!("{:>10.d$} {unit:<3}", v * scale);
            s += &format!(
                "{:<13} {} {} {} {}   {:>7.1}/{:>4.1}/{:>4}/{:>4} of {}  {verdict}\n",
                c.key,
                cell(c.mean, d),
                cell(c.std, ds),
                cell(c.min, d),
                cell(c.max, d),
                c.counts_mean,
                c.counts_std,
                c.counts_min,
                c.counts_max,
                c.maxdata
            );
        }
        let t = &self.timer;
        s += &format!(
            "timer at {:.0} µs: {} wake-ups, late p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; > half a period {}, > a period {}: {}\n",
            t.period_us, t.wakeups, t.late_p50_us, t.late_p99_us, t.late_p999_us, t.late_max_us, t.late_over_half_period, t.late_over_period, t.verdict.to_uppercase()
        );
        if let Some(p) = &self.polarity {
            for q in &p.pulses {
                s += &format!(
                    "  pulse {} to {:+.2} V in {:.2} s: {:.2} mm -> {:.2} mm, moved {:+.2} mm{}\n",
                    if q.direction > 0 { "extend " } else { "retract" },
                    q.u_end_v,
                    q.seconds,
                    q.before_m * 1e3,
                    q.after_m * 1e3,
                    q.motion_m * 1e3,
                    if q.settled { "" } else { " (still moving)" }
                );
            }
            s += &format!(
                "valve polarity (a pulse must move {:.2} mm): extend moved {:+.2} mm, retract moved {:+.2} mm: {}\n",
                p.threshold_m * 1e3,
                p.extend_motion_m * 1e3,
                p.retract_motion_m * 1e3,
                p.verdict.to_uppercase()
            );
        }
        for w in &self.warnings {
            s += &format!("warning: {w}\n");
        }
        s += if self.wiring_ok { "rig check: wiring OK\n" } else { "rig check: WIRING FLAGGED, see above\n" };
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(key: &str, unit: &str, mean: f64, std: f64) -> ChannelStats {
        ChannelStats {
            key: key.into(),
            unit: unit.into(),
            mean,
            std,
            min: mean - 3.0 * std,
            max: mean + 3.0 * std,
            counts_mean: 2048.0,
            counts_std: 0.5,
            counts_min: 2047,
            counts_max: 2049,
            maxdata: 4095,
            flags: vec![],
        }
    }

    fn report(timer_verdict: &str) -> RigCheckReport {
        RigCheckReport {
            board: "sim".into(),
            safe_valves_v: [2.5, 2.5],
            seconds: 1.0,
            channels: vec![channel("daq.position", "m", 0.1234567, 2.1e-5), channel("daq.p1", "Pa", 100_123.456789, 312.5)],
            timer: TimerStats {
                period_us: 1160.0,
                wakeups: 862,
                late_p50_us: 60.0,
                late_p99_us: 900.0,
                late_p999_us: 1500.0,
                late_max_us: 2000.0,
                late_over_half_period: 12,
                late_over_period: 3,
                verdict: timer_verdict.into(),
            },
            polarity: None,
            wiring_ok: true,
            timer_ok: timer_verdict == "ok",
            warnings: if timer_verdict == "ok" { vec![] } else { vec!["timer too late".into()] },
            ok: true,
        }
    }

    #[test]
    fn the_table_shows_mm_and_kpa_with_the_unit_of_sigma() {
        let text = report("ok").to_text();
        let p = text.lines().find(|l| l.starts_with("daq.position")).expect("position row");
        assert!(p.contains("123.457 mm") && p.contains("0.0210 mm"), "{p}");
        let p1 = text.lines().find(|l| l.starts_with("daq.p1")).expect("p1 row");
        assert!(p1.contains("100.12 kPa") && p1.contains("0.312 kPa"), "{p1}");
        assert!(!p1.contains("100123.456"), "no pascals to 6 decimals: {p1}");
    }

    #[test]
    fn a_late_timer_is_a_warning_apart_from_the_wiring_verdict() {
        let text = report("too late").to_text();
        assert!(text.contains("warning: timer too late") && text.ends_with("rig check: wiring OK\n"), "{text}");
        let json = serde_json::to_value(report("too late")).expect("json");
        assert_eq!((json["wiring_ok"].as_bool(), json["timer_ok"].as_bool(), json["ok"].as_bool()), (Some(true), Some(false), Some(true)));
    }
}
