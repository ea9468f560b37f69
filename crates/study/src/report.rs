//! The reproduction report, as Markdown.

use std::fmt::Write;

use pneuservo_core::config::ControllerKind;
use pneuservo_core::config::params::DEFAULT_SUBSTEPS;

use crate::figures::Figure;
use crate::reproduce::{Outcome, Reproduction, Scenario, Variant};

/// The paper's simulation figures (docs/design.md §8): (rise new, rise MSS, peak new mm, peak MSS mm).
fn paper_simulation(scenario: Scenario, value: f64) -> Option<(Option<f64>, Option<f64>, f64, f64)> {
    match scenario {
        Scenario::Step => Some((Some(0.26), Some(0.5), 0.5, 1.0)),
        Scenario::Steps => Some((None, None, 0.5, 1.0)),
        Scenario::Sine if value == 0.1 => Some((None, None, 1.5, 4.8)),
        Scenario::Sine if value == 0.5 => Some((None, None, 2.8, 6.5)),
        Scenario::Sine if value == 1.0 => Some((None, None, 4.5, 7.8)),
        _ => None,
    }
}

fn opt_s(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.3}"))
}

fn mm(v: f64) -> String {
    format!("{:.3}", v * 1e3)
}

fn label(scenario: Scenario, value: f64) -> String {
    match scenario {
        Scenario::Step | Scenario::Steps => format!("step {value} m"),
        Scenario::Sine | Scenario::Frequency => format!("sine 0.1 m, {value} Hz"),
        Scenario::Amplitude => format!("sine {value} m, 0.1 Hz"),
    }
}

fn pair(r: &Reproduction, case: usize, v: Variant) -> Option<(&Outcome, &Outcome)> {
    Some((r.find(case, v, ControllerKind::Lugre)?, r.find(case, v, ControllerKind::Mss)?))
}

fn scenario_table(out: &mut String, r: &Reproduction, v: Variant, with_failure_columns: bool) {
    let _ = write!(out, "| scenario | rise new [s] | rise MSS [s] | paper rise new / MSS | ss peak new [mm] | ss peak MSS [mm] | paper ss peak new / MSS [mm] | ss RMS new [mm] | ss RMS MSS [mm] |");
    if with_failure_columns {
        let _ = write!(out, " saturated new / MSS | max abs F̂ [N] |");
    }
    out.push('\n');
    let _ = write!(out, "|---|---|---|---|---|---|---|---|---|");
    if with_failure_columns {
        let _ = write!(out, "---|---|");
    }
    out.push('\n');
    for scenario in [Scenario::Step, Scenario::Steps, Scenario::Sine] {
        for (i, c) in r.cases_of(scenario) {
            let Some((new, mss)) = pair(r, i, v) else { continue };
            let paper = paper_simulation(scenario, c.value);
            let (paper_rise, paper_peak) = match paper {
                Some((rn, rm, pn, pm)) => (
                    match (rn, rm) {
                        (Some(a), Some(b)) => format!("{a} / {b}"),
                        _ => "-".into(),
                    },
                    format!("{pn} / {pm}"),
                ),
                None => ("-".into(), "-".into()),
            };
            let _ = write!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                label(scenario, c.value),
                opt_s(new.metrics.rise_time_s),
                opt_s(mss.metrics.rise_time_s),
                paper_rise,
                mm(new.metrics.ss_peak_error_m),
                mm(mss.metrics.ss_peak_error_m),
                paper_peak,
                mm(new.metrics.ss_rms_error_m),
                mm(mss.metrics.ss_rms_error_m)
            );
            if with_failure_columns {
                let _ = write!(
                    out,
                    " {:.1} % / {:.1} % | {:.0} |",
                    new.metrics.saturated_fraction * 100.0,
                    mss.metrics.saturated_fraction * 100.0,
                    new.max_abs_friction_hat_n
                );
            }
            out.push('\n');
        }
    }
}

fn sweep_table(out: &mut String, r: &Reproduction, scenario: Scenario, column: &str) {
    let _ = writeln!(out, "| {column} | peak/2A new | peak/2A MSS | RMS/2A new | RMS/2A MSS | rig: peak/2A new | rig: peak/2A MSS | rig: RMS/2A new | rig: RMS/2A MSS | rig: peak new [mm] |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|");
    let ideal = Variant::IDEAL;
    let rig = Variant::RIG;
    for (i, c) in r.cases_of(scenario) {
        let (Some((n, m)), Some((rn, rm))) = (pair(r, i, ideal), pair(r, i, rig)) else { continue };
        let stroke = match c.trajectory {
            pneuservo_core::trajectory::Trajectory::Sine { amplitude_m, .. } => 2.0 * amplitude_m,
            _ => continue,
        };
        let pct = |v: f64| format!("{:.2} %", v / stroke * 100.0);
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.value,
            pct(n.metrics.ss_peak_error_m),
            pct(m.metrics.ss_peak_error_m),
            pct(n.metrics.ss_rms_error_m),
            pct(m.metrics.ss_rms_error_m),
            pct(rn.metrics.ss_peak_error_m),
            pct(rm.metrics.ss_peak_error_m),
            pct(rn.metrics.ss_rms_error_m),
            pct(rm.metrics.ss_rms_error_m),
            mm(rn.metrics.ss_peak_error_m)
        );
    }
}

/// Scenarios where MSS + LuGre does not have the lower steady-state peak error.
pub fn lugre_not_better(r: &Reproduction, v: Variant) -> Vec<String> {
    let mut worse = Vec::new();
    for (i, c) in r.cases.iter().enumerate() {
        if let Some((new, mss)) = pair(r, i, v) {
            if new.metrics.ss_peak_error_m >= mss.metrics.ss_peak_error_m {
                worse.push(c.trajectory.to_string());
            }
        }
    }
    worse
}

fn literal_gain_facts(r: &Reproduction) -> (f64, f64, f64) {
    let v = Variant::LITERAL;
    let of_variant = || r.outcomes.iter().filter(move |o| o.variant == v);
    let min_sat = of_variant().map(|o| o.metrics.saturated_fraction).fold(1.0, f64::min);
    let min_fhat = of_variant().filter(|o| o.controller == ControllerKind::Lugre).map(|o| o.max_abs_friction_hat_n).fold(f64::MAX, f64::min);
    let ratio = of_variant().map(|o| o.gains.tau3_n_per_s / o.gains.theta3_n * f64::from(r.period_us) * 1e-6).fold(f64::MAX, f64::min);
    (min_sat, min_fhat, ratio)
}

pub fn markdown(r: &Reproduction, figures: &[Figure], robust: &str, rig_sections: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# pneuservo: reproduction of the paper's scenarios\n");
    let _ = writeln!(
        out,
        "Generated by `pneuservo reproduce`: {} results ({} scenarios x 2 controllers x 7 variants of gains, sensors and estimator) from {} distinct runs, {} control cycles of {} µs with {} RK4 substeps each, {:.1} s wall. \"new\" is MSS + LuGre compensator, \"MSS\" the plain multiple-surface sliding controller. Errors are of the true piston position. Steady state: the last 1 s of a step run, the last two periods of a sine.\n",
        r.outcomes.len(),
        r.cases.len(),
        r.simulated_runs,
        r.cycles,
        r.period_us,
        DEFAULT_SUBSTEPS,
        r.wall_s
    );
    for (title, v, fail_cols, note) in [
        (
            "Auto design, ideal sensors (the default profile)",
            Variant::AUTO,
            false,
            "Rates from the loop's delays (`pneuservo design`), B(x, p, sign u) instead of B̂, the friction estimate fed forward, F̂ bounded; measured velocity.",
        ),
        (
            "Rig stand-in, auto design",
            Variant::RIG_AUTO,
            true,
            "Rig sensors (12-bit ADC/DAC, noise, 3 ms valve lag, one period of dead time), the auto design for those delays, Kalman velocity estimator (the default without a velocity sensor). The paper's experiment on its rig: 0.1 Hz sine 4.8 mm new / 8.4 mm MSS, step 0.5 / 1 mm.",
        ),
        (
            "Tuned gains, ideal sensors",
            Variant::IDEAL,
            false,
            "τ3/θ3 = 1000 /s, τz = 50 /s, θ and γ as in the paper; measured velocity.",
        ),
        (
            "The paper's literal gains, ideal sensors",
            Variant::LITERAL,
            true,
            "τ3 from Eq. (36) as printed and τz = 5000 /s.",
        ),
        (
            "Rig stand-in: tuned gains, rig sensors, differentiator",
            Variant::RIG,
            false,
            "12-bit ADC/DAC, sensor noise, 3 ms valve lag, one period of dead time, velocity from a causal 30 Hz differentiator. The paper columns are its simulation figures; its experiment is compared below.",
        ),
        ("Rig stand-in with the paper's literal gains", Variant::RIG_LITERAL, true, ""),
        (
            "Rig stand-in with our Kalman velocity estimator (not in the paper)",
            Variant::RIG_KALMAN,
            false,
            "Tuned gains, rig sensors; the velocity comes from a Kalman filter on [x, v, d] driven by the measured force p1 A1 - p2 A2 instead of a differentiator.",
        ),
    ] {
        let _ = writeln!(out, "## {title}\n");
        if !note.is_empty() {
            let _ = writeln!(out, "{note}\n");
        }
        scenario_table(&mut out, r, v, fail_cols);
        let worse = lugre_not_better(r, v);
        if worse.is_empty() {
            let _ = writeln!(out, "\nMSS + LuGre has the lower steady-state peak error in every scenario ({} of {}).\n", r.cases.len(), r.cases.len());
        } else {
            let _ = writeln!(out, "\nMSS + LuGre does **not** have the lower steady-state peak error in {} of {} scenarios: {}.\n", worse.len(), r.cases.len(), worse.join(", "));
        }
    }
    let (min_sat, min_fhat, ratio) = literal_gain_facts(r);
    let _ = writeln!(out, "## Where the paper's literal gains fail\n");
    let _ = writeln!(
        out,
        "With the paper's gains, τ3/θ3 · Ts >= {ratio:.0}: one period's worth of s3 feedback is worth more than a thousand times the valve range, so the command is a sampled relay. In every run with these gains at least {:.1} % of the steady-state samples are saturated. And τz = 5000 /s drives the friction estimate far beyond any physical friction (the true one never exceeds the 30 N break-away force plus viscous friction): in every MSS + LuGre run max |F̂| >= {min_fhat:.0} N. The compensator then injects a large wrong force, so with the literal τz the \"new\" controller is worse than plain MSS (tables above). The paper's Eq. (43) bound τz < 2 α2 σ0 / q does not prevent this: it only keeps the Lyapunov argument, while the observer's error dynamics are driven by τz s1 with s1 in a relay-chattering loop.\n",
        min_sat * 100.0
    );
    let _ = writeln!(out, "## Rig stand-in against the paper's experiment\n");
    let _ = writeln!(out, "| figure | ours new, auto | ours MSS, auto | ours new, tuned | ours MSS, tuned | ours new, tuned + Kalman | ours MSS, tuned + Kalman | paper experiment new / MSS |\n|---|---|---|---|---|---|---|---|");
    let row = |out: &mut String, name: &str, case: Option<usize>, f: &dyn Fn(&Outcome) -> String, paper: &str| {
        let Some(i) = case else { return };
        if let (Some((an, am)), Some((n, m)), Some((kn, km))) = (pair(r, i, Variant::RIG_AUTO), pair(r, i, Variant::RIG), pair(r, i, Variant::RIG_KALMAN)) {
            let _ = writeln!(out, "| {name} | {} | {} | {} | {} | {} | {} | {paper} |", f(an), f(am), f(n), f(m), f(kn), f(km));
        }
    };
    let sine = r.cases_of(Scenario::Sine).find(|(_, c)| c.value == 0.1).map(|(i, _)| i);
    let step = r.cases_of(Scenario::Step).next().map(|(i, _)| i);
    row(&mut out, "sine 0.1 Hz ss peak [mm]", sine, &|o| mm(o.metrics.ss_peak_error_m), "4.8 / 8.4");
    row(&mut out, "sine 0.1 Hz ss RMS [mm]", sine, &|o| mm(o.metrics.ss_rms_error_m), "2.1 / 3.7");
    row(&mut out, "step 0.25 m ss peak [mm]", step, &|o| mm(o.metrics.ss_peak_error_m), "0.5 / 1");
    row(&mut out, "step 0.25 m rise [s]", step, &|o| opt_s(o.metrics.rise_time_s), "0.2 / 0.3");
    let min_amp = |v: Variant| {
        r.cases_of(Scenario::Amplitude)
            .filter_map(|(i, c)| r.find(i, v, ControllerKind::Lugre).map(|n| (n.metrics.ss_peak_error_m, c.value)))
            .fold((f64::MAX, 0.0), |a, b| if b.0 < a.0 { b } else { a })
    };
    let (a, d, k) = (min_amp(Variant::RIG_AUTO), min_amp(Variant::RIG), min_amp(Variant::RIG_KALMAN));
    let _ = writeln!(
        out,
        "| minimal sine ss peak, new [mm] (at A) | {} (A = {} m) | | {} (A = {} m) | | {} (A = {} m) | | 2.2 (A = 0.01 m) |\n",
        mm(a.0),
        a.1,
        mm(d.0),
        d.1,
        mm(k.0),
        k.1
    );
    let _ = writeln!(
        out,
        "The stand-in is harsher than the paper's rig: its velocity comes from a causal filter (the paper filtered offline, acausally), whose ~7 ms group delay at 30 Hz, with the valve lag and dead time, leaves both controllers in a saturated limit cycle. Our Kalman estimator, which uses the measured pressures as the force input instead of differentiating the position, removes most of that delay and brings the stand-in to the paper's experimental figures; the remaining chatter comes from the valve lag and dead time against τ3/θ3 = 1000 /s.\n"
    );
    out.push_str(robust);
    out.push_str(rig_sections);
    let _ = writeln!(out, "## Amplitude sweep (Fig. 13): 0.15 + A sin(0.2π t), tuned gains\n");
    sweep_table(&mut out, r, Scenario::Amplitude, "A [m]");
    let _ = writeln!(out, "\n## Frequency sweep (Fig. 14): 0.15 + 0.1 sin(2π f t), tuned gains\n");
    sweep_table(&mut out, r, Scenario::Frequency, "f [Hz]");
    let _ = writeln!(out, "\n## Designed gains\n");
    let _ = writeln!(out, "| trajectory | profile | τ1 [m/s] | τ2 [N] | τ3 [N/s] | τ3/θ3·Ts | B̂ [N/(s V)] | B_min | B_max | λ |\n|---|---|---|---|---|---|---|---|---|---|");
    for (i, c) in r.cases.iter().enumerate().filter(|(_, c)| c.scenario == Scenario::Step || c.scenario == Scenario::Sine) {
        for (profile, v) in [("tuned", Variant::IDEAL), ("paper", Variant::LITERAL), ("auto, ideal sensors", Variant::AUTO), ("auto, rig stand-in", Variant::RIG_AUTO)] {
            if let Some(o) = r.find(i, v, ControllerKind::Lugre) {
                let g = &o.gains;
                let _ = writeln!(
                    out,
                    "| {} | {} | {:.3} | {:.1} | {:.4e} | {:.1} | {:.1} | {:.2} | {:.0} | {:.2} |",
                    c.trajectory,
                    profile,
                    g.tau1_m_s,
                    g.tau2_n,
                    g.tau3_n_per_s,
                    g.tau3_n_per_s / g.theta3_n * f64::from(r.period_us) * 1e-6,
                    g.b_hat_n_per_s_v,
                    g.b_min_n_per_s_v,
                    g.b_max_n_per_s_v,
                    g.lambda
                );
            }
        }
    }
    let _ = writeln!(out, "\n## Figures\n");
    for f in figures {
        let _ = writeln!(out, "### {}\n\n![{}]({})\n", f.caption, f.file, f.file);
    }
    out
}
