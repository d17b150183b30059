//! The Pareto-front plot of a multi-objective tuning job.

use std::path::Path;

use plotters::prelude::*;

use crate::{PlotError, Result, FUZZY, PID};

/// The final population (grey), its non-dominated feasible front (points joined in order of
/// the first objective) and the picked point (ringed), in the plane of the first two
/// objectives named `x_name` and `y_name`. Non-finite values are left off.
pub fn pareto(
    path: &Path,
    population: &[(f64, f64)],
    front: &[(f64, f64)],
    picked: Option<(f64, f64)>,
    (x_name, y_name): (&str, &str),
    title: &str,
) -> Result<()> {
    crate::ensure_font();
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let all: Vec<(f64, f64)> = population
        .iter()
        .chain(front)
        .filter(finite)
        .copied()
        .collect();
    let span = |v: Vec<f64>| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.06).max(1e-9 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    };
    let (x0, x1) = span(all.iter().map(|p| p.0).collect());
    let (y0, y1) = span(all.iter().map(|p| p.1).collect());
    let mut line: Vec<(f64, f64)> = front.iter().filter(finite).copied().collect();
    line.sort_by(|a, b| a.0.total_cmp(&b.0));
    quadform_output::render(path, |tmp: &Path| {
        let root = BitMapBackend::new(tmp, (900, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::new)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20).into_font())
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(PlotError::new)?;
        chart
            .configure_mesh()
            .x_desc(x_name)
            .y_desc(y_name)
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(PlotError::new)?;
        chart
            .draw_series(
                population
                    .iter()
                    .filter(finite)
                    .map(|&p| Circle::new(p, 3, RGBColor(170, 170, 170).filled())),
            )
            .map_err(PlotError::new)?
            .label("final population")
            .legend(|(x, y)| Circle::new((x + 9, y), 3, RGBColor(170, 170, 170).filled()));
        chart
            .draw_series(LineSeries::new(line.clone(), FUZZY.stroke_width(2)))
            .map_err(PlotError::new)?;
        chart
            .draw_series(line.iter().map(|&p| Circle::new(p, 4, FUZZY.filled())))
            .map_err(PlotError::new)?
            .label("Pareto front (feasible, non-dominated)")
            .legend(|(x, y)| Circle::new((x + 9, y), 4, FUZZY.filled()));
        if let Some(p) = picked.filter(|p| p.0.is_finite() && p.1.is_finite()) {
            chart
                .draw_series(std::iter::once(Circle::new(p, 9, PID.stroke_width(3))))
                .map_err(PlotError::new)?
                .label("picked")
                .legend(|(x, y)| Circle::new((x + 9, y), 6, PID.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(PlotError::new)?;
        root.present().map_err(PlotError::new)
    })
}
