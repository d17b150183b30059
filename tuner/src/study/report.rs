//! The paper study's report: aggregates over seeds, the paper's table layouts, improvement
//! percentages, JSON and Markdown.

use quadform_model::metrics::{mean_std, Metrics, StepInfo};
use serde_json::{json, Value};

use super::grid::{RunResult, CONTROLLERS, SCENARIOS};
use super::published::{published, Published, ZStep};
use crate::error::{Error, Result};
use quadform_model::{Named, Preset};

/// Mean (and std over seeds when there are several) of one scenario × controller.
#[derive(Debug, Clone)]
pub struct Agg {
    pub mean: Metrics,
    pub std: Option<Metrics>,
    pub runs: usize,
}

/// Aggregates per scenario and controller, in SCENARIOS × CONTROLLERS order.
/// `with_std`: keep the standard deviations (the study ran several seeds; nominal, which runs
/// once, then reports 0).
pub fn aggregate(
    results: &[RunResult],
    with_std: bool,
) -> Result<Vec<(&'static str, &'static str, Agg)>> {
    let mut out = Vec::new();
    for scen in SCENARIOS.map(|k| k.name()) {
        for ctrl in CONTROLLERS.map(|c| c.name()) {
            let runs: Vec<Metrics> = results
                .iter()
                .filter(|r| r.spec.scenario == scen && r.spec.controller == ctrl)
                .map(|r| r.metrics.clone())
                .collect();
            let (mean, std) = mean_std(&runs).map_err(|e| Error::Runtime(e.to_string()))?;
            let n = runs.len();
            out.push((
                scen,
                ctrl,
                Agg {
                    mean,
                    std: with_std.then_some(std),
                    runs: n,
                },
            ));
        }
    }
    Ok(out)
}

/// Reads one figure of a step record.
type StepGetter = fn(&StepInfo) -> Option<f64>;

fn step_json(s: &StepInfo) -> Value {
    json!({
        "rise_time": s.rise_time,
        "settling_time": s.settling_time,
        "overshoot_pct": s.overshoot_pct,
        "steady_state_error": s.steady_state_error,
        "settled": s.settled_fraction.map(Value::from).or(s.settled.map(Value::from)),
    })
}

fn metrics_json(m: &Metrics) -> Value {
    json!({
        "mse": m.aggregate.mse,
        "rmse": m.aggregate.rmse,
        "z_step": step_json(&m.aggregate.step.z),
        "uav1_z_step": step_json(&m.uavs[0].step.z),
        "formation": m.formation,
    })
}

fn agg_json(a: &Agg) -> Value {
    let mut v = metrics_json(&a.mean);
    if let (Some(std), Value::Object(map)) = (&a.std, &mut v) {
        map.insert("std".into(), metrics_json(std));
    }
    v
}

fn zstep_json(z: &ZStep) -> Value {
    json!({
        "rise_time": z.rise_time, "settling_time": z.settling_time,
        "overshoot_pct": z.overshoot_pct, "steady_state_error": z.steady_state_error, "settled": null,
    })
}

fn published_json(p: &Published) -> Value {
    json!({
        "mse": {"x": p.mse[0], "y": p.mse[1], "z": p.mse[2]},
        "rmse": {"x": p.rmse[0], "y": p.rmse[1], "z": p.rmse[2]},
        "z_step": zstep_json(&p.z_step),
        "uav1_z_step": p.uav1_z_step.as_ref().map_or(Value::Null, zstep_json),
        "formation": null,
    })
}

/// 100·(PID − fuzzy)/PID, positive = fuzzy better; None where undefined.
pub fn improvement(pid: Option<f64>, fuzzy: Option<f64>) -> Option<f64> {
    match (pid, fuzzy) {
        (Some(p), Some(f)) if p != 0.0 && p.is_finite() && f.is_finite() => {
            Some(100.0 * (p - f) / p)
        }
        _ => None,
    }
}

fn axes_improvement(p: &quadform_model::metrics::Axes, f: &quadform_model::metrics::Axes) -> Value {
    json!({
        "x": improvement(Some(p.x), Some(f.x)),
        "y": improvement(Some(p.y), Some(f.y)),
        "z": improvement(Some(p.z), Some(f.z)),
    })
}

fn step_improvement(p: &StepInfo, f: &StepInfo) -> Value {
    json!({
        "rise_time": improvement(p.rise_time, f.rise_time),
        "settling_time": improvement(p.settling_time, f.settling_time),
        "overshoot_pct": improvement(p.overshoot_pct, f.overshoot_pct),
        "steady_state_error": improvement(p.steady_state_error, f.steady_state_error),
    })
}

fn find<'a>(aggs: &'a [(&str, &str, Agg)], scen: &str, ctrl: &str) -> &'a Agg {
    &aggs
        .iter()
        .find(|(s, c, _)| *s == scen && *c == ctrl)
        .expect("grid is complete")
        .2
}

/// report.json (shape documented in the README).
pub fn json_report(
    aggs: &[(&str, &str, Agg)],
    seeds: u64,
    seed: u64,
    preset: Preset,
    levels: &str,
) -> Value {
    let mut runs = serde_json::Map::new();
    let mut paper = serde_json::Map::new();
    let mut imp = serde_json::Map::new();
    for scen in SCENARIOS.map(|k| k.name()) {
        let pid = find(aggs, scen, "pid");
        let fz = find(aggs, scen, "fuzzy");
        runs.insert(
            scen.into(),
            json!({"pid": agg_json(pid), "fuzzy": agg_json(fz)}),
        );
        if let Some((pf, pp)) = published(scen) {
            paper.insert(
                scen.into(),
                json!({"pid": published_json(&pp), "fuzzy": published_json(&pf)}),
            );
        }
        let (p, f) = (&pid.mean.aggregate, &fz.mean.aggregate);
        imp.insert(
            scen.into(),
            json!({
                "rmse": axes_improvement(&p.rmse, &f.rmse),
                "mse": axes_improvement(&p.mse, &f.mse),
                "z_step": step_improvement(&p.step.z, &f.step.z),
            }),
        );
    }
    let (fuzzy_from, pid_from) = preset.provenance();
    json!({
        "seeds": seeds, "seed": seed, "preset": preset.name(), "levels": levels,
        "controllers": {"fuzzy": fuzzy_from, "pid": pid_from},
        "runs": runs, "paper": paper, "improvement_pct": imp,
    })
}

/// A figure with `digits` decimals, or in scientific notation when it would print as zero.
fn num(v: f64, digits: usize) -> String {
    if v != 0.0 && v.abs() < 0.5 * 10f64.powi(-(digits as i32)) {
        format!("{v:.2e}")
    } else {
        format!("{v:.digits$}")
    }
}

fn f(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(v) if v.is_finite() => num(v, digits),
        _ => "—".into(),
    }
}

fn pm(mean: Option<f64>, std: Option<f64>, digits: usize) -> String {
    match (mean, std) {
        (Some(m), Some(s)) if m.is_finite() && s.is_finite() => {
            format!("{} ± {}", num(m, digits), num(s, digits))
        }
        (m, _) => f(m, digits),
    }
}

fn title(scen: &str) -> &'static str {
    match scen {
        "nominal" => "Nominal (no disturbance)",
        "noise" => "External noise",
        _ => "External noise and wind",
    }
}

fn tables(scen: &str) -> (&'static str, &'static str, &'static str) {
    match scen {
        "nominal" => ("Table 3", "Table 5", "Table 6"),
        "noise" => ("Table 4", "Table 7", "Table 8"),
        _ => ("—", "Table 9", "Table 10"),
    }
}

/// The Markdown report (also printed to the terminal).
pub fn markdown(
    aggs: &[(&str, &str, Agg)],
    seeds: u64,
    seed: u64,
    preset: Preset,
    levels: &str,
) -> String {
    let mut md = String::new();
    md.push_str("# quadform paper study\n\n");
    let (fuzzy_from, pid_from) = preset.provenance();
    md.push_str(&format!(
        "Compares the fuzzy PID with the PID. Fuzzy PID: {fuzzy_from}. PID: {pid_from}.\n\n"
    ));
    let preset = preset.name();
    md.push_str(&format!(
        "Preset `{preset}`, noise levels `{levels}`, seeds {seed}..{} ({seeds} per noisy case; nominal runs once). \
         Ours are means{}; the paper's published values stand beside them. Improvement = 100·(PID − fuzzy)/PID, \
         positive = fuzzy better.\n\n",
        seed + seeds - 1,
        if seeds > 1 { " ± standard deviation over seeds" } else { "" }
    ));
    for scen in SCENARIOS.map(|k| k.name()) {
        let pid = find(aggs, scen, "pid");
        let fz = find(aggs, scen, "fuzzy");
        let (pub_f, pub_p) = published(scen).expect("published values exist");
        let (t_uav1, t_step, t_mse) = tables(scen);
        md.push_str(&format!("## {}\n\n", title(scen)));

        // Formation-averaged z step.
        md.push_str(&format!("### Formation-averaged z step ({t_step})\n\n"));
        md.push_str("| metric | fuzzy | PID | improvement % | paper fuzzy | paper PID | paper improvement % |\n|---|---|---|---|---|---|---|\n");
        let (ps, fs) = (&pid.mean.aggregate.step.z, &fz.mean.aggregate.step.z);
        let sd = |a: &Agg| a.std.as_ref().map(|s| s.aggregate.step.z);
        let (psd, fsd) = (sd(pid), sd(fz));
        let rows: [(&str, StepGetter, f64, f64, usize); 4] = [
            (
                "rise time (s)",
                |s| s.rise_time,
                pub_f.z_step.rise_time,
                pub_p.z_step.rise_time,
                3,
            ),
            (
                "settling time (s)",
                |s| s.settling_time,
                pub_f.z_step.settling_time,
                pub_p.z_step.settling_time,
                3,
            ),
            (
                "overshoot (%)",
                |s| s.overshoot_pct,
                pub_f.z_step.overshoot_pct,
                pub_p.z_step.overshoot_pct,
                2,
            ),
            (
                "steady-state error (m)",
                |s| s.steady_state_error,
                pub_f.z_step.steady_state_error,
                pub_p.z_step.steady_state_error,
                4,
            ),
        ];
        for (name, get, pf, pp, d) in rows {
            md.push_str(&format!(
                "| {name} | {} | {} | {} | {pf} | {pp} | {} |\n",
                pm(get(fs), fsd.as_ref().and_then(get), d),
                pm(get(ps), psd.as_ref().and_then(get), d),
                f(improvement(get(ps), get(fs)), 1),
                f(improvement(Some(pp), Some(pf)), 1),
            ));
        }
        let settled = |a: &Agg| f(a.mean.aggregate.step.z.settled_fraction, 2);
        md.push_str(&format!(
            "| settled (fraction) | {} | {} | | | | |\n\n",
            settled(fz),
            settled(pid)
        ));

        // UAV1 z step.
        md.push_str(&format!("### UAV1 z step ({t_uav1})\n\n"));
        md.push_str("| metric | fuzzy | PID | paper fuzzy |\n|---|---|---|---|\n");
        let (pu, fu) = (&pid.mean.uavs[0].step.z, &fz.mean.uavs[0].step.z);
        let pubu = pub_f.uav1_z_step;
        let rows: [(&str, StepGetter, Option<f64>, usize); 4] = [
            (
                "rise time (s)",
                |s| s.rise_time,
                pubu.map(|z| z.rise_time),
                3,
            ),
            (
                "settling time (s)",
                |s| s.settling_time,
                pubu.map(|z| z.settling_time),
                3,
            ),
            (
                "overshoot (%)",
                |s| s.overshoot_pct,
                pubu.map(|z| z.overshoot_pct),
                2,
            ),
            (
                "steady-state error (m)",
                |s| s.steady_state_error,
                pubu.map(|z| z.steady_state_error),
                4,
            ),
        ];
        for (name, get, p, d) in rows {
            md.push_str(&format!(
                "| {name} | {} | {} | {} |\n",
                f(get(fu), d),
                f(get(pu), d),
                f(p, d)
            ));
        }
        md.push('\n');

        // MSE and RMSE.
        md.push_str(&format!("### Tracking error per axis ({t_mse})\n\n"));
        md.push_str("| axis | MSE fuzzy | MSE PID | improvement % | paper MSE fuzzy | paper MSE PID | RMSE fuzzy | RMSE PID | improvement % | paper RMSE fuzzy | paper RMSE PID |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
        let (pa, fa) = (&pid.mean.aggregate, &fz.mean.aggregate);
        let sda = |a: &Agg| a.std.as_ref().map(|s| s.aggregate);
        let (psa, fsa) = (sda(pid), sda(fz));
        for (i, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let g = |a: &quadform_model::metrics::Axes| [a.x, a.y, a.z][i];
            md.push_str(&format!(
                "| {axis} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                pm(Some(g(&fa.mse)), fsa.map(|s| g(&s.mse)), 6),
                pm(Some(g(&pa.mse)), psa.map(|s| g(&s.mse)), 6),
                f(improvement(Some(g(&pa.mse)), Some(g(&fa.mse))), 1),
                pub_f.mse[i],
                pub_p.mse[i],
                pm(Some(g(&fa.rmse)), fsa.map(|s| g(&s.rmse)), 4),
                pm(Some(g(&pa.rmse)), psa.map(|s| g(&s.rmse)), 4),
                f(improvement(Some(g(&pa.rmse)), Some(g(&fa.rmse))), 1),
                pub_f.rmse[i],
                pub_p.rmse[i],
            ));
        }
        let fm = |a: &Agg| {
            format!(
                "side RMS error {:.4} m, max {:.4} m, min distance {} m, near misses {:.3} s in \
                 {:.1} episodes",
                a.mean.formation.side_rms_error,
                a.mean.formation.side_max_error,
                f(a.mean.formation.min_distance, 3),
                a.mean.formation.near_miss_time,
                a.mean.formation.near_miss_episodes
            )
        };
        md.push_str(&format!(
            "\nFormation keeping — fuzzy: {}; PID: {}.\n\n",
            fm(fz),
            fm(pid)
        ));
        md.push_str(&format!(
            "Plots: `trajectories_{scen}.png`, `responses_{scen}.png`, `errors_{scen}.png`, `sides_{scen}.png`.\n\n"
        ));
    }
    md
}
