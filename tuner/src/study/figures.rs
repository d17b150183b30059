//! The study's plots: 3-D trajectories, per-axis responses PID vs fuzzy (the paper's
//! Figures 12–23), tracking errors and formation side lengths; means ± std over seeds.

use std::path::Path;

use super::grid::{PlotSeries, RunResult};
use crate::error::Result;
use plotters::style::RGBColor;

use quadform_plot::{Panel, Path3, Series, FUZZY, PALETTE, PID, REFERENCE};

/// Mean and standard deviation over runs, sample by sample.
struct Band {
    mean: Vec<f64>,
    std: Vec<f64>,
}

fn band(traces: &[&PlotSeries], get: impl Fn(&PlotSeries, usize) -> f64) -> Band {
    let len = traces.iter().map(|t| t.t.len()).min().unwrap_or(0);
    let n = traces.len().max(1) as f64;
    let mut mean = vec![0.0; len];
    let mut std = vec![0.0; len];
    for k in 0..len {
        let m = traces.iter().map(|t| get(t, k)).sum::<f64>() / n;
        let v = traces.iter().map(|t| (get(t, k) - m).powi(2)).sum::<f64>() / n;
        mean[k] = m;
        std[k] = v.sqrt();
    }
    Band { mean, std }
}

/// One controller's mean curve, with its ±std band when there are several seeds.
fn controller_series<'a>(
    color: RGBColor,
    label: &str,
    t: &'a [f64],
    b: &'a Band,
    multi: bool,
) -> Series<'a> {
    Series {
        label: label.into(),
        color,
        x: t,
        y: &b.mean,
        std: multi.then_some(&b.std[..]),
        dashed: false,
    }
}

fn traces<'a>(results: &'a [RunResult], scen: &str, ctrl: &str) -> Vec<&'a PlotSeries> {
    results
        .iter()
        .filter(|r| r.spec.scenario == scen && r.spec.controller == ctrl)
        .map(|r| &r.series)
        .collect()
}

/// Writes the four figures of one scenario into `dir`.
pub fn scenario_figures(dir: &Path, results: &[RunResult], scen: &str, label: &str) -> Result<()> {
    let pid = traces(results, scen, "pid");
    let fz = traces(results, scen, "fuzzy");
    let (Some(p0), Some(_)) = (pid.first(), fz.first()) else {
        return Ok(());
    };
    let t = &p0.t;
    let n = p0.position.len();
    let multi = pid.len() > 1;
    let note = if multi {
        format!(" (mean ± std over {} seeds)", pid.len())
    } else {
        String::new()
    };

    // Per-axis responses: rows x, y, z; columns vehicles.
    let axes = ["x", "y", "z"];
    let mut bands = Vec::new();
    for (a, _) in axes.iter().enumerate() {
        for i in 0..n {
            let bp = band(&pid, |tr, k| tr.position[i][k][a]);
            let bf = band(&fz, |tr, k| tr.position[i][k][a]);
            let br = band(&fz, |tr, k| tr.target[i][k][a]);
            bands.push((a, i, bp, bf, br));
        }
    }
    let panels: Vec<Panel> = bands
        .iter()
        .map(|(a, i, bp, bf, br)| Panel {
            title: format!("UAV{} {}", i + 1, axes[*a]),
            x_label: "t (s)".into(),
            y_label: format!("{} (m)", axes[*a]),
            series: vec![
                Series {
                    label: "reference".into(),
                    color: REFERENCE,
                    x: t,
                    y: &br.mean,
                    std: None,
                    dashed: true,
                },
                controller_series(PID, "PID", t, bp, multi),
                controller_series(FUZZY, "fuzzy PID", t, bf, multi),
            ],
        })
        .collect();
    quadform_plot::line_grid(
        &dir.join(format!("responses_{scen}.png")),
        &format!("{label}: position responses, PID vs fuzzy PID{note}"),
        &panels,
        n,
        (420 * n as u32, 900),
    )?;

    // Tracking errors: formation mean |r − p| per axis.
    let mut err_bands = Vec::new();
    for a in 0..3 {
        let e = |tr: &PlotSeries, k: usize| {
            (0..n)
                .map(|i| (tr.target[i][k][a] - tr.position[i][k][a]).abs())
                .sum::<f64>()
                / n as f64
        };
        err_bands.push((band(&pid, e), band(&fz, e)));
    }
    let panels: Vec<Panel> = err_bands
        .iter()
        .enumerate()
        .map(|(a, (bp, bf))| Panel {
            title: format!("|e_{}| averaged over the formation", axes[a]),
            x_label: "t (s)".into(),
            y_label: "m".into(),
            series: vec![
                controller_series(PID, "PID", t, bp, multi),
                controller_series(FUZZY, "fuzzy PID", t, bf, multi),
            ],
        })
        .collect();
    quadform_plot::line_grid(
        &dir.join(format!("errors_{scen}.png")),
        &format!("{label}: tracking errors{note}"),
        &panels,
        1,
        (1000, 900),
    )?;

    // Formation side lengths.
    let pairs = p0.pairs.len();
    let names: Vec<String> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| format!("{}{}", i + 1, j + 1)))
        .collect();
    let side_bands: Vec<(Band, Band)> = (0..pairs)
        .map(|q| {
            (
                band(&pid, |tr, k| tr.pairs[q][k]),
                band(&fz, |tr, k| tr.pairs[q][k]),
            )
        })
        .collect();
    let mk = |which: usize, name: &str| Panel {
        title: format!("{name}: distance of each pair"),
        x_label: "t (s)".into(),
        y_label: "m".into(),
        series: side_bands
            .iter()
            .enumerate()
            .map(|(q, (bp, bf))| {
                let b = if which == 0 { bp } else { bf };
                Series {
                    label: format!("pair {}", names[q]),
                    color: PALETTE[q % PALETTE.len()],
                    x: t,
                    y: &b.mean,
                    std: multi.then_some(&b.std[..]),
                    dashed: false,
                }
            })
            .collect(),
    };
    quadform_plot::line_grid(
        &dir.join(format!("sides_{scen}.png")),
        &format!("{label}: formation side lengths{note}"),
        &[mk(0, "PID"), mk(1, "fuzzy PID")],
        2,
        (1400, 520),
    )?;

    // 3-D trajectories of the first seed.
    let pts = |tr: &PlotSeries, i: usize| -> Vec<(f64, f64, f64)> {
        tr.position[i].iter().map(|p| (p[0], p[1], p[2])).collect()
    };
    let pid_pts: Vec<Vec<(f64, f64, f64)>> = (0..n).map(|i| pts(pid[0], i)).collect();
    let fz_pts: Vec<Vec<(f64, f64, f64)>> = (0..n).map(|i| pts(fz[0], i)).collect();
    fn panel<'a>(name: &str, paths: &'a [Vec<(f64, f64, f64)>]) -> (String, Vec<Path3<'a>>) {
        (
            name.to_string(),
            paths
                .iter()
                .enumerate()
                .map(|(i, p)| Path3 {
                    label: format!("UAV{}", i + 1),
                    color: PALETTE[i % PALETTE.len()],
                    points: p,
                    dashed: false,
                })
                .collect(),
        )
    }
    quadform_plot::trajectories_3d(
        &dir.join(format!("trajectories_{scen}.png")),
        &format!(
            "{label}: 3-D trajectories (seed {})",
            results
                .iter()
                .find(|r| r.spec.scenario == scen)
                .map_or(0, |r| r.spec.seed)
        ),
        &[panel("PID", &pid_pts), panel("fuzzy PID", &fz_pts)],
        (1400, 650),
    )?;
    Ok(())
}
