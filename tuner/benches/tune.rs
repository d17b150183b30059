//! Speed of the tuner's evaluation: one candidate of the default job (every training run:
//! nominal once, noise and wind × 4 seeds, 25 s each) on 2 threads, and the parameter mapping.

use criterion::{criterion_group, criterion_main, Criterion};
use quadform_tuner::tune::job::Job;
use quadform_tuner::tune::objective::{Objective, SimObjective};
use quadform_tuner::tune::{search_base, Space};

fn bench(c: &mut Criterion) {
    let job = Job::default_job();
    let base = search_base(&job).unwrap();
    let space = Space::new(&job, &base).unwrap();
    let start = space.start();
    c.bench_function("space_apply", |b| b.iter(|| space.apply(&base, &start)));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let obj = pool.install(|| SimObjective::new(&job, &base, &job.training).unwrap());
    let cand = space.apply(&base, &start);
    let mut g = c.benchmark_group("default_job");
    g.sample_size(10);
    g.bench_function("evaluation_2_threads", |b| {
        b.iter(|| pool.install(|| obj.evaluate(&cand)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
