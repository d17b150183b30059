//! Sensitivity analysis (SPEC §12): estimators against analytic indices, Morris ranking against
//! a closed-form expectation, exact sharding and resume, job validation, thread-count
//! determinism.

// Parallel arrays (estimates, analytic values, half-widths) read best indexed by factor.
#![allow(clippy::needless_range_loop)]

use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::atomic::{AtomicUsize, Ordering};

use quadform_sensitivity::{
    analyze, analyze_files, builtin_evaluator, eval_shard, evaluate, functions, merge_shards, plan,
    read_shard, Analysis, Design, Job, Method, ModelParameter, Plan, SensitivityError, Shard,
    Target, TestFunction,
};

// ---------------------------------------------------------------- fixtures

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadform-sens-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn job(toml: &str) -> Job {
    Job::from_toml(toml).unwrap_or_else(|e| panic!("job should parse: {e}\n{toml}"))
}

fn plan_of(toml: &str) -> Plan {
    plan(&job(toml)).expect("plan")
}

fn sobol_job(function: &str, samples: usize, seed: u64) -> String {
    format!("method = \"sobol\"\nsamples = {samples}\nseed = {seed}\n[target]\nfunction = \"{function}\"\n")
}

fn morris_job(function: &str, trajectories: usize, levels: usize, seed: u64) -> String {
    format!(
        "method = \"morris\"\ntrajectories = {trajectories}\nlevels = {levels}\nseed = {seed}\n[target]\nfunction = \"{function}\"\n"
    )
}

/// Evaluates a built-in target in memory and analyses it.
fn run_builtin(plan: &Plan) -> Analysis {
    let f = builtin_evaluator(plan).expect("built-in target");
    analyze(plan, &evaluate(plan, f).expect("evaluate")).expect("analyze")
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn bits2(v: &[Vec<f64>]) -> Vec<Vec<u64>> {
    v.iter().map(|r| bits(r)).collect()
}

/// Bit patterns of every number in an analysis (its JSON holds them all; NaN → null).
fn analysis_bits(a: &Analysis) -> String {
    serde_json::to_string(&a.to_json()).expect("json")
}

// ---------------------------------------------------------------- Sobol

#[test]
fn ishigami_sobol_indices_match_analytic_values() {
    let plan = plan_of(&sobol_job("ishigami", 1 << 14, 2024));
    assert_eq!(
        plan.rows.len(),
        (1 << 14) * (3 + 2),
        "N (D + 2) evaluations"
    );
    let Analysis::Sobol(r) = run_builtin(&plan) else {
        panic!("sobol analysis")
    };
    let r = &r[0];
    // Published analytic values for a = 7, b = 0.1.
    let s1 = [0.3139, 0.4424, 0.0];
    let st = [0.5576, 0.4424, 0.2437];
    for i in 0..3 {
        assert!(
            (r.s1[i] - s1[i]).abs() < 0.01,
            "S1[{i}] = {} vs {}",
            r.s1[i],
            s1[i]
        );
        assert!(
            (r.st[i] - st[i]).abs() < 0.01,
            "ST[{i}] = {} vs {}",
            r.st[i],
            st[i]
        );
        // Half-widths: positive, and small at this N (SALib gives ~0.01-0.03 here).
        assert!(
            r.s1_conf[i] > 0.0 && r.s1_conf[i] < 0.05,
            "S1_conf[{i}] = {}",
            r.s1_conf[i]
        );
        assert!(
            r.st_conf[i] > 0.0 && r.st_conf[i] < 0.05,
            "ST_conf[{i}] = {}",
            r.st_conf[i]
        );
    }
    assert_eq!(r.evaluations, plan.rows.len());
}

#[test]
fn g_function_sobol_indices_match_analytic_values() {
    let plan = plan_of(&sobol_job("sobol_g", 1 << 13, 5));
    let Analysis::Sobol(r) = run_builtin(&plan) else {
        panic!("sobol analysis")
    };
    let (s1, st) = (
        TestFunction::SobolG.first_order(),
        TestFunction::SobolG.total(),
    );
    for i in 0..8 {
        assert!(
            (r[0].s1[i] - s1[i]).abs() < 0.02,
            "S1[{i}] = {} vs {}",
            r[0].s1[i],
            s1[i]
        );
        assert!(
            (r[0].st[i] - st[i]).abs() < 0.02,
            "ST[{i}] = {} vs {}",
            r[0].st[i],
            st[i]
        );
    }
}

/// A Saltelli plan like `template` but with A and B drawn i.i.d. uniform (ChaCha8, `seed`).
fn iid_saltelli(template: &Plan, samples: usize, seed: u64) -> Plan {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = template.factors.len();
    let mut rows = Vec::with_capacity(samples * (d + 2));
    for _ in 0..samples {
        let a: Vec<f64> = template
            .factors
            .iter()
            .map(|f| f.value(rng.random::<f64>()))
            .collect();
        let b: Vec<f64> = template
            .factors
            .iter()
            .map(|f| f.value(rng.random::<f64>()))
            .collect();
        rows.push(a.clone());
        for i in 0..d {
            let mut ab = a.clone();
            ab[i] = b[i];
            rows.push(ab);
        }
        rows.push(b);
    }
    Plan {
        rows,
        ..template.clone()
    }
}

/// Mean and z·std over replicates of index `i` of S1, and the mean bootstrap half-width.
fn replicate_spread(plans: &[Plan], i: usize) -> (f64, f64) {
    let runs: Vec<(f64, f64)> = plans
        .iter()
        .map(|p| match run_builtin(p) {
            Analysis::Sobol(r) => (r[0].s1[i], r[0].s1_conf[i]),
            _ => unreachable!(),
        })
        .collect();
    let n = runs.len() as f64;
    let mean = runs.iter().map(|r| r.0).sum::<f64>() / n;
    let sd = (runs.iter().map(|r| (r.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (
        1.959963984540054 * sd,
        runs.iter().map(|r| r.1).sum::<f64>() / n,
    )
}

#[test]
fn bootstrap_half_width_matches_the_spread_of_independent_replicates() {
    // With i.i.d. designs the bootstrap models the sampling exactly: its half-width should match
    // z × the standard deviation of S1 over 40 independent replicates.
    let template = plan_of(&sobol_job("ishigami", 512, 1));
    let iid: Vec<Plan> = (0..40)
        .map(|seed| iid_saltelli(&template, 512, 500 + seed))
        .collect();
    for i in 0..3 {
        let (spread, boot) = replicate_spread(&iid, i);
        let ratio = boot / spread;
        assert!(
            (0.7..1.4).contains(&ratio),
            "S1[{i}]: bootstrap {boot} vs replicate spread {spread}"
        );
    }
    // The scrambled Sobol design is more accurate than i.i.d. sampling, so there the same
    // half-width is conservative (never an underestimate).
    let qmc: Vec<Plan> = (0..20)
        .map(|seed| plan_of(&sobol_job("ishigami", 512, 900 + seed)))
        .collect();
    for i in 0..3 {
        let (spread, boot) = replicate_spread(&qmc, i);
        assert!(
            boot > spread,
            "S1[{i}]: QMC bootstrap {boot} below replicate spread {spread}"
        );
    }
}

// ---------------------------------------------------------------- Morris

/// Expected μ* of the G-function under the Morris design, by enumerating the grid: each factor's
/// value at the time of another factor's step is uniform on the p levels and independent, and
/// every jump pair (l, l + p/2) is equally likely.
fn g_expected_mu_star(levels: usize) -> Vec<f64> {
    let a = functions::SOBOL_G_A;
    let u = |l: usize| l as f64 / (levels - 1) as f64;
    let g = |x: f64, ai: f64| ((4.0 * x - 2.0).abs() + ai) / (1.0 + ai);
    let half = levels / 2;
    let delta = levels as f64 / (2.0 * (levels - 1) as f64);
    let mean_g: Vec<f64> = a
        .iter()
        .map(|&ai| (0..levels).map(|l| g(u(l), ai)).sum::<f64>() / levels as f64)
        .collect();
    (0..a.len())
        .map(|i| {
            let jump = (0..half)
                .map(|l| (g(u(l + half), a[i]) - g(u(l), a[i])).abs())
                .sum::<f64>()
                / half as f64
                / delta;
            jump * (0..a.len())
                .filter(|&j| j != i)
                .map(|j| mean_g[j])
                .product::<f64>()
        })
        .collect()
}

#[test]
fn morris_ranks_the_g_function_factors() {
    let plan = plan_of(&morris_job("sobol_g", 200, 4, 11));
    assert_eq!(plan.rows.len(), 200 * 9);
    let Analysis::Morris(r) = run_builtin(&plan) else {
        panic!("morris analysis")
    };
    let m = &r[0];
    // Documented ranking: x1 > x2 > x3 > x4 > {x5..x8}.
    for i in 0..4 {
        let rest = m.mu_star[i + 1..]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(m.mu_star[i] > rest, "mu* = {:?}", m.mu_star);
    }
    // And the values agree with the closed-form expectation (sampling error of 200 trajectories).
    let expected = g_expected_mu_star(4);
    for i in 0..8 {
        let rel = (m.mu_star[i] - expected[i]).abs() / expected[i];
        assert!(
            rel < 0.1,
            "mu*[{i}] = {} vs expected {}",
            m.mu_star[i],
            expected[i]
        );
        assert!(
            m.mu_star_conf[i] > 0.0 && m.mu_star_conf[i] < 0.2 * m.mu_star[i],
            "conf {:?}",
            m.mu_star_conf
        );
        assert!(m.mu[i].abs() <= m.mu_star[i] && m.sigma[i] > 0.0);
    }
}

#[test]
fn morris_elementary_effects_of_a_linear_function_are_exact() {
    // y = Σ c_i x_i: every elementary effect of factor i is c_i (hi_i − lo_i) per unit of the
    // normalised range; μ = c_i (hi − lo), μ* = |μ|, σ = 0.
    let toml = r#"
method = "morris"
trajectories = 8
levels = 6
seed = 3
[target]
function = "ishigami"
[[factors]]
name = "a"
lo = -1.0
hi = 3.0
[[factors]]
name = "b"
lo = 10.0
hi = 10.5
[[factors]]
name = "c"
lo = 0.0
hi = 2.0
"#;
    let plan = plan_of(toml);
    let c = [2.0, -4.0, 0.0];
    let y = evaluate(&plan, |x: &[f64]| {
        vec![c[0] * x[0] + c[1] * x[1] + c[2] * x[2]]
    })
    .expect("evaluate");
    let Analysis::Morris(r) = analyze(&plan, &y).expect("analyze") else {
        unreachable!()
    };
    let want = [2.0 * 4.0, -4.0 * 0.5, 0.0];
    for i in 0..3 {
        assert!(
            (r[0].mu[i] - want[i]).abs() < 1e-9,
            "mu[{i}] = {}",
            r[0].mu[i]
        );
        assert!((r[0].mu_star[i] - want[i].abs()).abs() < 1e-9);
        assert!(r[0].sigma[i] < 1e-9);
    }
    // Every row is on the 6-level grid of its factor.
    for row in &plan.rows {
        for (x, f) in row.iter().zip(&plan.factors) {
            let level = (x - f.lo) / (f.hi - f.lo) * 5.0;
            assert!(
                (level - level.round()).abs() < 1e-9,
                "{x} is off the grid of {}",
                f.name
            );
        }
    }
}

// ---------------------------------------------------------------- one-at-a-time

#[test]
fn oat_sweeps_follow_the_function() {
    let toml = "method = \"oat\"\nlevels = 7\nnominal = [0.5, 1.0, 0.0]\n[target]\nfunction = \"ishigami\"\n";
    let plan = plan_of(toml);
    assert_eq!(plan.rows.len(), 3 * 7);
    let Analysis::Oat(r) = run_builtin(&plan) else {
        unreachable!()
    };
    let pi = std::f64::consts::PI;
    for i in 0..3 {
        for l in 0..7 {
            let v = -pi + l as f64 / 6.0 * 2.0 * pi;
            assert!((r[0].levels[i][l] - v).abs() < 1e-12);
            let mut x = [0.5, 1.0, 0.0];
            x[i] = v;
            assert_eq!(r[0].values[i][l], functions::ishigami(x[0], x[1], x[2]));
        }
    }
    // x2 alone: 7 sin² x2 over the sweep (levels include ±π/3·k): swing = 7·max sin² − 0.
    let s2: Vec<f64> = r[0].levels[1]
        .iter()
        .map(|&v| 7.0 * v.sin().powi(2))
        .collect();
    let want =
        s2.iter().copied().fold(f64::MIN, f64::max) - s2.iter().copied().fold(f64::MAX, f64::min);
    assert!((r[0].swing[1] - want).abs() < 1e-12);
}

// ---------------------------------------------------------------- sharding

#[test]
fn shard_and_merge_equal_the_unsharded_run_exactly() {
    let dir = scratch("merge");
    for toml in [
        sobol_job("ishigami", 256, 9),
        morris_job("sobol_g", 20, 4, 9),
    ] {
        let plan = plan_of(&toml);
        let f = builtin_evaluator(&plan).expect("built-in");
        let whole = evaluate(&plan, &f).expect("evaluate");
        let reference = analyze(&plan, &whole).expect("analyze");
        let n = 3;
        let paths: Vec<PathBuf> = (1..=n)
            .map(|k| dir.join(format!("{}-{k}.jsonl", plan.method().name())))
            .collect();
        for (k, path) in (1..=n).zip(&paths) {
            let run =
                eval_shard(&plan, Shard::new(k, n).expect("shard"), path, &f).expect("shard run");
            assert_eq!(run.evaluated, run.rows);
            assert_eq!(run.skipped, 0);
            // The file holds exactly the rows i ≡ k − 1 (mod n).
            let file = read_shard(path).expect("read");
            let mut rows: Vec<usize> = file.rows.iter().map(|r| r.0).collect();
            rows.sort_unstable();
            assert_eq!(
                rows,
                (k - 1..plan.rows.len()).step_by(n).collect::<Vec<_>>()
            );
        }
        let merged = merge_shards(&plan, &paths).expect("merge");
        assert_eq!(
            bits2(&merged),
            bits2(&whole),
            "merged outputs are the unsharded outputs bit for bit"
        );
        let from_files = analyze_files(&plan, &paths).expect("analyze files");
        assert_eq!(analysis_bits(&from_files), analysis_bits(&reference));
        assert_eq!(from_files, reference);

        // A missing shard names its rows; a shard given twice names the repeats.
        match merge_shards(&plan, &paths[..2]) {
            Err(SensitivityError::MissingRows { rows }) => {
                assert_eq!(rows, (2..plan.rows.len()).step_by(3).collect::<Vec<_>>());
            }
            other => panic!("expected missing rows, got {other:?}"),
        }
        let twice = [
            paths[0].clone(),
            paths[1].clone(),
            paths[2].clone(),
            paths[1].clone(),
        ];
        match merge_shards(&plan, &twice) {
            Err(SensitivityError::DuplicateRows { rows }) => {
                assert_eq!(rows, (1..plan.rows.len()).step_by(3).collect::<Vec<_>>())
            }
            other => panic!("expected duplicate rows, got {other:?}"),
        }
    }
}

#[test]
fn merge_refuses_shards_of_another_plan() {
    let dir = scratch("foreign");
    let plan_a = plan_of(&sobol_job("ishigami", 16, 1));
    let plan_b = plan_of(&sobol_job("ishigami", 16, 2));
    assert_ne!(plan_a.job_hash, plan_b.job_hash);
    let path = dir.join("a.jsonl");
    eval_shard(
        &plan_a,
        Shard::whole(),
        &path,
        builtin_evaluator(&plan_a).expect("f"),
    )
    .expect("run");
    let err = merge_shards(&plan_b, &[&path]).expect_err("foreign shard");
    assert!(err.to_string().contains(&plan_a.job_hash), "{err}");
    // Resuming into a file of another shard is refused too.
    let err = eval_shard(
        &plan_a,
        Shard::new(1, 2).expect("shard"),
        &path,
        |_: &[f64]| vec![0.0],
    )
    .expect_err("wrong shard");
    assert!(err.to_string().contains("not shard 1/2"), "{err}");
}

#[test]
fn resume_skips_completed_rows_and_tolerates_a_truncated_line() {
    let dir = scratch("resume");
    let plan = plan_of(&sobol_job("ishigami", 64, 4));
    let f = builtin_evaluator(&plan).expect("built-in");
    let shard = Shard::new(2, 3).expect("shard");
    let in_shard = shard.rows(plan.rows.len()).count();
    let path = dir.join("shard-2.jsonl");
    let calls = AtomicUsize::new(0);
    let counted = |x: &[f64]| {
        calls.fetch_add(1, Ordering::SeqCst);
        f(x)
    };

    // First run is interrupted: the model fails (wrong output count) after 30 evaluations.
    let failing = |x: &[f64]| {
        if calls.fetch_add(1, Ordering::SeqCst) >= 30 {
            vec![]
        } else {
            f(x)
        }
    };
    let err = eval_shard(&plan, shard, &path, failing).expect_err("interrupted run");
    assert!(
        matches!(err, SensitivityError::OutputCount { got: 0, .. }),
        "{err}"
    );
    let written = read_shard(&path).expect("partial file").rows.len();
    assert!(
        written > 0 && written <= 30,
        "{written} rows written before the failure"
    );

    // Cut the last line in half, as a crash mid-write would.
    let text = std::fs::read_to_string(&path).expect("read");
    let cut = text.trim_end().rfind('\n').expect("two lines") + 1 + 7;
    std::fs::write(&path, &text[..cut]).expect("truncate");
    let complete = written - 1;
    assert_eq!(
        read_shard(&path).expect("truncated file").rows.len(),
        complete
    );

    calls.store(0, Ordering::SeqCst);
    let run = eval_shard(&plan, shard, &path, counted).expect("resume");
    assert_eq!(run.skipped, complete);
    assert_eq!(run.evaluated, in_shard - complete);
    assert_eq!(
        calls.load(Ordering::SeqCst),
        in_shard - complete,
        "only the missing rows are evaluated"
    );

    // A second resume evaluates nothing.
    calls.store(0, Ordering::SeqCst);
    let run = eval_shard(&plan, shard, &path, counted).expect("resume again");
    assert_eq!(
        (run.skipped, run.evaluated, calls.load(Ordering::SeqCst)),
        (in_shard, 0, 0)
    );

    // A file whose last record lost only its newline keeps that record, and the next row is
    // written on a line of its own: drop one earlier row and the final newline, then resume.
    let text = std::fs::read_to_string(&path).expect("read");
    let mut lines: Vec<&str> = text.lines().collect();
    lines.remove(lines.len() - 2);
    std::fs::write(&path, lines.join("\n")).expect("rewrite without final newline");
    calls.store(0, Ordering::SeqCst);
    let run = eval_shard(&plan, shard, &path, counted).expect("resume without newline");
    assert_eq!(
        (run.skipped, run.evaluated, calls.load(Ordering::SeqCst)),
        (in_shard - 1, 1, 1)
    );
    assert_eq!(read_shard(&path).expect("read").rows.len(), in_shard);

    // The resumed shard plus the other two merge to the unsharded outputs exactly.
    let others: Vec<PathBuf> = [1, 3]
        .iter()
        .map(|&k| {
            let p = dir.join(format!("shard-{k}.jsonl"));
            eval_shard(&plan, Shard::new(k, 3).expect("shard"), &p, &f).expect("run");
            p
        })
        .collect();
    let merged = merge_shards(&plan, &[&others[0], &path, &others[1]]).expect("merge");
    assert_eq!(
        bits2(&merged),
        bits2(&evaluate(&plan, &f).expect("evaluate"))
    );
}

#[test]
fn non_finite_outputs_are_refused_by_the_analysis_naming_the_row() {
    let dir = scratch("nan");
    let plan = plan_of(&sobol_job("ishigami", 8, 1));
    let path = dir.join("nan.jsonl");
    let bad_row = plan.rows[13].clone();
    eval_shard(&plan, Shard::whole(), &path, |x: &[f64]| {
        vec![if x == bad_row.as_slice() {
            f64::NAN
        } else {
            1.0
        }]
    })
    .expect("run");
    let err = analyze_files(&plan, &[&path]).expect_err("NaN output");
    assert!(
        matches!(err, SensitivityError::NonFinite { row: 13, .. }),
        "{err}"
    );
}

// ---------------------------------------------------------------- jobs and plans

#[test]
fn bad_job_toml_gives_an_error_naming_the_field() {
    let base = "[target]\nfunction = \"ishigami\"\n";
    let cases: &[(&str, &str)] = &[
        ("method = \"sobol\"\nsampels = 64\n", "sampels"),
        ("method = \"sobol\"\nsamples = 0\n", "samples"),
        ("method = \"sobol\"\nsamples = 100000\n", "samples"),
        ("method = \"sobol\"\nseed = \"one\"\n", "seed"),
        ("method = \"sobol\"\nconfidence = 1.5\n", "confidence"),
        ("method = \"sobol\"\nbootstrap = 1\n", "bootstrap"),
        ("method = \"sobol\"\ntrajectories = 4\n", "trajectories"),
        ("method = \"morris\"\nlevels = 3\n", "levels"),
        ("method = \"morris\"\ntrajectories = 1\n", "trajectories"),
        ("method = \"morris\"\nsamples = 64\n", "samples"),
        ("method = \"oat\"\nnominal = [0.0, 9.0, 0.0]\n", "nominal[1]"),
        ("method = \"oat\"\nnominal = [0.0]\n", "nominal"),
        ("method = \"sobel\"\n", "sobel"),
        ("samples = 64\n", "method"),
        ("method = \"sobol\"\noutputs = [\"y\", \"z\"]\n", "outputs"),
        (
            "method = \"sobol\"\n[[factors]]\nname = \"a\"\nlo = 0.0\nhi = 1.0\n[[factors]]\nname = \"b\"\nlo = 0.0\nhi = -1.0\n[[factors]]\nname = \"c\"\nlo = 0.0\nhi = 1.0\n",
            "factors[1].hi",
        ),
        (
            "method = \"sobol\"\n[[factors]]\nname = \"a\"\nlo = 0.0\nhi = 1.0\nwidth = 2\n",
            "width",
        ),
    ];
    for (head, field) in cases {
        let text = format!("{head}{base}");
        let err = Job::from_toml(&text).expect_err(&format!("should fail: {text}"));
        assert!(
            err.to_string().contains(field),
            "error for {head:?} does not name `{field}`: {err}"
        );
    }
    // A target table of an unknown function, and a missing target.
    let err = Job::from_toml("method = \"sobol\"\n[target]\nfunction = \"rosenbrock\"\n")
        .expect_err("unknown function");
    assert!(err.to_string().contains("rosenbrock"), "{err}");
    let err = Job::from_toml("method = \"sobol\"\n").expect_err("no target");
    assert!(err.to_string().contains("target"), "{err}");
}

const MODEL_JOB: &str = r#"
method = "morris"
trajectories = 4
outputs = ["rmse.mean", "rmse.wind"]
[[factors]]
name = "shift_xy"
lo = -0.5
hi = 0.5
[[factors]]
name = "width_att"
lo = 0.6
hi = 1.4
[target.model]
preset = "paper"
[[target.model.factors]]
factor = "shift_xy"
parameter = "center_shift"
channels = ["x", "y"]
[[target.model.factors]]
factor = "width_att"
parameter = "width_scale"
channels = ["roll", "pitch", "yaw"]
"#;

#[test]
fn model_target_parses_into_factor_specs() {
    let job = job(MODEL_JOB);
    let Target::Model(model) = &job.target else {
        panic!("model target")
    };
    assert_eq!(model.preset, "paper");
    assert_eq!(model.factors.len(), 2);
    assert_eq!(model.factors[1].parameter, ModelParameter::WidthScale);
    assert_eq!(model.factors[1].channels.len(), 3);
    let plan = plan(&job).expect("plan");
    assert!(
        builtin_evaluator(&plan).is_none(),
        "the model is evaluated by ModelEvaluator"
    );
    assert_eq!(plan.outputs, ["rmse.mean", "rmse.wind"]);
    // Two outputs from a stand-in closure: two reports, in output order.
    let y = evaluate(&plan, |x: &[f64]| vec![x[0] * x[0], 3.0 * x[1]]).expect("evaluate");
    let a = analyze(&plan, &y).expect("analyze");
    let json = a.to_json();
    assert_eq!(json.as_array().map(|v| v.len()), Some(2));
    assert_eq!(json[1]["output"], "rmse.wind");
    assert!((json[1]["mu"][1].as_f64().expect("mu") - 3.0 * 0.8).abs() < 1e-12);

    // Specs must refer to job factors, and every factor must be driven.
    let bad = MODEL_JOB.replace("factor = \"width_att\"", "factor = \"width\"");
    let err = Job::from_toml(&bad).expect_err("unknown factor");
    assert!(
        err.to_string().contains("target.model.factors[1].factor"),
        "{err}"
    );
    let bad = MODEL_JOB.replace("channels = [\"x\", \"y\"]", "channels = [\"x\", \"w\"]");
    let err = Job::from_toml(&bad).expect_err("unknown channel");
    assert!(
        err.to_string().contains("channels") || err.to_string().contains("`w`"),
        "{err}"
    );
    // Wrong output count from the closure names the row.
    let err = evaluate(&plan, |_: &[f64]| vec![1.0]).expect_err("one output of two");
    assert!(
        matches!(
            err,
            SensitivityError::OutputCount {
                row: 0,
                got: 1,
                expected: 2
            }
        ),
        "{err}"
    );
}

#[test]
fn plan_round_trips_through_json_and_refuses_edits() {
    let dir = scratch("plan");
    let plan = plan_of(&sobol_job("ishigami", 32, 77));
    assert_eq!(plan.method(), Method::Sobol);
    assert!(matches!(plan.design, Design::Sobol { samples: 32 }));
    let path = dir.join("plan.json");
    plan.save(&path).expect("save");
    let back = Plan::load(&path).expect("load");
    assert_eq!(bits2(&back.rows), bits2(&plan.rows));
    assert_eq!(back, plan);
    let text = std::fs::read_to_string(&path).expect("read");
    let json: serde_json::Value = serde_json::from_str(&text).expect("json");
    assert_eq!(json["method"], "sobol");
    assert_eq!(json["samples"], 32);
    // Same job, same hash and rows; another seed changes both.
    assert_eq!(plan_of(&sobol_job("ishigami", 32, 77)), plan);
    let edited = text.replace("\"seed\": 77", "\"seed\": 78");
    assert!(
        Plan::from_json(&edited).is_err(),
        "hash must catch an edited seed"
    );
}

#[test]
fn reports_have_the_issue_keys() {
    let plan = plan_of(&sobol_job("ishigami", 64, 1));
    let a = run_builtin(&plan);
    let json = a.to_json();
    for key in [
        "method",
        "factors",
        "S1",
        "S1_conf",
        "ST",
        "ST_conf",
        "evaluations",
    ] {
        assert!(json.get(key).is_some(), "sobol report lacks {key}: {json}");
    }
    assert_eq!(json["method"], "sobol");
    assert_eq!(json["evaluations"], 64 * 5);
    assert_eq!(json["factors"][2], "x3");
    let md = a.to_markdown();
    assert!(
        md.contains("| factor | S1 | ± | ST | ± |") && md.contains("| x2 |"),
        "{md}"
    );

    let plan = plan_of(&morris_job("ishigami", 6, 4, 1));
    let json = run_builtin(&plan).to_json();
    for key in [
        "method",
        "factors",
        "mu",
        "mu_star",
        "sigma",
        "mu_star_conf",
        "evaluations",
    ] {
        assert!(json.get(key).is_some(), "morris report lacks {key}: {json}");
    }
    assert_eq!(json["evaluations"], 6 * 4);
}

// ---------------------------------------------------------------- determinism

/// (analysis, design rows, merged shard outputs) as bit patterns.
type RunBits = (String, Vec<Vec<u64>>, Vec<Vec<u64>>);

#[test]
fn same_seed_gives_identical_results_on_one_and_two_threads() {
    let dir = scratch("threads");
    for toml in [
        sobol_job("ishigami", 512, 31),
        morris_job("sobol_g", 30, 6, 31),
    ] {
        let results: Vec<RunBits> = [1, 2]
            .iter()
            .map(|&threads| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("pool");
                pool.install(|| {
                    let plan = plan_of(&toml);
                    let a = run_builtin(&plan);
                    let path = dir.join(format!("t{threads}.jsonl"));
                    let _ = std::fs::remove_file(&path);
                    eval_shard(
                        &plan,
                        Shard::whole(),
                        &path,
                        builtin_evaluator(&plan).expect("f"),
                    )
                    .expect("shard");
                    let merged = merge_shards(&plan, &[&path]).expect("merge");
                    (analysis_bits(&a), bits2(&plan.rows), bits2(&merged))
                })
            })
            .collect();
        assert_eq!(results[0], results[1], "1 and 2 threads differ for {toml}");
    }
}
