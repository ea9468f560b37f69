//! `log compare --plot`: the runs overlaid in two panels, position error (mm) and valve command
//! u (V) against time, one colour per run, the legend naming each run and its controller; a
//! vertical line in the run's colour where its trajectory changed.

use std::path::Path;

use anyhow::Result;
use plotters::style::RGBColor;
use pneuservo_launcher::compare::controller_name;
use pneuservo_launcher::Compared;

use crate::plot::{decimate, draw_lines, Panel, Series};

/// One colour per run (matplotlib's tab10), repeating after ten.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const MAX_POINTS: usize = 4000;

/// The error axis, ±mm: 1.5 × the largest steady-state peak error of the runs (of its segments
/// for a run that changed its trajectory: measured against its first, its own figure is the
/// distance to a reference it left), so the steady state fills the panel and the start
/// transient leaves it.
pub fn error_axis_mm(runs: &[Compared]) -> f64 {
    let peaks = runs.iter().flat_map(|c| {
        let own = if c.segments.is_empty() { Some(&c.report.metrics) } else { None };
        own.into_iter().chain(c.segments.iter().map(|s| &s.metrics))
    });
    (1.5 * peaks.map(|m| m.ss_peak_error_m * 1e3).fold(0.0, f64::max)).max(0.05)
}

pub fn draw(runs: &[Compared], path: &Path) -> Result<()> {
    let limit = error_axis_mm(runs);
    let (mut error, mut command) = (Vec::new(), Vec::new());
    for (c, color) in runs.iter().zip(PALETTE.iter().cycle()) {
        let name = format!("{} ({})", c.name, controller_name(c.controller));
        let e = c.samples.iter().map(|s| (s.t_s, ((s.x_m - s.x_ref_m) * 1e3).clamp(-limit, limit))).collect();
        let u = c.samples.iter().map(|s| (s.t_s, s.u_v)).collect();
        error.push(Series { name: name.clone(), color: *color, points: decimate(e, MAX_POINTS) });
        // Where the run's trajectory changed: a vertical line across the error panel.
        for seg in c.segments.iter().skip(1) {
            let points = vec![(seg.from_s, -limit), (seg.from_s, limit)];
            error.push(Series { name: format!("{} #{}: {} from {:.3} s", c.name, seg.generation, seg.spec, seg.from_s), color: *color, points });
        }
        command.push(Series { name, color: *color, points: decimate(u, MAX_POINTS) });
    }
    let panels = [
        Panel {
            title: format!("position error x - x_ref, clipped at ±{limit:.3} mm (1.5 × the largest steady-state peak)"),
            x_label: "t [s]".into(),
            y_label: "x - x_ref [mm]".into(),
            series: error,
        },
        Panel { title: "valve command u".into(), x_label: "t [s]".into(), y_label: "u [V]".into(), series: command },
    ];
    // 1-pixel lines: a chattering command reverses every sample (see `draw_lines`).
    draw_lines(path, 1400, 900, 1, &panels, 1)
}
