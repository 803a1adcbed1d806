//! Plots with plotters, written as both PNG and SVG (and returned as SVG text for the
//! self-contained HTML reports): line and scatter figures (the Seed's figures 3, 5, 8, 9 and 10,
//! convergence, Pareto fronts, fit overlays), stacked panels, parallel coordinates and a
//! labelled matrix (correlations).
//!
//! Colours are fixed per series index ([`PALETTE`]) unless a series names its own, so a report
//! can give one vehicle the same colour in every figure; [`REFERENCE`] is the grey of commands
//! and reference lines.
//!
//! Text is drawn with the embedded DejaVu Sans (`fonts/DejaVuSans.ttf`, licence in
//! `fonts/LICENSE`) through plotters' pure-Rust `ab_glyph` renderer, registered once as
//! FAMILY before the first figure: no system font library is needed to build or run.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

/// One curve of a plot.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// Legend label (empty: no legend entry).
    pub label: &'a str,
    /// Abscissae, in the units of the figure's x-axis label.
    pub x: &'a [f64],
    /// Ordinates, one per abscissa, in the units of the figure's y-axis label.
    pub y: &'a [f64],
    /// Dashed (the Seed draws the propeller vehicle dashed).
    pub dashed: bool,
    /// Markers only, no line (scatter plots).
    pub markers: bool,
    /// Index into [`PALETTE`] ([`REFERENCE`]: grey); `None`: the series' position.
    pub color: Option<usize>,
}

/// A whole figure.
#[derive(Debug, Clone)]
pub struct Figure<'a> {
    /// Title drawn above the plot.
    pub title: &'a str,
    /// x-axis label with unit.
    pub x_label: &'a str,
    /// y-axis label with unit.
    pub y_label: &'a str,
    /// The curves, drawn in order (colours by position unless a series sets its own).
    pub series: Vec<Series<'a>>,
    /// Same scale on both axes (tracks).
    pub equal_aspect: bool,
}

/// The series colours (Tableau 10), in order.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Names of the [`PALETTE`] colours, for captions.
const PALETTE_NAMES: [&str; 8] = [
    "blue", "red", "green", "purple", "orange", "brown", "pink", "cyan",
];

/// The name of colour index `k` (as drawn by a series with `color: Some(k)`).
#[must_use]
pub fn colour_name(k: usize) -> &'static str {
    if k == REFERENCE {
        "grey"
    } else {
        PALETTE_NAMES[k % PALETTE_NAMES.len()]
    }
}

/// The colour index of commands and reference lines (grey).
pub const REFERENCE: usize = usize::MAX;

fn colour(k: usize) -> RGBColor {
    if k == REFERENCE {
        RGBColor(110, 110, 110)
    } else {
        PALETTE[k % PALETTE.len()]
    }
}

/// Canvas size of one figure (pixels).
const SIZE: (u32, u32) = (800, 600);

/// Above this many points a line is drawn from its min–max envelope per pixel column: the
/// picture is the same, the SVG a fraction of the size.
const MAX_LINE_POINTS: usize = 4000;

/// Keeps the first, minimum, maximum and last point of each of `buckets` equal runs of
/// abscissae, in their original order: the envelope a raster of that width would show.
fn decimate(pts: Vec<(f64, f64)>, buckets: usize) -> Vec<(f64, f64)> {
    if pts.len() <= MAX_LINE_POINTS || buckets == 0 {
        return pts;
    }
    let per = pts.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(4 * buckets);
    for chunk in pts.chunks(per) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let mut idx = [0, lo, hi, chunk.len() - 1];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for i in idx {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    }
    out
}

fn bounds(fig: &Figure<'_>) -> ((f64, f64), (f64, f64)) {
    let mut xr = (f64::MAX, f64::MIN);
    let mut yr = (f64::MAX, f64::MIN);
    for s in &fig.series {
        for (&x, &y) in s.x.iter().zip(s.y) {
            if x.is_finite() && y.is_finite() {
                xr = (xr.0.min(x), xr.1.max(x));
                yr = (yr.0.min(y), yr.1.max(y));
            }
        }
    }
    if xr.0 > xr.1 {
        xr = (0.0, 1.0);
        yr = (0.0, 1.0);
    }
    let pad = |r: (f64, f64)| {
        // A flat curve gets a visible band around it rather than a degenerate axis.
        let span = (r.1 - r.0).max(1e-9 * r.0.abs().max(r.1.abs()).max(1.0));
        (r.0 - 0.05 * span, r.1 + 0.05 * span)
    };
    let (mut xr, mut yr) = (pad(xr), pad(yr));
    if fig.equal_aspect {
        // 4:3 canvas: widen the narrower range about its centre.
        let (w, h) = (xr.1 - xr.0, yr.1 - yr.0);
        if w / h < 4.0 / 3.0 {
            let c = 0.5 * (xr.0 + xr.1);
            let hw = 0.5 * h * 4.0 / 3.0;
            xr = (c - hw, c + hw);
        } else {
            let c = 0.5 * (yr.0 + yr.1);
            let hh = 0.5 * w * 3.0 / 4.0;
            yr = (c - hh, c + hh);
        }
    }
    (xr, yr)
}

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure<'_>,
    caption_px: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ((x0, x1), (y0, y1)) = bounds(fig);
    let width = area.dim_in_pixel().0 as usize;
    let mut chart = ChartBuilder::on(area)
        .caption(fig.title, (FAMILY, caption_px))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(fig.x_label)
        .y_desc(fig.y_label)
        .label_style((FAMILY, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for (k, s) in fig.series.iter().enumerate() {
        let color = colour(s.color.unwrap_or(k));
        let pts: Vec<(f64, f64)> =
            s.x.iter()
                .zip(s.y)
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .map(|(&a, &b)| (a, b))
                .collect();
        let width_px = if s.color == Some(REFERENCE) { 1 } else { 2 };
        let style = color.stroke_width(width_px);
        let anno = if s.markers {
            chart.draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, 3, color.mix(0.7).filled())),
            )?
        } else {
            let pts = decimate(pts, width);
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 8, 5, style))?
            } else {
                chart.draw_series(LineSeries::new(pts, style))?
            }
        };
        if !s.label.is_empty() {
            // Legend glyph: a dot for markers, two dashes or one line otherwise.
            let (first, second, w) = if s.markers {
                ((7, 13), (7, 13), 6)
            } else if s.dashed {
                ((0, 7), (12, 20), 2)
            } else {
                ((0, 20), (0, 20), 2)
            };
            anno.label(s.label).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(first.0, 0), (first.1, 0)], color.stroke_width(w))
                    + PathElement::new(vec![(second.0, 0), (second.1, 0)], color.stroke_width(w))
            });
        }
    }
    if fig.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(legend_corner(fig, (x0, x1), (y0, y1)))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FAMILY, 14))
            .draw()?;
    }
    Ok(())
}

/// The corner of the plot with the fewest data points, for the legend (upper right on a tie).
fn legend_corner(fig: &Figure<'_>, xr: (f64, f64), yr: (f64, f64)) -> SeriesLabelPosition {
    let mut count = [0usize; 4]; // UR, UL, LR, LL
    for s in &fig.series {
        for (&x, &y) in s.x.iter().zip(s.y) {
            let u = (x - xr.0) / (xr.1 - xr.0);
            let v = (y - yr.0) / (yr.1 - yr.0);
            if !(u.is_finite() && v.is_finite()) {
                continue;
            }
            let (right, left, top, bottom) = (u > 0.6, u < 0.4, v > 0.7, v < 0.3);
            for (k, hit) in [right && top, left && top, right && bottom, left && bottom]
                .into_iter()
                .enumerate()
            {
                count[k] += usize::from(hit);
            }
        }
    }
    let best = (0..4).min_by_key(|&k| count[k]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure<'_>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    draw_chart(root, fig, 22)?;
    root.present()
}

/// DejaVu Sans 2.37 (Bitstream Vera licence, see `fonts/LICENSE`).
static SANS: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// The font family every figure uses.
const FAMILY: &str = "sans-serif";

/// Registers the embedded font for [`FAMILY`] (once per process).
///
/// # Errors
/// The embedded font does not parse (not expected: the bytes are fixed at build time).
fn register_fonts() -> Result<(), String> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, SANS).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the embedded font DejaVuSans.ttf does not parse".into())
    }
}

/// Draws with `$draw(&root)` into `<stem>.png` and `<stem>.svg` in `$dir` and evaluates to the
/// SVG text.
macro_rules! render_both {
    ($dir:expr, $stem:expr, $size:expr, $draw:expr) => {{
        register_fonts()?;
        let png = $dir.join(format!("{}.png", $stem));
        let svg_path = $dir.join(format!("{}.svg", $stem));
        {
            let root = BitMapBackend::new(&png, $size).into_drawing_area();
            $draw(&root).map_err(|e| format!("{}: {e}", png.display()))?;
        }
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, $size).into_drawing_area();
            $draw(&root).map_err(|e| format!("{}: {e}", svg_path.display()))?;
        }
        std::fs::write(&svg_path, &svg).map_err(|e| format!("{}: {e}", svg_path.display()))?;
        Ok(svg)
    }};
}

/// Renders `fig` to `<stem>.png` and `<stem>.svg` in `dir`; returns the SVG text.
///
/// # Errors
/// A message naming the file that could not be drawn or written.
pub fn render(fig: &Figure<'_>, dir: &Path, stem: &str) -> Result<String, String> {
    render_both!(dir, stem, SIZE, |root| draw(root, fig))
}

fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    figs: &[Figure<'_>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let root = root.titled(title, (FAMILY, 22))?;
    for (area, fig) in root.split_evenly((figs.len().max(1), 1)).iter().zip(figs) {
        draw_chart(area, fig, 16)?;
    }
    root.present()
}

/// Renders `figs` stacked top to bottom under one title (the Seed's three-panel Fig. 5).
///
/// # Errors
/// A message naming the file that could not be drawn or written.
pub fn render_panels(
    title: &str,
    figs: &[Figure<'_>],
    dir: &Path,
    stem: &str,
) -> Result<String, String> {
    let h = 60 + 300 * figs.len().max(1) as u32;
    render_both!(dir, stem, (SIZE.0, h), |root| draw_panels(
        root, title, figs
    ))
}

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
        .caption(p.title, (FAMILY, 22))
        .margin(20)
        .margin_left(40)
        .margin_right(40)
        .x_label_area_size(60)
        .build_cartesian_2d(-0.15..(n as f64 - 0.85), -0.06..1.06)?;
    let axis_style = BLACK.stroke_width(1);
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
                col.mix(0.45).stroke_width(1),
            )))?;
        }
    }
    // The chosen design on top, thick and black (named in the caption, no legend box over the
    // axis labels).
    if let Some(h) = p.highlight.and_then(|h| p.rows.get(h)) {
        for seg in segments(h) {
            chart.draw_series(std::iter::once(PathElement::new(
                seg,
                BLACK.stroke_width(3),
            )))?;
        }
    }
    let font = (FAMILY, 12).into_font();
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
            (px - 18, py_top - 16),
            font.clone(),
        ))?;
        root.draw(&Text::new(
            fmt(ranges[j].0),
            (px - 18, py_bot + 4),
            font.clone(),
        ))?;
        let dy = if j % 2 == 0 { 22 } else { 38 };
        let w = 6 * name.chars().count() as i32;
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
    render_both!(dir, stem, (w, SIZE.1), |root| draw_parallel(root, p))
}

fn draw_matrix<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    labels: &[String],
    m: &[Vec<f64>],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let n = labels.len();
    let root = root.titled(title, (FAMILY, 22))?;
    let (w, h) = root.dim_in_pixel();
    let left = 230;
    let cell = ((w as i32 - left - 20).min(h as i32 - 40) / n.max(1) as i32).max(10);
    for (i, row) in m.iter().enumerate() {
        root.draw(&Text::new(
            labels[i].clone(),
            (10, 20 + cell * i as i32 + cell / 2 - 7),
            (FAMILY, 14),
        ))?;
        for (j, &v) in row.iter().enumerate() {
            // Blue (−1) through white (0) to red (+1).
            let a = v.clamp(-1.0, 1.0);
            let (r, g, b) = if a >= 0.0 {
                (255.0, 255.0 * (1.0 - a), 255.0 * (1.0 - a))
            } else {
                (255.0 * (1.0 + a), 255.0 * (1.0 + a), 255.0)
            };
            let x0 = left + cell * j as i32;
            let y0 = 20 + cell * i as i32;
            root.draw(&Rectangle::new(
                [(x0, y0), (x0 + cell, y0 + cell)],
                RGBColor(r as u8, g as u8, b as u8).filled(),
            ))?;
            root.draw(&Rectangle::new(
                [(x0, y0), (x0 + cell, y0 + cell)],
                BLACK.stroke_width(1),
            ))?;
            let text = if v.is_finite() {
                format!("{v:.2}")
            } else {
                "–".into()
            };
            root.draw(&Text::new(
                text,
                (x0 + cell / 2 - 14, y0 + cell / 2 - 7),
                (FAMILY, 14),
            ))?;
        }
    }
    root.present()
}

/// Renders a labelled square matrix (a correlation matrix) to `<stem>.png` and `.svg`;
/// returns the SVG text.
///
/// # Errors
/// A message naming the file that could not be drawn or written.
pub fn render_matrix(
    title: &str,
    labels: &[String],
    m: &[Vec<f64>],
    dir: &Path,
    stem: &str,
) -> Result<String, String> {
    render_both!(dir, stem, SIZE, |root| draw_matrix(root, title, labels, m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_draws_text_into_a_bitmap() {
        register_fonts().unwrap();
        let (w, h) = (200u32, 60u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.draw(&Text::new("Hg 0.5 m/s", (10, 20), (FAMILY, 24)))
                .unwrap();
            root.present().unwrap();
        }
        // Glyphs leave dark pixels; without a font plotters would fail or draw nothing.
        let dark = buf.chunks(3).filter(|p| p[0] < 128).count();
        assert!(dark > 100, "{dark} dark pixels");
    }

    #[test]
    fn decimation_keeps_the_envelope_and_order() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| {
                let t = f64::from(i) * 1e-3;
                (t, (40.0 * t).sin())
            })
            .collect();
        let d = decimate(pts.clone(), 800);
        assert!(d.len() <= 4 * 800 && d.len() > 800);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        let max = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max(&d).to_bits(), max(&pts).to_bits());
        assert_eq!(min(&d).to_bits(), min(&pts).to_bits());
        assert_eq!(d[0], pts[0]);
        assert_eq!(d[d.len() - 1], pts[pts.len() - 1]);
        // Short lines are drawn as they are.
        assert_eq!(decimate(pts[..100].to_vec(), 800), pts[..100].to_vec());
    }
}
