//! PNG plots (plotters, bitmap backend). Text uses DejaVu Sans embedded in the binary, so
//! plotting needs no system fonts.

pub mod bars;
pub mod convergence;
pub mod pareto;
pub mod surface;

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

/// A plot that could not be drawn or written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(pub String);

impl From<std::io::Error> for PlotError {
    fn from(e: std::io::Error) -> Self {
        PlotError(format!("writing the plot: {e}"))
    }
}

impl PlotError {
    pub fn new(e: impl std::fmt::Display) -> Self {
        PlotError(e.to_string())
    }
}

/// The result of drawing a plot.
pub type Result<T> = std::result::Result<T, PlotError>;

static FONT: Once = Once::new();

/// Registers the embedded font once per process.
pub fn ensure_font() {
    FONT.call_once(|| {
        // A failure here only loses text; the plots still draw.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// One curve: a mean and, over several seeds, its standard deviation drawn as a band.
pub struct Series<'a> {
    pub label: String,
    pub color: RGBColor,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub std: Option<&'a [f64]>,
    pub dashed: bool,
}

/// One panel of a grid.
pub struct Panel<'a> {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series<'a>>,
}

/// Colours used across the project's plots.
pub const PID: RGBColor = RGBColor(214, 96, 77);
pub const FUZZY: RGBColor = RGBColor(33, 102, 172);
pub const REFERENCE: RGBColor = RGBColor(60, 60, 60);
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(33, 102, 172),
    RGBColor(214, 96, 77),
    RGBColor(27, 158, 119),
    RGBColor(117, 112, 179),
    RGBColor(230, 171, 2),
    RGBColor(102, 102, 102),
];

fn bounds(series: &[Series]) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in series {
        for (i, (&x, &y)) in s.x.iter().zip(s.y).enumerate() {
            let sd = s.std.map_or(0.0, |d| d[i]);
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y - sd);
                y1 = y1.max(y + sd);
            }
        }
    }
    if !x0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.06).max(1e-6);
    (x0, x1, y0 - pad, y1 + pad)
}

/// Draws a grid of line panels (`cols` wide) into a PNG.
pub fn line_grid(
    path: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    size: (u32, u32),
) -> Result<()> {
    ensure_font();
    quadform_output::render(path, |tmp: &Path| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::new)?;
        let root = root
            .titled(title, ("sans-serif", 24).into_font())
            .map_err(PlotError::new)?;
        let rows = panels.len().div_ceil(cols.max(1));
        let areas = root.split_evenly((rows, cols.max(1)));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(area, panel)?;
        }
        root.present()
            .map_err(|e| PlotError(format!("writing {}: {e}", path.display())))?;
        Ok(())
    })
}

fn draw_panel(area: &DrawingArea<BitMapBackend, plotters::coord::Shift>, p: &Panel) -> Result<()> {
    let (x0, x1, y0, y1) = bounds(&p.series);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17).into_font())
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(58)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(PlotError::new)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(PlotError::new)?;
    for s in &p.series {
        if let Some(sd) = s.std {
            let upper: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(s.y)
                    .zip(sd)
                    .map(|((&x, &y), &d)| (x, y + d))
                    .collect();
            let lower: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(s.y)
                    .zip(sd)
                    .map(|((&x, &y), &d)| (x, y - d))
                    .rev()
                    .collect();
            let band: Vec<(f64, f64)> = upper.into_iter().chain(lower).collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    s.color.mix(0.18).filled(),
                )))
                .map_err(PlotError::new)?;
        }
        let pts: Vec<(f64, f64)> = s.x.iter().copied().zip(s.y.iter().copied()).collect();
        let style = ShapeStyle {
            color: s.color.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let color = s.color;
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 6, 4, style))
                .map_err(PlotError::new)?
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(PlotError::new)?
        }
        .label(s.label.as_str())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(200, 200, 200))
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(PlotError::new)?;
    Ok(())
}

/// One 3-D path.
pub struct Path3<'a> {
    pub label: String,
    pub color: RGBColor,
    pub points: &'a [(f64, f64, f64)],
    pub dashed: bool,
}

/// 3-D trajectories, one panel per entry of `panels` (title, paths).
pub fn trajectories_3d(
    path: &Path,
    title: &str,
    panels: &[(String, Vec<Path3>)],
    size: (u32, u32),
) -> Result<()> {
    ensure_font();
    quadform_output::render(path, |tmp: &Path| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::new)?;
        let root = root
            .titled(title, ("sans-serif", 24).into_font())
            .map_err(PlotError::new)?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        // Common bounds so panels compare.
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for (_, paths) in panels {
            for p in paths {
                for &(x, y, z) in p.points {
                    for (i, v) in [x, y, z].into_iter().enumerate() {
                        if v.is_finite() {
                            lo[i] = lo[i].min(v);
                            hi[i] = hi[i].max(v);
                        }
                    }
                }
            }
        }
        for i in 0..3 {
            if !lo[i].is_finite() {
                lo[i] = 0.0;
                hi[i] = 1.0;
            }
            let pad = ((hi[i] - lo[i]) * 0.05).max(0.05);
            lo[i] -= pad;
            hi[i] += pad;
        }
        for ((name, paths), area) in panels.iter().zip(areas.iter()) {
            let mut chart = ChartBuilder::on(area)
                .caption(name, ("sans-serif", 18).into_font())
                .margin(10)
                .build_cartesian_3d(lo[0]..hi[0], lo[2]..hi[2], lo[1]..hi[1])
                .map_err(PlotError::new)?;
            chart.with_projection(|mut pb| {
                pb.yaw = 0.6;
                pb.pitch = 0.35;
                pb.scale = 0.85;
                pb.into_matrix()
            });
            chart
                .configure_axes()
                .label_style(("sans-serif", 12))
                .light_grid_style(RGBColor(230, 230, 230))
                .max_light_lines(3)
                .draw()
                .map_err(PlotError::new)?;
            for p in paths {
                // plotters' 3-D axes are (x, y-up, z-depth): map world (x, y, z) to (x, z, y).
                let pts: Vec<(f64, f64, f64)> =
                    p.points.iter().map(|&(x, y, z)| (x, z, y)).collect();
                let color = p.color;
                let style = ShapeStyle {
                    color: color.to_rgba(),
                    filled: false,
                    stroke_width: 2,
                };
                if p.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(pts, 5, 4, style))
                        .map_err(PlotError::new)?
                } else {
                    chart
                        .draw_series(LineSeries::new(pts, style))
                        .map_err(PlotError::new)?
                }
                .label(p.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200))
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(PlotError::new)?;
        }
        root.present()
            .map_err(|e| PlotError(format!("writing {}: {e}", path.display())))?;
        Ok(())
    })
}
