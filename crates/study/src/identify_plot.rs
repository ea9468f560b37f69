//! The identification plot: left, the static-map points with ±2σ error bars (steady slides
//! filled, stick-slip segments hollow) and the fitted curves of both directions, friction
//! magnitude over speed on a log axis; right, the break-away force of each force-controlled
//! ramp against its rate, measured (dots; rejected tests hollow) and from the fitted model
//! (crosses joined by a line).

use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;

use crate::identification::Identified;
use crate::plot::{fonts, LUGRE, MSS};
use pneuservo_core::identification::stribeck_fit::fitted_force_n;

pub fn draw(id: &Identified, path: &Path) -> Result<()> {
    fonts();
    let err = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", path.display());
    let pts = &id.identification.points;
    let v_min = pts.iter().map(|p| p.velocity_m_s.abs()).filter(|v| *v > 0.0).fold(f64::MAX, f64::min).clamp(1e-4, 1e-2);
    let v_max = pts.iter().map(|p| p.velocity_m_s.abs()).fold(0.0, f64::max).max(v_min * 10.0);
    let curve_max = [&id.identification.extend, &id.identification.retract].iter().map(|f| f.static_force_n.value.max(fitted_force_n(f, v_max))).fold(0.0, f64::max);
    let f_max = pts.iter().map(|p| p.friction_n.abs() + 2.0 * p.friction_std_error_n).fold(curve_max, f64::max).max(1.0) * 1.1;
    let root = BitMapBackend::new(path, (1500, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (left, right) = root.split_horizontally(950);
    breakaways(id, &right).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&left)
        .caption("Identified friction: static map and fitted Stribeck curves", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((v_min * 0.8..v_max * 1.2).log_scale(), 0.0..f_max)
        .map_err(|e| err(&e))?;
    chart.configure_mesh().x_desc("|v| (m/s)").y_desc("|F| (N)").x_label_formatter(&tick).label_style(("sans-serif", 14)).draw().map_err(|e| err(&e))?;
    for (name, fit, extend, color) in [("extend", &id.identification.extend, true, LUGRE), ("retract", &id.identification.retract, false, MSS)] {
        let mine: Vec<_> = pts.iter().filter(|p| (p.velocity_m_s > 0.0) == extend).collect();
        chart
            .draw_series(mine.iter().map(|p| {
                let (v, f, s) = (p.velocity_m_s.abs(), p.friction_n.abs(), 2.0 * p.friction_std_error_n);
                ErrorBar::new_vertical(v, f - s, f, f + s, color.stroke_width(1), 6)
            }))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(mine.iter().map(|p| {
                let style = if p.is_steady() { color.filled() } else { color.stroke_width(1) };
                Circle::new((p.velocity_m_s.abs(), p.friction_n.abs()), 4, style)
            }))
            .map_err(|e| err(&e))?;
        let curve: Vec<(f64, f64)> = (0..=200).map(|i| v_min * 0.8 * (v_max * 1.5 / (v_min * 0.8)).powf(f64::from(i) / 200.0)).map(|v| (v, fitted_force_n(fit, v))).collect();
        // Where F_st, v_s and n were kept from the config, only the part of the curve above the
        // slowest steady slide rests on data (F_cl, σ2); below it is the configured Stribeck
        // curve, drawn dashed so it is not read as fitted.
        let fitted_from = if fit.static_force_n.determined {
            0.0
        } else {
            mine.iter().filter(|p| p.is_steady()).map(|p| p.velocity_m_s.abs()).fold(f64::INFINITY, f64::min)
        };
        let (configured, fitted): (Vec<(f64, f64)>, Vec<(f64, f64)>) = curve.into_iter().partition(|&(v, _)| v < fitted_from);
        let label = if fit.static_force_n.determined { format!("{name}: fit") } else { format!("{name}: fit of F_cl, σ2 (steady slides)") };
        chart
            .draw_series(LineSeries::new(fitted, color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        if !configured.is_empty() {
            chart
                .draw_series(DashedLineSeries::new(configured, 6, 5, color.stroke_width(1)))
                .map_err(|e| err(&e))?
                .label(format!("{name}: F_st, v_s, n as configured (not fitted)"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 8, y)], color.stroke_width(1)));
        }
    }
    chart
        .draw_series(std::iter::once(Text::new("filled: steady slide (fitted); hollow: stick-slip or stuck (not used); bars ±2σ", (v_min, f_max * 0.97), ("sans-serif", 14))))
        .map_err(|e| err(&e))?;
    chart.configure_series_labels().position(SeriesLabelPosition::LowerRight).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 14)).draw().map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// The right panel: break-away force over the ramp rate.
fn breakaways<DB: DrawingBackend>(id: &Identified, area: &DrawingArea<DB, plotters::coord::Shift>) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ident = &id.identification;
    let rates: Vec<f64> = ident.tests.iter().map(|t| t.rate_n_s).collect();
    let (r_min, r_max) = (rates.iter().copied().fold(f64::MAX, f64::min).min(1.0), rates.iter().copied().fold(0.0, f64::max).max(2.0));
    let f_max = ident.tests.iter().filter_map(|t| t.breakaway_n).chain(ident.fitted_breakaways_n.iter().flatten().copied()).fold(1.0, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(area)
        .caption("Break-away force against the ramp rate", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((r_min * 0.7..r_max * 1.4).log_scale(), 0.0..f_max)?;
    chart.configure_mesh().x_desc("|dF_d/dt| (N/s)").y_desc("|F| at break-away (N)").x_labels(6).x_label_formatter(&tick).label_style(("sans-serif", 14)).draw()?;
    for (name, extend, color) in [("extend", true, LUGRE), ("retract", false, MSS)] {
        let mine: Vec<_> = ident.tests.iter().zip(&ident.fitted_breakaways_n).filter(|(t, _)| (t.sign > 0.0) == extend).collect();
        chart
            .draw_series(mine.iter().filter_map(|(t, _)| {
                let style = if t.rejection().is_none() { color.filled() } else { color.stroke_width(1) };
                t.breakaway_n.map(|b| Circle::new((t.rate_n_s, b), 5, style))
            }))?
            .label(format!("{name}: measured"))
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
        let mut fitted: Vec<(f64, f64)> = mine.iter().filter_map(|(t, f)| f.map(|f| (t.rate_n_s, f))).collect();
        fitted.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart.draw_series(fitted.iter().map(|&p| Cross::new(p, 6, color.stroke_width(2))))?;
        chart
            .draw_series(LineSeries::new(fitted, color.stroke_width(1)))?
            .label(format!("{name}: fitted model (mass + LuGre driven by the force felt)"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1)));
    }
    chart.configure_series_labels().position(SeriesLabelPosition::LowerLeft).background_style(WHITE.mix(0.85)).border_style(BLACK).label_font(("sans-serif", 13)).draw()?;
    Ok(())
}

/// A log axis's tick without the float noise of its position (0.3, not 0.30000000000000004).
fn tick(v: &f64) -> String {
    format!("{}", (v * 1e3).round() / 1e3)
}
