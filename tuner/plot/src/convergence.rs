//! The convergence plot of a search.

use std::path::Path;

use plotters::prelude::*;

use crate::{PlotError, Result, FUZZY, PID};

/// Every evaluation's cost (points), the best so far (line, `best[i]` = min of `costs[..=i]`)
/// and the swarm → polish boundary after `swarm_evaluations`. Penalised outliers above twice
/// `start_cost` are left off.
pub fn convergence(
    path: &Path,
    costs: &[f64],
    best: &[f64],
    start_cost: f64,
    swarm_evaluations: u64,
    title: &str,
) -> Result<()> {
    crate::ensure_font();
    let n = costs.len().max(1) as f64;
    let top = (2.0 * start_cost).max(best[0]);
    let lo = best.last().copied().unwrap_or(0.0);
    let visible_max = costs
        .iter()
        .copied()
        .filter(|c| *c <= top)
        .fold(lo, f64::max);
    let pad = ((visible_max - lo) * 0.06).max(1e-6);
    let (y0, y1) = (lo - pad, visible_max + pad);
    quadform_output::render(path, |tmp: &Path| {
        let root = BitMapBackend::new(tmp, (1000, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::new)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20).into_font())
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..n, y0..y1)
            .map_err(PlotError::new)?;
        chart
            .configure_mesh()
            .x_desc("evaluation")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_desc("normalised cost")
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(PlotError::new)?;
        let sw = swarm_evaluations as f64;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(sw, y0), (sw, y1)],
                6,
                4,
                ShapeStyle {
                    color: RGBColor(120, 120, 120).to_rgba(),
                    filled: false,
                    stroke_width: 1,
                },
            ))
            .map_err(PlotError::new)?
            .label("swarm | polish")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RGBColor(120, 120, 120)));
        chart
            .draw_series(
                costs
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| **c <= top)
                    .map(|(i, &c)| Circle::new((i as f64, c), 2, PID.mix(0.5).filled())),
            )
            .map_err(PlotError::new)?
            .label("evaluation")
            .legend(|(x, y)| Circle::new((x + 9, y), 3, PID.filled()));
        chart
            .draw_series(LineSeries::new(
                best.iter().enumerate().map(|(i, &b)| (i as f64, b)),
                ShapeStyle {
                    color: FUZZY.to_rgba(),
                    filled: false,
                    stroke_width: 2,
                },
            ))
            .map_err(PlotError::new)?
            .label("best so far")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], FUZZY.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(PlotError::new)?;
        root.present()
            .map_err(|e| PlotError(format!("writing {}: {e}", path.display())))?;
        Ok(())
    })
}
