//! Bar charts with error bars and labelled scatter plots (the sensitivity reports' Sobol
//! indices and Morris μ*–σ planes).

use std::path::Path;

use crate::{PlotError, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::ensure_font;

/// One series of bars: a value per category and optionally a ± half-width drawn as a whisker.
pub struct BarGroup<'a> {
    pub label: String,
    pub color: RGBColor,
    pub values: &'a [f64],
    pub conf: Option<&'a [f64]>,
}

/// One panel of horizontal grouped bars: categories top to bottom, one bar per group each.
pub struct BarPanel<'a> {
    pub title: String,
    /// Label of the value (horizontal) axis.
    pub value_label: String,
    pub categories: &'a [String],
    pub groups: Vec<BarGroup<'a>>,
}

/// One labelled point; `x_err` is a ± half-width drawn as a horizontal whisker.
pub struct ScatterPoint {
    pub label: String,
    pub x: f64,
    pub y: f64,
    pub x_err: Option<f64>,
}

/// One scatter panel; each ray (slope, label) is the dashed line y = slope·x from the origin.
pub struct ScatterPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub points: Vec<ScatterPoint>,
    pub rays: Vec<(f64, String)>,
}

const LABEL_FONT: u32 = 15;
const GRID: RGBColor = RGBColor(235, 235, 235);
const INK: RGBColor = RGBColor(40, 40, 40);

fn err(e: impl std::fmt::Display) -> PlotError {
    PlotError::new(e)
}

/// Splits a titled PNG canvas into `rows × cols` panel areas and calls `draw` on each panel.
fn grid<T>(
    path: &Path,
    title: &str,
    panels: &[T],
    cols: usize,
    size: (u32, u32),
    draw: impl Fn(&DrawingArea<BitMapBackend, Shift>, &T) -> Result<()>,
) -> Result<()> {
    ensure_font();
    quadform_output::render(path, |tmp: &Path| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(title, ("sans-serif", 24).into_font())
            .map_err(err)?;
        let cols = cols.max(1);
        let rows = panels.len().div_ceil(cols).max(1);
        for (panel, area) in panels.iter().zip(root.split_evenly((rows, cols)).iter()) {
            draw(area, panel)?;
        }
        root.present()
            .map_err(|e| PlotError(format!("writing {}: {e}", path.display())))?;
        Ok(())
    })
}

/// Draws panels of horizontal grouped bars with whiskers into a PNG (`cols` panels wide).
pub fn bar_grid(
    path: &Path,
    title: &str,
    panels: &[BarPanel],
    cols: usize,
    size: (u32, u32),
) -> Result<()> {
    grid(path, title, panels, cols, size, draw_bars)
}

/// Draws labelled scatter panels into a PNG (`cols` panels wide).
pub fn scatter_grid(
    path: &Path,
    title: &str,
    panels: &[ScatterPanel],
    cols: usize,
    size: (u32, u32),
) -> Result<()> {
    grid(path, title, panels, cols, size, draw_scatter)
}

/// Approximate pixel width of `text` at the label font (DejaVu Sans averages ~0.6 em).
fn text_width(text: &str) -> i32 {
    (text.chars().count() as f64 * LABEL_FONT as f64 * 0.6).ceil() as i32
}

/// The value-axis range of the bars: from min(0, lowest whisker) to the highest whisker,
/// padded.
fn bar_range(p: &BarPanel) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, f64::NEG_INFINITY);
    for g in &p.groups {
        for (i, &v) in g.values.iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            let c = g.conf.map_or(0.0, |c| c[i]).abs();
            let c = if c.is_finite() { c } else { 0.0 };
            lo = lo.min(v - c);
            hi = hi.max(v + c);
        }
    }
    if !hi.is_finite() || hi <= lo {
        hi = lo + 1.0;
    }
    let pad = 0.06 * (hi - lo);
    (if lo < 0.0 { lo - pad } else { 0.0 }, hi + pad)
}

fn draw_bars(area: &DrawingArea<BitMapBackend, Shift>, p: &BarPanel) -> Result<()> {
    let n = p.categories.len().max(1);
    let g = p.groups.len().max(1);
    let (x0, x1) = bar_range(p);
    let label_w = p
        .categories
        .iter()
        .map(|c| text_width(c))
        .max()
        .unwrap_or(0)
        + 14;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 18).into_font())
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(label_w as u32)
        .build_cartesian_2d(x0..x1, -0.5..n as f64 - 0.5)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(0)
        .x_desc(p.value_label.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(GRID)
        .max_light_lines(2)
        .draw()
        .map_err(err)?;
    // Category i is drawn at y = n − 1 − i, so the first category is on top.
    let row_y = |i: usize| (n - 1 - i) as f64;
    let band = 0.8 / g as f64;
    let bar_y = |i: usize, j: usize| row_y(i) + 0.4 - (j as f64 + 0.5) * band;
    for (j, grp) in p.groups.iter().enumerate() {
        let color = grp.color;
        let bars: Vec<Rectangle<(f64, f64)>> = grp
            .values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(i, &v)| {
                let y = bar_y(i, j);
                Rectangle::new(
                    [(0.0, y - 0.45 * band), (v, y + 0.45 * band)],
                    color.mix(0.85).filled(),
                )
            })
            .collect();
        chart
            .draw_series(bars)
            .map_err(err)?
            .label(grp.label.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], color.filled()));
        if let Some(conf) = grp.conf {
            let mut whiskers = Vec::new();
            for (i, (&v, &c)) in grp.values.iter().zip(conf).enumerate() {
                if !(v.is_finite() && c.is_finite()) || c == 0.0 {
                    continue;
                }
                let (y, h) = (bar_y(i, j), 0.22 * band);
                let style = INK.stroke_width(2);
                whiskers.push(PathElement::new(vec![(v - c, y), (v + c, y)], style));
                whiskers.push(PathElement::new(
                    vec![(v - c, y - h), (v - c, y + h)],
                    style,
                ));
                whiskers.push(PathElement::new(
                    vec![(v + c, y - h), (v + c, y + h)],
                    style,
                ));
            }
            chart.draw_series(whiskers).map_err(err)?;
        }
    }
    if x0 < 0.0 {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, -0.5), (0.0, n as f64 - 0.5)],
                INK.stroke_width(1),
            )))
            .map_err(err)?;
    }
    // Category names in the label area, right-aligned against the axis.
    let (bx, by) = area.get_base_pixel();
    let style = TextStyle::from(("sans-serif", LABEL_FONT).into_font())
        .color(&INK)
        .pos(Pos::new(HPos::Right, VPos::Center));
    for (i, name) in p.categories.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(x0, row_y(i)));
        area.draw(&Text::new(name.as_str(), (px - bx - 8, py - by), &style))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(200, 200, 200))
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Axis maximum for non-negative data: the largest value, padded (1 when there is none).
fn positive_max(values: impl Iterator<Item = f64>, pad: f64) -> f64 {
    let m = values.filter(|v| v.is_finite()).fold(0.0f64, f64::max);
    if m > 0.0 {
        m * (1.0 + pad)
    } else {
        1.0
    }
}

fn draw_scatter(area: &DrawingArea<BitMapBackend, Shift>, p: &ScatterPanel) -> Result<()> {
    let x1 = positive_max(
        p.points.iter().map(|q| q.x + q.x_err.unwrap_or(0.0).abs()),
        0.18,
    );
    let y1 = positive_max(p.points.iter().map(|q| q.y), 0.12);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 18).into_font())
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(62)
        .build_cartesian_2d(0.0..x1, 0.0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(GRID)
        .max_light_lines(2)
        .draw()
        .map_err(err)?;
    let ray_color = RGBColor(150, 150, 150);
    for (slope, label) in &p.rays {
        // The ray leaves the box through the top or the right edge.
        let end = if slope * x1 <= y1 {
            (x1, slope * x1)
        } else {
            (y1 / slope, y1)
        };
        chart
            .draw_series(DashedLineSeries::new(
                vec![(0.0, 0.0), end],
                6,
                5,
                ray_color.stroke_width(1),
            ))
            .map_err(err)?;
        let style = TextStyle::from(("sans-serif", 13).into_font())
            .color(&ray_color)
            .pos(Pos::new(HPos::Right, VPos::Top));
        chart
            .draw_series(std::iter::once(Text::new(label.clone(), end, style)))
            .map_err(err)?;
    }
    let color = super::PALETTE[0];
    let mut whiskers = Vec::new();
    for q in &p.points {
        if let Some(e) = q.x_err.filter(|e| e.is_finite() && *e > 0.0) {
            let style = color.mix(0.6).stroke_width(2);
            whiskers.push(PathElement::new(
                vec![(q.x - e, q.y), (q.x + e, q.y)],
                style,
            ));
        }
    }
    chart.draw_series(whiskers).map_err(err)?;
    chart
        .draw_series(
            p.points
                .iter()
                .filter(|q| q.x.is_finite() && q.y.is_finite())
                .map(|q| Circle::new((q.x, q.y), 5, color.filled())),
        )
        .map_err(err)?;
    // Points closer than a label height share one label (names joined, largest x first);
    // labels sit up-right of their point, and one that would overlap a label already placed
    // moves up a line at a time (greedy, outliers first so they keep their place).
    let (bx, by) = area.get_base_pixel();
    let line = LABEL_FONT as i32 + 2;
    let mut order: Vec<usize> = (0..p.points.len())
        .filter(|&i| p.points[i].x.is_finite() && p.points[i].y.is_finite())
        .collect();
    order.sort_by(|&a, &b| p.points[b].x.total_cmp(&p.points[a].x));
    let mut groups: Vec<((i32, i32), Vec<&str>)> = Vec::new();
    for i in order {
        let q = &p.points[i];
        let (px, py) = chart.backend_coord(&(q.x, q.y));
        match groups
            .iter_mut()
            .find(|((gx, gy), _)| (gx - px).abs() < line && (gy - py).abs() < line)
        {
            Some((_, names)) => names.push(q.label.as_str()),
            None => groups.push(((px, py), vec![q.label.as_str()])),
        }
    }
    let style = TextStyle::from(("sans-serif", LABEL_FONT).into_font())
        .color(&INK)
        .pos(Pos::new(HPos::Left, VPos::Bottom));
    let mut placed: Vec<(i32, i32, i32, i32)> = Vec::new();
    for ((px, py), names) in groups {
        let text = names.join(", ");
        let (x, w) = (px + 7, text_width(&text));
        let mut y = py - 3;
        for _ in 0..12 {
            let hit = placed
                .iter()
                .any(|&(l, t, r, b)| x < r && x + w > l && y - line < b && y > t);
            if !hit {
                break;
            }
            y -= line;
        }
        placed.push((x, y - line, x + w, y));
        area.draw(&Text::new(text, (x - bx, y - by), &style))
            .map_err(err)?;
    }
    Ok(())
}

/// One curve of a sweep panel.
pub struct Curve<'a> {
    pub color: RGBColor,
    pub x: &'a [f64],
    pub y: &'a [f64],
}

/// One panel of sweeps: curves with point markers and a dashed vertical line at `marker`.
pub struct CurvePanel<'a> {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve<'a>>,
    pub marker: Option<f64>,
}

/// Draws panels of curves with one legend (`legend`: label and colour per curve index) under
/// the title, shared by every panel.
pub fn curve_grid(
    path: &Path,
    title: &str,
    panels: &[CurvePanel],
    legend: &[(String, RGBColor)],
    cols: usize,
    size: (u32, u32),
) -> Result<()> {
    ensure_font();
    quadform_output::render(path, |tmp: &Path| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(title, ("sans-serif", 24).into_font())
            .map_err(err)?;
        // The legend: one row of colour swatches and labels, centred.
        let (w, _) = root.dim_in_pixel();
        let entry = |l: &str| 22 + text_width(l) + 22;
        let total: i32 = legend.iter().map(|(l, _)| entry(l)).sum();
        let mut x = (w as i32 - total).max(0) / 2;
        let style = TextStyle::from(("sans-serif", LABEL_FONT).into_font())
            .color(&INK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (label, color) in legend {
            root.draw(&PathElement::new(
                vec![(x, 12), (x + 18, 12)],
                color.stroke_width(3),
            ))
            .map_err(err)?;
            root.draw(&Text::new(label.as_str(), (x + 24, 12), &style))
                .map_err(err)?;
            x += entry(label);
        }
        let (_, body) = root.split_vertically(26);
        let cols = cols.max(1);
        let rows = panels.len().div_ceil(cols).max(1);
        for (panel, area) in panels.iter().zip(body.split_evenly((rows, cols)).iter()) {
            draw_curves(area, panel)?;
        }
        root.present()
            .map_err(|e| PlotError(format!("writing {}: {e}", path.display())))?;
        Ok(())
    })
}

fn draw_curves(area: &DrawingArea<BitMapBackend, Shift>, p: &CurvePanel) -> Result<()> {
    let finite = |v: &&f64| v.is_finite();
    let xs = p.curves.iter().flat_map(|c| c.x.iter()).filter(finite);
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
        (a.min(v), b.max(v))
    });
    let ys = p.curves.iter().flat_map(|c| c.y.iter()).filter(finite);
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
        (a.min(v), b.max(v))
    });
    let (x0, x1) = if x0.is_finite() && x1 > x0 {
        (x0, x1)
    } else {
        (0.0, 1.0)
    };
    let (y0, y1) = if y0.is_finite() {
        let pad = ((y1 - y0) * 0.08).max(1e-3 * y1.abs().max(1e-9));
        (y0 - pad, y1 + pad)
    } else {
        (0.0, 1.0)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17).into_font())
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(GRID)
        .max_light_lines(2)
        .draw()
        .map_err(err)?;
    if let Some(m) = p.marker {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(m, y0), (m, y1)],
                6,
                5,
                RGBColor(120, 120, 120).stroke_width(1),
            ))
            .map_err(err)?;
    }
    for c in &p.curves {
        let pts: Vec<(f64, f64)> =
            c.x.iter()
                .copied()
                .zip(c.y.iter().copied())
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), c.color.stroke_width(2)))
            .map_err(err)?;
        chart
            .draw_series(pts.into_iter().map(|q| Circle::new(q, 3, c.color.filled())))
            .map_err(err)?;
    }
    Ok(())
}
