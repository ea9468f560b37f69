//! The reproduction's figures, in the spirit of the paper's Figs. 3-7, 13 and 14.

use std::path::Path;

use anyhow::Result;
use pneuservo_core::config::ControllerKind;

use crate::plot::{decimate, draw, Panel, Series, LUGRE, LUGRE_RIG, MSS, MSS_RIG, REFERENCE};
use crate::reproduce::{Reproduction, Scenario, TracePoint, Variant};

const IDEAL: Variant = Variant::IDEAL;
const RIG: Variant = Variant::RIG;
const LITERAL: Variant = Variant::LITERAL;
const MAX_POINTS: usize = 3000;

/// A drawn figure: its file name and what it shows.
#[derive(Debug, Clone)]
pub struct Figure {
    pub file: String,
    pub caption: String,
}

fn series(name: &str, color: plotters::style::RGBColor, trace: &[TracePoint], f: impl Fn(&TracePoint) -> f64) -> Series {
    Series { name: name.to_string(), color, points: decimate(trace.iter().map(|p| (p.t_s, f(p))).collect(), MAX_POINTS) }
}

fn traces(r: &Reproduction, case: usize, v: Variant) -> Option<(&[TracePoint], &[TracePoint])> {
    let mss = r.find(case, v, ControllerKind::Mss)?;
    let new = r.find(case, v, ControllerKind::Lugre)?;
    Some((&mss.trace, &new.trace))
}

fn window_of(r: &Reproduction, case: usize) -> f64 {
    r.find(case, IDEAL, ControllerKind::Lugre).map_or(1.0, |o| o.metrics.window_s)
}

fn position_panel(title: String, mss: &[TracePoint], new: &[TracePoint]) -> Panel {
    Panel {
        title,
        x_label: "t [s]".into(),
        y_label: "x [m]".into(),
        series: vec![
            series("reference", REFERENCE, new, |p| p.x_ref_m),
            series("MSS", MSS, mss, |p| p.x_m),
            series("MSS + LuGre", LUGRE, new, |p| p.x_m),
        ],
    }
}

/// The error in the steady-state window of the metrics (the transient would hide it).
fn error_panel(title: String, mss: &[TracePoint], new: &[TracePoint], colors: (plotters::style::RGBColor, plotters::style::RGBColor), window_s: f64) -> Panel {
    let tail = |t: &[TracePoint]| -> Vec<TracePoint> {
        let end = t.last().map_or(0.0, |p| p.t_s);
        t.iter().filter(|p| p.t_s >= end - window_s).copied().collect()
    };
    Panel {
        title: format!("{title}, steady-state window (last {window_s} s)"),
        x_label: "t [s]".into(),
        y_label: "x - x_ref [mm]".into(),
        series: vec![
            series("MSS", colors.0, &tail(mss), |p| (p.x_m - p.x_ref_m) * 1e3),
            series("MSS + LuGre", colors.1, &tail(new), |p| (p.x_m - p.x_ref_m) * 1e3),
        ],
    }
}

fn sweep_panels(r: &Reproduction, scenario: Scenario, x_label: &str) -> Vec<Panel> {
    let mut peak = Vec::new();
    let mut rms = Vec::new();
    for (variant, kind, name, color) in [
        (IDEAL, ControllerKind::Mss, "MSS, ideal sensors", MSS),
        (IDEAL, ControllerKind::Lugre, "MSS + LuGre, ideal sensors", LUGRE),
        (RIG, ControllerKind::Mss, "MSS, rig stand-in", MSS_RIG),
        (RIG, ControllerKind::Lugre, "MSS + LuGre, rig stand-in", LUGRE_RIG),
    ] {
        let mut p = Vec::new();
        let mut q = Vec::new();
        for (i, case) in r.cases_of(scenario) {
            if let (Some(o), pneuservo_core::trajectory::Trajectory::Sine { amplitude_m, .. }) = (r.find(i, variant, kind), &case.trajectory) {
                let stroke = 2.0 * amplitude_m;
                p.push((case.value, o.metrics.ss_peak_error_m / stroke * 100.0));
                q.push((case.value, o.metrics.ss_rms_error_m / stroke * 100.0));
            }
        }
        peak.push(Series { name: name.into(), color, points: p });
        rms.push(Series { name: name.into(), color, points: q });
    }
    vec![
        Panel { title: "steady-state peak error / 2A".into(), x_label: x_label.into(), y_label: "[%]".into(), series: peak },
        Panel { title: "steady-state RMS error / 2A".into(), x_label: x_label.into(), y_label: "[%]".into(), series: rms },
    ]
}

pub fn draw_all(r: &Reproduction, out: &Path) -> Result<Vec<Figure>> {
    let mut figures = Vec::new();
    let mut save = |file: &str, caption: String, w: u32, h: u32, cols: usize, panels: Vec<Panel>| -> Result<()> {
        draw(&out.join(file), w, h, cols, &panels)?;
        figures.push(Figure { file: file.into(), caption });
        Ok(())
    };

    if let Some((i, _)) = r.cases_of(Scenario::Step).next() {
        if let Some((mss, new)) = traces(r, i, IDEAL) {
            save(
                "fig3_step.png",
                "Fig. 3: step to 0.25 m, tuned gains, ideal sensors.".into(),
                1000,
                800,
                1,
                vec![position_panel("step to 0.25 m".into(), mss, new), error_panel("tracking error".into(), mss, new, (MSS, LUGRE), window_of(r, i))],
            )?;
        }
    }
    let steps: Vec<Panel> = r
        .cases_of(Scenario::Steps)
        .filter_map(|(i, c)| traces(r, i, IDEAL).map(|(m, n)| position_panel(format!("step to {} m", c.value), m, n)))
        .collect();
    save("fig4_steps.png", "Fig. 4: steps to 0.01, 0.05, 0.1 and 0.2 m, tuned gains, ideal sensors.".into(), 1200, 800, 2, steps)?;
    for (n, (i, c)) in r.cases_of(Scenario::Sine).enumerate() {
        let (Some((mss, new)), Some((mss_rig, new_rig))) = (traces(r, i, IDEAL), traces(r, i, RIG)) else { continue };
        let f = c.value;
        save(
            &format!("fig{}_sine_{f}hz.png", 5 + n),
            format!("Fig. {}: 0.15 + 0.1 sin(2π·{f}·t) m, tuned gains; error with ideal sensors and with the rig stand-in.", 5 + n),
            1000,
            1000,
            1,
            vec![
                position_panel(format!("sine {f} Hz, ideal sensors"), mss, new),
                error_panel("error, ideal sensors".into(), mss, new, (MSS, LUGRE), window_of(r, i)),
                error_panel("error, rig stand-in".into(), mss_rig, new_rig, (MSS_RIG, LUGRE_RIG), window_of(r, i)),
            ],
        )?;
    }
    // The new figure of the delay-aware design: MSS + LuGre on the rig stand-in, the tuned
    // profile (the last release's default) against the auto design, at each sine.
    let rig_panels: Vec<Panel> = r
        .cases_of(Scenario::Sine)
        .filter_map(|(i, c)| {
            let tuned = r.find(i, RIG, ControllerKind::Lugre)?;
            let auto = r.find(i, Variant::RIG_AUTO, ControllerKind::Lugre)?;
            let window_s = window_of(r, i);
            let tail = |t: &[TracePoint]| -> Vec<TracePoint> {
                let end = t.last().map_or(0.0, |p| p.t_s);
                t.iter().filter(|p| p.t_s >= end - window_s).copied().collect()
            };
            Some(Panel {
                title: format!("sine {} Hz, MSS + LuGre, rig stand-in, last {window_s} s", c.value),
                x_label: "t [s]".into(),
                y_label: "x - x_ref [mm]".into(),
                series: vec![
                    series("tuned profile (differentiator)", MSS_RIG, &tail(&tuned.trace), |p| (p.x_m - p.x_ref_m) * 1e3),
                    series("auto design (Kalman, default)", LUGRE, &tail(&auto.trace), |p| (p.x_m - p.x_ref_m) * 1e3),
                ],
            })
        })
        .collect();
    save(
        "fig_rig_tuned_vs_auto.png",
        "Rig stand-in, MSS + LuGre: tracking error of the tuned profile (a saturated limit cycle) and of the delay-aware auto design, the default.".into(),
        1000,
        1000,
        1,
        rig_panels,
    )?;
    save(
        "fig13_amplitude.png",
        "Fig. 13: relative steady-state errors vs amplitude A of 0.15 + A sin(0.2π t), tuned gains.".into(),
        1200,
        500,
        2,
        sweep_panels(r, Scenario::Amplitude, "A [m]"),
    )?;
    save(
        "fig14_frequency.png",
        "Fig. 14: relative steady-state errors vs frequency f of 0.15 + 0.1 sin(2π f t), tuned gains.".into(),
        1200,
        500,
        2,
        sweep_panels(r, Scenario::Frequency, "f [Hz]"),
    )?;
    if let Some((i, _)) = r.cases_of(Scenario::Step).next() {
        if let Some((mss, new)) = traces(r, i, LITERAL) {
            let window = |t: &[TracePoint]| -> Vec<TracePoint> { t.iter().filter(|p| p.t_s >= 2.0 && p.t_s <= 2.05).copied().collect() };
            let (mw, nw) = (window(mss), window(new));
            save(
                "fig_paper_gains.png",
                "The paper's literal gains, step to 0.25 m: u is a sampled relay (τ3/θ3·Ts ≈ 1500) and τz = 5000 drives F̂ to thousands of newtons.".into(),
                1000,
                1000,
                1,
                vec![
                    Panel {
                        title: "command u, t = 2.00-2.05 s".into(),
                        x_label: "t [s]".into(),
                        y_label: "u [V]".into(),
                        series: vec![series("MSS", MSS, &mw, |p| p.u_v), series("MSS + LuGre", LUGRE, &nw, |p| p.u_v)],
                    },
                    Panel {
                        title: "friction estimate F_hat (MSS + LuGre)".into(),
                        x_label: "t [s]".into(),
                        y_label: "F_hat [N]".into(),
                        series: vec![series("F_hat", LUGRE, new, |p| p.friction_hat_n)],
                    },
                    error_panel("tracking error".into(), mss, new, (MSS, LUGRE), window_of(r, i)),
                ],
            )?;
        }
    }
    Ok(figures)
}
