//! PNG figures with plotters, in a font embedded in the binary (no system fonts needed).

use std::path::Path;
use std::sync::Once;

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle, RGBColor};

/// One named line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64)>,
}

/// One chart of a figure.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

pub const REFERENCE: RGBColor = RGBColor(90, 90, 90);
pub const MSS: RGBColor = RGBColor(214, 39, 40);
pub const LUGRE: RGBColor = RGBColor(31, 119, 180);
pub const MSS_RIG: RGBColor = RGBColor(255, 152, 150);
pub const LUGRE_RIG: RGBColor = RGBColor(140, 190, 230);

pub fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in; registering a valid TTF cannot fail, and if it somehow did,
        // plotters reports the missing font when drawing text, which `draw` turns into an error.
        let _ = register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
}

fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let pts = panel.series.iter().flat_map(|s| s.points.iter()).filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = ((y1 - y0) * 0.05).max(1e-9);
    ((x0, if x1 > x0 { x1 } else { x0 + 1.0 }), (y0 - pad, y1 + pad))
}

/// Draws `panels` stacked in a grid of `cols` columns into a PNG of `width` x `height` pixels.
pub fn draw(path: &Path, width: u32, height: u32, cols: usize, panels: &[Panel]) -> Result<()> {
    draw_lines(path, width, height, cols, panels, 2)
}

/// [`draw`] with lines `stroke` pixels wide. Lines wider than 1 pixel are polygons in plotters,
/// and a trace that reverses within a sample (a chattering command) draws a long spike at the
/// turn; 1-pixel lines have none.
pub fn draw_lines(path: &Path, width: u32, height: u32, cols: usize, panels: &[Panel], stroke: u32) -> Result<()> {
    fonts();
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let rows = panels.len().div_ceil(cols.max(1));
    let areas = root.split_evenly((rows, cols.max(1)));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let ((x0, x1), (y0, y1)) = bounds(panel);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        for s in &panel.series {
            let color = s.color;
            chart
                .draw_series(LineSeries::new(s.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()), color.stroke_width(stroke)))
                .map_err(|e| anyhow!("{}: {e}", path.display()))?
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    }
    root.present().map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(())
}

/// Keeps at most `max` evenly spaced points.
pub fn decimate(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let step = points.len().div_ceil(max.max(1)).max(1);
    points.into_iter().step_by(step).collect()
}
