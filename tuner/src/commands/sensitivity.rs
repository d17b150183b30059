//! `quadform sensitivity` (SPEC §12): one-process runs, and plan / eval / analyze for shards.
//!
//! Exit codes: 2 for a bad job, plan or shard file (the message names the field, row or file),
//! 1 for failures while running (writing files, a model row that fails).

use quadform_model::Named;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, Context};
use indicatif::{ProgressBar, ProgressStyle};

use crate::cli::{
    FunctionName, SensitivityArgs, SensitivityCommand, SensitivityJobArgs, SensitivityMethod,
};
use crate::error::{CliError, CliResult};
use plotters::style::RGBColor;

use quadform_plot::bars::{
    bar_grid, curve_grid, scatter_grid, BarGroup, BarPanel, Curve, CurvePanel, ScatterPanel,
    ScatterPoint,
};
use quadform_plot::PALETTE;
use quadform_sensitivity::{
    self, analyze, analyze_files, eval_shard, model, read_shard, Analysis, Design, Job, Method,
    ModelEvaluator, Plan, SensitivityError, Shard, Target, TestFunction, DIVERGED_RMSE,
};

pub fn run(args: &SensitivityArgs) -> CliResult<()> {
    match &args.command {
        None => run_job(args),
        Some(SensitivityCommand::Plan { job, out }) => plan_command(job, out),
        Some(SensitivityCommand::Eval { plan, shard, out }) => eval_command(plan, shard, out),
        Some(SensitivityCommand::Analyze {
            plan,
            out,
            json,
            shards,
        }) => analyze_command(plan, out.as_deref(), *json, shards),
    }
}

/// The exit-code class of a sensitivity error: the user's input (2) or a failure while running (1).
fn cli_error(e: SensitivityError) -> CliError {
    match e {
        SensitivityError::Config(c) => CliError::Config(c),
        SensitivityError::Io { ref source, .. }
            if source.kind() != std::io::ErrorKind::NotFound =>
        {
            CliError::Runtime(anyhow!("{e}"))
        }
        SensitivityError::OutputCount { .. }
        | SensitivityError::Outputs(_)
        | SensitivityError::NonFinite { .. } => CliError::Runtime(anyhow!("{e}")),
        other => CliError::usage(other.to_string()),
    }
}

fn method_of(m: SensitivityMethod) -> Method {
    match m {
        SensitivityMethod::Oat => Method::Oat,
        SensitivityMethod::Morris => Method::Morris,
        SensitivityMethod::Sobol => Method::Sobol,
    }
}

fn function_of(f: FunctionName) -> TestFunction {
    match f {
        FunctionName::Ishigami => TestFunction::Ishigami,
        FunctionName::SobolG => TestFunction::SobolG,
    }
}

/// The job of a command line: the file, a built-in function's job, or the built-in model job;
/// then `--method`, `--samples` and `--seed`. Checked (errors name the field).
pub fn job_from_args(a: &SensitivityJobArgs) -> CliResult<Job> {
    let method = a.method.map(method_of);
    let mut job = match (&a.job_file, a.function) {
        (Some(path), _) => Job::load(path).map_err(cli_error)?,
        (None, Some(f)) => {
            let text = format!(
                "method = \"{}\"\n[target]\nfunction = \"{}\"\n",
                method.unwrap_or(Method::Morris).name(),
                function_of(f).name()
            );
            Job::from_toml(&text).map_err(cli_error)?
        }
        (None, None) => model::default_job(method.unwrap_or(Method::Morris)).map_err(cli_error)?,
    };
    if let Some(m) = method {
        job.method = m;
    }
    if let Some(n) = a.samples {
        match job.method {
            Method::Sobol => job.samples = Some(n),
            Method::Morris => job.trajectories = Some(n),
            Method::Oat => job.levels = Some(n),
        }
    }
    if let Some(s) = a.seed {
        job.seed = Some(s);
    }
    job.resolve().map_err(cli_error)?;
    Ok(job)
}

/// What evaluates the rows of a plan.
enum Evaluator {
    Function(TestFunction),
    Model(ModelEvaluator),
}

impl Evaluator {
    fn of(plan: &Plan) -> CliResult<Evaluator> {
        Ok(match &plan.target {
            Target::Function(f) => Evaluator::Function(*f),
            Target::Model(_) => Evaluator::Model(
                ModelEvaluator::from_plan(plan)
                    .map_err(cli_error)?
                    .ok_or_else(|| CliError::usage("not a model plan"))?,
            ),
        })
    }

    fn eval(&self, x: &[f64]) -> Vec<f64> {
        match self {
            Evaluator::Function(f) => vec![f.eval(x)],
            Evaluator::Model(m) => m.eval(x),
        }
    }

    /// A progress bar over `rows` rows (shown for the model only; hidden off a terminal).
    fn bar(&self, rows: usize, quiet: bool) -> ProgressBar {
        let runs = match self {
            Evaluator::Model(m) if !quiet => m.runs_per_row(),
            _ => return ProgressBar::hidden(),
        };
        let bar = ProgressBar::new(rows as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} rows ({msg}) eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(format!("{runs} simulations each"));
        bar
    }

    /// After a run: an invalid row is an error (1); diverged runs are reported on stderr.
    fn finish(&self) -> CliResult<()> {
        let Evaluator::Model(m) = self else {
            return Ok(());
        };
        let (failed, first) = m.failures();
        if failed > 0 {
            return Err(CliError::Runtime(anyhow!(
                "{failed} design rows gave an invalid scenario (written as null); first: {}",
                first.unwrap_or_default()
            )));
        }
        let diverged = m.diverged_runs();
        if diverged > 0 {
            eprintln!(
                "warning: {diverged} simulations diverged; each counts as a formation RMSE of {DIVERGED_RMSE} m"
            );
        }
        Ok(())
    }
}

/// Evaluates every row of a plan in this process, with a progress bar.
fn evaluate_all(plan: &Plan, quiet: bool) -> CliResult<Vec<Vec<f64>>> {
    let evaluator = Evaluator::of(plan)?;
    let bar = evaluator.bar(plan.rows.len(), quiet);
    let outputs = quadform_sensitivity::evaluate(plan, |x: &[f64]| {
        let y = evaluator.eval(x);
        bar.inc(1);
        y
    })
    .map_err(cli_error)?;
    bar.finish_and_clear();
    evaluator.finish()?;
    Ok(outputs)
}

fn create_dir(dir: &Path) -> CliResult<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating {}", dir.display()))
        .map_err(CliError::from)
}

fn write_text(path: &Path, text: &str) -> CliResult<()> {
    std::fs::write(path, text)
        .with_context(|| format!("writing {}", path.display()))
        .map_err(CliError::from)
}

/// `quadform sensitivity [JOB.toml]`: plan, evaluate, analyse and report in one process.
fn run_job(args: &SensitivityArgs) -> CliResult<()> {
    let job = job_from_args(&args.job)?;
    let plan = quadform_sensitivity::plan(&job).map_err(cli_error)?;
    create_dir(&args.out)?;
    let job_text = toml::to_string(&job).context("encoding the job as TOML")?;
    write_text(&args.out.join("job.toml"), &job_text)?;
    plan.save(&args.out.join("plan.json")).map_err(cli_error)?;
    let start = Instant::now();
    let outputs = evaluate_all(&plan, args.json)?;
    let elapsed = start.elapsed().as_secs_f64();
    let analysis = analyze(&plan, &outputs).map_err(cli_error)?;
    let written = write_reports(&args.out, &plan, &analysis)?;
    if args.json {
        crate::outln!("{}", analysis.to_json_string())?;
    } else {
        crate::out!("{}", analysis.to_markdown())?;
        crate::outln!(
            "{} evaluations in {elapsed:.1} s. Wrote {} and {}.",
            plan.rows.len(),
            args.out.join("job.toml").display(),
            written
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    Ok(())
}

/// `quadform sensitivity plan`: writes the plan file.
fn plan_command(job: &SensitivityJobArgs, out: &Path) -> CliResult<()> {
    let job = job_from_args(job)?;
    let plan = quadform_sensitivity::plan(&job).map_err(cli_error)?;
    plan.save(out).map_err(cli_error)?;
    crate::outln!(
        "{} rows ({} of {} factors, seed {}), job {}: wrote {}",
        plan.rows.len(),
        plan.method().name(),
        plan.factors.len(),
        plan.seed,
        plan.job_hash,
        out.display()
    )?;
    Ok(())
}

/// `quadform sensitivity eval`: evaluates (or resumes) one shard.
fn eval_command(plan_path: &Path, shard: &str, out: &Path) -> CliResult<()> {
    let plan = Plan::load(plan_path).map_err(cli_error)?;
    let shard: Shard = shard.parse()?;
    let evaluator = Evaluator::of(&plan)?;
    let rows = shard.rows(plan.rows.len()).count();
    let bar = evaluator.bar(rows, false);
    // Only for the bar's starting point; eval_shard itself checks the file.
    if let Ok(f) = read_shard(out) {
        if f.job_hash == plan.job_hash && f.shard == shard {
            bar.set_position(f.rows.len() as u64);
        }
    }
    let start = Instant::now();
    let run = eval_shard(&plan, shard, out, |x: &[f64]| {
        let y = evaluator.eval(x);
        bar.inc(1);
        y
    })
    .map_err(cli_error)?;
    bar.finish_and_clear();
    evaluator.finish()?;
    crate::outln!(
        "shard {}: {} rows, {} already in {}, {} evaluated in {:.1} s",
        run.shard,
        run.rows,
        run.skipped,
        out.display(),
        run.evaluated,
        start.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// `quadform sensitivity analyze`: merges the shards and reports.
fn analyze_command(
    plan_path: &Path,
    out: Option<&Path>,
    json: bool,
    shards: &[PathBuf],
) -> CliResult<()> {
    let plan = Plan::load(plan_path).map_err(cli_error)?;
    let analysis = analyze_files(&plan, shards).map_err(cli_error)?;
    let written = match out {
        Some(dir) => {
            create_dir(dir)?;
            write_reports(dir, &plan, &analysis)?
        }
        None => Vec::new(),
    };
    if json {
        crate::outln!("{}", analysis.to_json_string())?;
    } else {
        crate::out!("{}", analysis.to_markdown())?;
        if !written.is_empty() {
            crate::outln!(
                "Wrote {}.",
                written
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )?;
        }
    }
    Ok(())
}

/// Writes report.json, report.md and the method's plot into `dir`; returns their paths.
pub fn write_reports(dir: &Path, plan: &Plan, analysis: &Analysis) -> CliResult<Vec<PathBuf>> {
    let json = dir.join("report.json");
    analysis.write_json(&json).map_err(cli_error)?;
    let png = dir.join(format!("{}.png", plan.method().name()));
    plot_analysis(&png, plan, analysis)?;
    let md = dir.join("report.md");
    let mut text = describe_plan(plan);
    text.push_str(&analysis.to_markdown());
    let _ = writeln!(
        text,
        "![{} plot]({})",
        plan.method().name(),
        png.file_name().and_then(|n| n.to_str()).unwrap_or_default()
    );
    write_text(&md, &text)?;
    Ok(vec![json, md, png])
}

/// The Markdown head of a report: what was analysed and how.
pub fn describe_plan(plan: &Plan) -> String {
    let mut s = format!("# Sensitivity analysis ({})\n\n", plan.method().name());
    match &plan.target {
        Target::Function(f) => {
            let _ = writeln!(s, "- Target: the built-in function `{}`.", f.name());
        }
        Target::Model(m) => {
            let cases: Vec<&str> = m.scenarios.iter().map(|c| c.name()).collect();
            let runs: usize = m
                .scenarios
                .iter()
                .map(|c| {
                    if c.name() == "nominal" {
                        1
                    } else {
                        m.seeds.len()
                    }
                })
                .sum();
            let _ = writeln!(
                s,
                "- Target: the formation, preset `{}`, cases {}, seeds {:?}, {} s per run \
                 ({runs} simulations per row); output = formation RMSE (mean of x, y, z; m), \
                 per case (mean over seeds) and `rmse.mean` over the cases.",
                m.preset,
                cases.join(", "),
                m.seeds,
                m.duration
            );
            for (k, v) in &m.set {
                let _ = writeln!(s, "- Fixed: `{k} = {v}`.");
            }
        }
    }
    let design = match &plan.design {
        Design::Oat { levels, .. } => format!("one-at-a-time, {levels} levels per factor"),
        Design::Morris {
            trajectories,
            levels,
        } => format!("Morris, r = {trajectories} trajectories, p = {levels} levels"),
        Design::Sobol { samples } => format!("Sobol/Saltelli, N = {samples}"),
    };
    let _ = writeln!(
        s,
        "- Design: {design}; {} rows; seed {}; bootstrap {} resamples at {} %; job `{}`.\n",
        plan.rows.len(),
        plan.seed,
        plan.bootstrap.resamples,
        plan.bootstrap.confidence * 100.0,
        &plan.job_hash[..plan.job_hash.len().min(16)]
    );
    s.push_str("| factor | range | drives |\n|---|---|---|\n");
    for f in &plan.factors {
        let drives = match &plan.target {
            Target::Function(_) => String::new(),
            Target::Model(m) => m
                .factors
                .iter()
                .filter(|spec| spec.factor == f.name)
                .map(|spec| spec.keys().join(", "))
                .collect::<Vec<_>>()
                .join(", "),
        };
        let _ = writeln!(s, "| {} | [{}, {}] | {} |", f.name, f.lo, f.hi, drives);
    }
    s.push('\n');
    s
}

/// Canvas size and columns for `panels` panels of `(w, h)` each.
fn layout(panels: usize, cols: usize, w: u32, h: u32) -> (usize, (u32, u32)) {
    let cols = cols.min(panels).max(1);
    let rows = panels.div_ceil(cols).max(1);
    (cols, (w * cols as u32, h * rows as u32 + 40))
}

/// The method's plot: Sobol S1/ST bars with half-widths, Morris μ*–σ plane, one-at-a-time
/// curves (one panel per factor, one curve per output).
pub fn plot_analysis(path: &Path, plan: &Plan, analysis: &Analysis) -> CliResult<()> {
    let pct = plan.bootstrap.confidence * 100.0;
    let drawn = match analysis {
        Analysis::Sobol(v) => {
            let panels: Vec<BarPanel> = v
                .iter()
                .map(|r| BarPanel {
                    title: format!("{} ({} evaluations)", r.output, r.evaluations),
                    value_label: format!("Sobol index (whiskers: {pct} % bootstrap half-width)"),
                    categories: &r.factors,
                    groups: vec![
                        BarGroup {
                            label: "S1 (first order)".into(),
                            color: PALETTE[0],
                            values: &r.s1,
                            conf: Some(&r.s1_conf),
                        },
                        BarGroup {
                            label: "ST (total)".into(),
                            color: PALETTE[1],
                            values: &r.st,
                            conf: Some(&r.st_conf),
                        },
                    ],
                })
                .collect();
            let rows = plan.factors.len() as u32;
            let (cols, size) = layout(panels.len(), 2, 760, 150 + 46 * rows);
            bar_grid(path, "Sobol indices", &panels, cols, size)
        }
        Analysis::Morris(v) => {
            let panels: Vec<ScatterPanel> = v
                .iter()
                .map(|r| ScatterPanel {
                    title: format!("{} ({} evaluations)", r.output, r.evaluations),
                    x_label: format!("μ* (mean |elementary effect|; whiskers {pct} %)"),
                    y_label: "σ (std of elementary effects)".into(),
                    points: r
                        .factors
                        .iter()
                        .enumerate()
                        .map(|(i, name)| ScatterPoint {
                            label: name.clone(),
                            x: r.mu_star[i],
                            y: r.sigma[i],
                            x_err: Some(r.mu_star_conf[i]),
                        })
                        .collect(),
                    rays: vec![(1.0, "σ = μ*".into()), (0.1, "σ = 0.1 μ*".into())],
                })
                .collect();
            let (cols, size) = layout(panels.len(), 2, 760, 600);
            scatter_grid(path, "Morris screening: μ* vs σ", &panels, cols, size)
        }
        Analysis::Oat(v) => {
            let Some(first) = v.first() else {
                return Ok(());
            };
            let model = matches!(plan.target, Target::Model(_));
            let y_label = if model {
                "formation RMSE (m)".to_string()
            } else {
                first.output.clone()
            };
            let panels: Vec<CurvePanel> = first
                .factors
                .iter()
                .enumerate()
                .map(|(i, factor)| CurvePanel {
                    title: format!("sweep of {factor}"),
                    x_label: factor.clone(),
                    y_label: y_label.clone(),
                    curves: v
                        .iter()
                        .enumerate()
                        .map(|(k, r)| Curve {
                            color: PALETTE[k % PALETTE.len()],
                            x: &r.levels[i],
                            y: &r.values[i],
                        })
                        .collect(),
                    marker: Some(first.nominal[i]),
                })
                .collect();
            let mut legend: Vec<(String, RGBColor)> = v
                .iter()
                .enumerate()
                .map(|(k, r)| (r.output.clone(), PALETTE[k % PALETTE.len()]))
                .collect();
            legend.push(("nominal point (dashed)".into(), RGBColor(120, 120, 120)));
            let (cols, size) = layout(panels.len(), 3, 520, 380);
            curve_grid(
                path,
                "One-at-a-time sweeps (other factors at the nominal point)",
                &panels,
                &legend,
                cols,
                (size.0, size.1 + 26),
            )
        }
    };
    drawn
        .with_context(|| format!("plotting {}", path.display()))
        .map_err(CliError::from)
}
