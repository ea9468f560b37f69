//! `pneuservo rig check`: bring-up of a rig with the valves held in the safe state. Reads every
//! input at the loop period for a few seconds (per channel mean, σ, min/max in units and counts;
//! flags a rail, a reading outside the calibrated range, a constant channel), measures how late
//! the timer wakes at that period (the `clock_probe` measurement), and with `move` gives a small,
//! bounded valve pulse each way to check the valve polarity.

use pneuservo_core::gas::VALVE_NEUTRAL_V;
use pneuservo_core::params::Params;
use pneuservo_runtime::clock::safe_voltages;
use pneuservo_runtime::signals::{monotonic_ns, sleep_until_ns, tighten_timer_slack};
use serde::Serialize;

use crate::board::{BoardError, DaqBoard};

/// Valve command of the polarity pulse, V around 2.5 (u1 = 2.5 + u, u2 = 2.5 - u).
pub const PULSE_U_V: f64 = 0.3;
/// Length of each pulse, s.
pub const PULSE_S: f64 = 0.05;
/// The motion a pulse must cause to count, m.
pub const PULSE_MIN_MOTION_M: f64 = 0.0005;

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
pub struct Polarity {
    pub extend_motion_m: f64,
    pub retract_motion_m: f64,
    /// `ok`, `reversed` or `no motion`.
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
    /// No channel flagged, timer ok, polarity ok (when checked).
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

/// Reads the position for `seconds` with the valves at `u`, returning its last mean minus its first.
fn pulse(board: &mut DaqBoard, u_v: f64, seconds: f64) -> Result<f64, BoardError> {
    let x0 = board.read()?.sensors.position_m;
    board.write(VALVE_NEUTRAL_V + u_v, VALVE_NEUTRAL_V - u_v)?;
    std::thread::sleep(std::time::Duration::from_secs_f64(seconds));
    let x1 = board.read()?.sensors.position_m;
    Ok(x1 - x0)
}

/// Runs the check on an open board; the valves end in the safe state whatever happens.
pub fn rig_check(board: &mut DaqBoard, params: &Params, seconds: f64, move_valves: bool) -> Result<RigCheckReport, BoardError> {
    let (s1, s2) = safe_voltages(params.safety.safe_state);
    board.write(s1, s2)?;
    let result = measure(board, params, seconds, move_valves);
    let safe = board.write(s1, s2);
    let mut report = result?;
    safe?;
    report.safe_valves_v = [s1, s2];
    Ok(report)
}

fn measure(board: &mut DaqBoard, params: &Params, seconds: f64, move_valves: bool) -> Result<RigCheckReport, BoardError> {
    tighten_timer_slack();
    let period_ns = params.period.ns;
    let cycles = ((seconds * 1e9) as u64 / period_ns).max(2);
    let mut units: [Vec<f64>; 3] = Default::default();
    let mut codes: [Vec<f64>; 3] = Default::default();
    let mut raw_min = [u32::MAX; 3];
    let mut raw_max = [0u32; 3];
    let mut maxdata = [0u32; 3];
    let mut late = Vec::with_capacity(cycles as usize);
    let t0 = monotonic_ns() + period_ns;
    for k in 0..cycles {
        let deadline = t0 + k * period_ns;
        sleep_until_ns(deadline);
        late.push(monotonic_ns().saturating_sub(deadline));
        let r = board.read()?;
        let values = [r.sensors.position_m, r.sensors.p1_pa, r.sensors.p2_pa];
        for i in 0..3 {
            units[i].push(values[i]);
            codes[i].push(f64::from(r.raw[i].code));
            raw_min[i] = raw_min[i].min(r.raw[i].code);
            raw_max[i] = raw_max[i].max(r.raw[i].code);
            maxdata[i] = r.raw[i].maxdata;
        }
    }
    let mut channels = Vec::new();
    for (i, c) in board.inputs().iter().enumerate() {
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
    let polarity = if move_valves {
        let (s1, s2) = safe_voltages(params.safety.safe_state);
        let extend = pulse(board, PULSE_U_V, PULSE_S)?;
        board.write(s1, s2)?;
        let retract = pulse(board, -PULSE_U_V, PULSE_S)?;
        board.write(s1, s2)?;
        let verdict = if extend > PULSE_MIN_MOTION_M && retract < -PULSE_MIN_MOTION_M {
            "ok"
        } else if extend < -PULSE_MIN_MOTION_M && retract > PULSE_MIN_MOTION_M {
            "reversed"
        } else {
            "no motion"
        };
        Some(Polarity { extend_motion_m: extend, retract_motion_m: retract, verdict: verdict.to_string() })
    } else {
        None
    };
    let ok = channels.iter().all(|c| c.flags.is_empty()) && timer.verdict == "ok" && polarity.as_ref().is_none_or(|p| p.verdict == "ok");
    Ok(RigCheckReport { board: board.describe(), safe_valves_v: [0.0; 2], seconds: cycles as f64 * params.period.s, channels, timer, polarity, ok })
}

impl RigCheckReport {
    /// The table a terminal shows.
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "board {}: valves held at {:.2} / {:.2} V, {:.1} s at the loop period\n{:<13} {:>14} {:>12} {:>14} {:>14}   {:>22}  verdict\n",
            self.board, self.safe_valves_v[0], self.safe_valves_v[1], self.seconds, "channel", "mean", "σ", "min", "max", "counts mean/σ/min/max"
        );
        for c in &self.channels {
            let verdict = if c.flags.is_empty() { "ok".to_string() } else { c.flags.join(", ").to_uppercase() };
            s += &format!(
                "{:<13} {:>12.6} {:<1} {:>12.3e} {:>12.6} {:>12.6}   {:>7.1}/{:>4.1}/{:>4}/{:>4} of {}  {verdict}\n",
                c.key, c.mean, c.unit, c.std, c.min, c.max, c.counts_mean, c.counts_std, c.counts_min, c.counts_max, c.maxdata
            );
        }
        let t = &self.timer;
        s += &format!(
            "timer at {:.0} µs: {} wake-ups, late p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs; > half a period {}, > a period {}: {}\n",
            t.period_us, t.wakeups, t.late_p50_us, t.late_p99_us, t.late_p999_us, t.late_max_us, t.late_over_half_period, t.late_over_period, t.verdict.to_uppercase()
        );
        if let Some(p) = &self.polarity {
            s += &format!(
                "valve polarity: +{PULSE_U_V} V for {PULSE_S} s moved {:+.2} mm, -{PULSE_U_V} V moved {:+.2} mm: {}\n",
                p.extend_motion_m * 1e3,
                p.retract_motion_m * 1e3,
                p.verdict.to_uppercase()
            );
        }
        s += if self.ok { "rig check: OK\n" } else { "rig check: see the flags above\n" };
        s
    }
}
