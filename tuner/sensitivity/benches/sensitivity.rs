//! Speed of the Sobol analysis (estimators + 1000 bootstrap resamples) at N = 2^14 on Ishigami,
//! and of the Saltelli design; of one row of the built-in model job (5 simulations of 30 s) and
//! of the plan-time validity check of its 200 rows.

use criterion::{criterion_group, criterion_main, Criterion};
use quadform_sensitivity::model::default_job;
use quadform_sensitivity::{analyze, evaluate, plan, Evaluator, Job, Method};

const JOB: &str = r#"
method = "sobol"
samples = 16384
seed = 7
bootstrap = 1000
[target]
function = "ishigami"
"#;

fn bench(c: &mut Criterion) {
    let job = Job::from_toml(JOB).expect("bench job parses");
    let sobol_plan = plan(&job).expect("bench plan");
    let f = Evaluator::new(&sobol_plan).expect("built-in target");
    let outputs = evaluate(&sobol_plan, |x: &[f64]| f.eval(x)).expect("evaluation");
    let mut g = c.benchmark_group("sobol_ishigami_n16384");
    g.sample_size(10);
    g.bench_function("design", |b| b.iter(|| plan_of(&job)));
    g.bench_function("analysis_1000_resamples", |b| {
        b.iter(|| analyze(&sobol_plan, &outputs).expect("analysis"))
    });
    g.finish();

    let job = default_job(Method::Morris).expect("built-in job");
    let model_plan = plan(&job).expect("built-in plan");
    let Ok(Evaluator::Model(ev)) = Evaluator::new(&model_plan) else {
        panic!("the built-in job's target is the model")
    };
    let mut g = c.benchmark_group("model_builtin_morris");
    g.sample_size(10);
    g.bench_function("row_5_runs_of_30s", |b| {
        b.iter(|| ev.eval_row(&model_plan.rows[0]).expect("valid row"))
    });
    g.bench_function("check_200_rows", |b| {
        b.iter(|| ev.check_rows(&model_plan.rows).expect("valid rows"))
    });
    g.finish();
}

fn plan_of(job: &Job) -> usize {
    plan(job).map(|p| p.rows.len()).unwrap_or(0)
}

criterion_group!(benches, bench);
criterion_main!(benches);
