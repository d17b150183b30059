//! Speed of the Sobol analysis (estimators + 1000 bootstrap resamples) at N = 2^14 on Ishigami,
//! and of the Saltelli design.

use criterion::{criterion_group, criterion_main, Criterion};
use quadform_tuner::sensitivity::{analyze, builtin_evaluator, evaluate, plan, Job};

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
    let plan = plan(&job).expect("bench plan");
    let f = builtin_evaluator(&plan).expect("built-in target");
    let outputs = evaluate(&plan, f).expect("evaluation");
    let mut g = c.benchmark_group("sobol_ishigami_n16384");
    g.sample_size(10);
    g.bench_function("design", |b| b.iter(|| plan_of(&job)));
    g.bench_function("analysis_1000_resamples", |b| {
        b.iter(|| analyze(&plan, &outputs).expect("analysis"))
    });
    g.finish();
}

fn plan_of(job: &Job) -> usize {
    plan(job).map(|p| p.rows.len()).unwrap_or(0)
}

criterion_group!(benches, bench);
criterion_main!(benches);
