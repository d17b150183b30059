//! The control surface of a fuzzy system, as MATLAB's `gensurf` draws it: each output over
//! the (e, de) plane.

use std::path::Path;

use crate::{PlotError, Result};
use plotters::prelude::*;
use quadform_model::fuzzy::FuzzySystem;

use super::ensure_font;

/// Three 3-D surfaces (kp, kd, alpha) of `sys` over e, de ∈ [−2, 2].
pub fn fis_surface(path: &Path, sys: &FuzzySystem, channel: &str) -> Result<()> {
    ensure_font();
    let n = 41;
    let axis: Vec<f64> = (0..n)
        .map(|i| -2.0 + 4.0 * i as f64 / (n - 1) as f64)
        .collect();
    quadform_output::render(path, |tmp: &Path| {
        let root = BitMapBackend::new(tmp, (1500, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(PlotError::new)?;
        let root = root
            .titled(
                &format!("Fuzzy control surface, channel {channel} (gensurf)"),
                ("sans-serif", 24).into_font(),
            )
            .map_err(PlotError::new)?;
        let areas = root.split_evenly((1, 3));
        for (k, (name, area)) in ["kp", "kd", "alpha"].iter().zip(areas.iter()).enumerate() {
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("output {name} (crisp, on [-3, 3])"),
                    ("sans-serif", 17).into_font(),
                )
                .margin(10)
                .build_cartesian_3d(-2.0..2.0, -2.0..2.0, -2.0..2.0)
                .map_err(PlotError::new)?;
            chart.with_projection(|mut pb| {
                pb.yaw = 0.7;
                pb.pitch = 0.45;
                pb.scale = 0.8;
                pb.into_matrix()
            });
            chart
                .configure_axes()
                .label_style(("sans-serif", 12))
                .light_grid_style(RGBColor(230, 230, 230))
                .max_light_lines(3)
                .draw()
                .map_err(PlotError::new)?;
            // x = e, z (depth) = de, y (up) = output.
            chart
                .draw_series(
                    SurfaceSeries::xoz(axis.iter().copied(), axis.iter().copied(), |e, de| {
                        sys.eval(e, de)[k]
                    })
                    .style_func(&|y: &f64| {
                        let t = ((y + 2.0) / 4.0).clamp(0.0, 1.0);
                        HSLColor(0.66 - 0.66 * t, 0.75, 0.5).mix(0.85).filled()
                    }),
                )
                .map_err(PlotError::new)?;
        }
        root.present()
            .map_err(|e| PlotError(format!("writing {}: {e}", path.display())))?;
        Ok(())
    })
}
