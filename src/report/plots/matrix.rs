//! Labelled matrices (correlations) with a colour bar.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::*;

/// A labelled matrix: one row per `rows` label, one column per `cols` label, each cell
/// coloured blue (−1) through white (0) to red (+1) and, when the cells are large enough,
/// annotated with its value; a colour bar gives the scale.
#[derive(Debug, Clone)]
pub struct Matrix<'a> {
    /// Title drawn above the matrix.
    pub title: &'a str,
    /// Row labels (left).
    pub rows: &'a [String],
    /// Column labels (below, written upwards).
    pub cols: &'a [String],
    /// The values, `values[i][j]` for row i and column j, in [−1, 1].
    pub values: &'a [Vec<f64>],
    /// What the colour shows (the colour bar's label).
    pub scale_label: &'a str,
}

fn draw_matrix<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    mx: &Matrix<'_>,
    k: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let root = root
        .margin(6 * k, 0, 0, 0)
        .titled(mx.title, (FAMILY, 22 * k))?;
    let (w, h) = root.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let ki = k as i32;
    let font = (FAMILY, 14 * k).into_font();
    let up = TextStyle::from(font.clone()).transform(FontTransform::Rotate270);
    let flat = TextStyle::from(font.clone());
    let text_w = |t: &str| root.estimate_text_size(t, &flat).map_or(0, |s| s.0 as i32);
    let left = mx.rows.iter().map(|r| text_w(r)).max().unwrap_or(0) + 16 * ki;
    let below = mx.cols.iter().map(|c| text_w(c)).max().unwrap_or(0) + 16 * ki;
    let bar = BAR as i32 * ki;
    let (nr, nc) = (mx.rows.len().max(1) as i32, mx.cols.len().max(1) as i32);
    let top = 10 * ki;
    let cell = ((w - left - bar - 10 * ki) / nc)
        .min((h - top - below) / nr)
        .max(6 * ki);
    let show_values = cell >= 40 * ki;
    for (i, label) in mx.rows.iter().enumerate() {
        let y0 = top + cell * i as i32;
        root.draw(&Text::new(
            label.clone(),
            (8 * ki, y0 + cell / 2 - 7 * ki),
            font.clone(),
        ))?;
        for j in 0..mx.cols.len() {
            let v = mx
                .values
                .get(i)
                .and_then(|r| r.get(j))
                .copied()
                .unwrap_or(f64::NAN);
            let x0 = left + cell * j as i32;
            let fill = if v.is_finite() {
                diverging(0.5 * (v.clamp(-1.0, 1.0) + 1.0))
            } else {
                RGBColor(200, 200, 200)
            };
            let cell_box = [(x0, y0), (x0 + cell, y0 + cell)];
            root.draw(&Rectangle::new(cell_box, fill.filled()))?;
            root.draw(&Rectangle::new(cell_box, BLACK.stroke_width(k)))?;
            if show_values {
                let text = if v.is_finite() {
                    format!("{v:.2}")
                } else {
                    "–".into()
                };
                // White on the dark ends of the scale.
                let ink = if v.abs() > 0.6 { WHITE } else { BLACK };
                let tw = text_w(&text);
                root.draw(&Text::new(
                    text,
                    (x0 + (cell - tw) / 2, y0 + cell / 2 - 7 * ki),
                    font.clone().color(&ink),
                ))?;
            }
        }
    }
    let bottom = top + cell * nr;
    for (j, label) in mx.cols.iter().enumerate() {
        let x = left + cell * j as i32 + cell / 2 - 7 * ki;
        root.draw(&Text::new(
            label.clone(),
            (x, bottom + 8 * ki + text_w(label)),
            up.clone(),
        ))?;
    }
    let (bar_area, _) = root.split_horizontally((left + cell * nc + 10 * ki + bar).min(w) as u32);
    let (_, bar_area) = bar_area.split_horizontally((left + cell * nc + 10 * ki) as u32);
    let (bar_area, _) =
        bar_area.split_vertically((bottom + (X_LABELS + MARGIN) as i32 * ki).min(h) as u32);
    draw_colour_bar(&bar_area, mx.scale_label, (-1.0, 1.0), diverging, k)?;
    root.present()
}

/// Renders a labelled matrix (correlations) to `<stem>.png` and `.svg`; returns the SVG text.
///
/// # Errors
/// A message naming the file that could not be drawn or written.
pub fn render_matrix(mx: &Matrix<'_>, dir: &Path, stem: &str) -> Result<String, String> {
    render_both!(dir, stem, SIZE, |root, k| draw_matrix(root, mx, k))
}
