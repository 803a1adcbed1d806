//! Parallel-coordinates plots: one polyline per design across the axes.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::*;

/// A parallel-coordinates plot: one polyline per row across the axes, each axis scaled to its
/// own range, coloured by one axis, with one row highlighted.
#[derive(Debug, Clone)]
pub struct Parallel<'a> {
    /// Title drawn above the plot.
    pub title: &'a str,
    /// Axis names (variables, then responses), with units.
    pub axes: &'a [String],
    /// One row per design, one value per axis (non-finite values break the line).
    pub rows: &'a [Vec<f64>],
    /// The axis whose value colours the lines (blue low, red high).
    pub colour_by: usize,
    /// A row drawn thick and black (the chosen design).
    pub highlight: Option<usize>,
}

fn draw_parallel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &Parallel<'_>,
    k: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let n = p.axes.len().max(2);
    let ranges: Vec<(f64, f64)> = (0..p.axes.len())
        .map(|j| {
            let (lo, hi) = p
                .rows
                .iter()
                .map(|r| r[j])
                .filter(|v| v.is_finite())
                .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
            if lo > hi {
                (0.0, 1.0)
            } else if hi - lo <= 1e-12 * lo.abs().max(1.0) {
                (lo - 0.5, hi + 0.5)
            } else {
                (lo, hi)
            }
        })
        .collect();
    let norm = |j: usize, v: f64| (v - ranges[j].0) / (ranges[j].1 - ranges[j].0);
    let mut chart = ChartBuilder::on(root)
        .caption(p.title, (FAMILY, 22 * k))
        .margin(20 * k)
        .margin_left(40 * k)
        .margin_right(40 * k)
        .x_label_area_size(60 * k)
        .build_cartesian_2d(-0.15..(n as f64 - 0.85), -0.06..1.06)?;
    let axis_style = BLACK.stroke_width(k);
    for j in 0..p.axes.len() {
        let x = j as f64;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x, 0.0), (x, 1.0)],
            axis_style,
        )))?;
    }
    let c = p.colour_by.min(p.axes.len().saturating_sub(1));
    let ramp = |t: f64| {
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.5
        };
        let (a, b) = (PALETTE[0], PALETTE[1]);
        let mix = |u: u8, v: u8| (f64::from(u) + t * (f64::from(v) - f64::from(u))) as u8;
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    };
    let segments = |row: &Vec<f64>| {
        let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for (j, &v) in row.iter().enumerate() {
            if v.is_finite() {
                if let Some(s) = out.last_mut() {
                    s.push((j as f64, norm(j, v)));
                }
            } else if out.last().is_some_and(|s| !s.is_empty()) {
                out.push(Vec::new());
            }
        }
        out
    };
    for (i, row) in p.rows.iter().enumerate() {
        if Some(i) == p.highlight {
            continue;
        }
        let col = ramp(norm(c, row[c]));
        for seg in segments(row) {
            chart.draw_series(std::iter::once(PathElement::new(
                seg,
                col.mix(0.45).stroke_width(k),
            )))?;
        }
    }
    // The chosen design on top, thick and black (named in the caption, no legend box over the
    // axis labels).
    if let Some(h) = p.highlight.and_then(|h| p.rows.get(h)) {
        for seg in segments(h) {
            chart.draw_series(std::iter::once(PathElement::new(
                seg,
                BLACK.stroke_width(3 * k),
            )))?;
        }
    }
    let font = (FAMILY, 12 * k).into_font();
    let ki = k as i32;
    for (j, name) in p.axes.iter().enumerate() {
        let x = j as f64;
        let (px, py_top) = chart.backend_coord(&(x, 1.0));
        let (_, py_bot) = chart.backend_coord(&(x, 0.0));
        let fmt = |v: f64| {
            if v.abs() >= 1e4 || (v != 0.0 && v.abs() < 1e-2) {
                format!("{v:.2e}")
            } else {
                format!("{v:.3}")
            }
        };
        root.draw(&Text::new(
            fmt(ranges[j].1),
            (px - 18 * ki, py_top - 16 * ki),
            font.clone(),
        ))?;
        root.draw(&Text::new(
            fmt(ranges[j].0),
            (px - 18 * ki, py_bot + 4 * ki),
            font.clone(),
        ))?;
        let dy = if j % 2 == 0 { 22 * ki } else { 38 * ki };
        let w = 6 * ki * name.chars().count() as i32;
        root.draw(&Text::new(
            name.clone(),
            (px - w / 2, py_bot + dy),
            font.clone(),
        ))?;
    }
    root.present()
}

/// Renders a parallel-coordinates plot to `<stem>.png` and `<stem>.svg`; returns the SVG text.
///
/// # Errors
/// A message naming the file that could not be drawn or written.
pub fn render_parallel(p: &Parallel<'_>, dir: &Path, stem: &str) -> Result<String, String> {
    let w = SIZE.0.max(150 * p.axes.len() as u32);
    render_both!(dir, stem, (w, SIZE.1), |root, k| draw_parallel(root, p, k))
}
