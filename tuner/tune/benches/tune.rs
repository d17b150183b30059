//! Speed of the tuner's evaluation: one candidate of the default job (every training run:
//! nominal once, noise and wind × 4 seeds, 25 s each) on 2 threads, natively and through
//! QuadFormation.fmu (the `fmu:` backend; `$QUADFORM_FMU_DIR`, default `target/fmu`, skipped
//! when the FMU has not been built), and the parameter mapping.

use criterion::{criterion_group, criterion_main, Criterion};
use quadform_tune::job::{Backend, Job};
use quadform_tune::objective::{Engine, Objective, SimObjective};
use quadform_tune::search_base;

fn bench(c: &mut Criterion) {
    let job = Job::default_job();
    let base = search_base(&job).unwrap();
    let space = job.space(&base).unwrap();
    let start = space.start();
    c.bench_function("space_apply", |b| b.iter(|| space.apply(&base, &start)));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let cand = space.apply(&base, &start);
    let fmu_dir = std::env::var_os("QUADFORM_FMU_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu")
        });
    let fmu = fmu_dir.join("QuadFormation.fmu");
    let mut engines = vec![("evaluation_2_threads", Engine::Native)];
    if fmu.is_file() {
        engines.push((
            "evaluation_2_threads_fmu",
            Engine::open(&Backend::Fmu(fmu)).unwrap(),
        ));
    }
    let mut g = c.benchmark_group("default_job");
    g.sample_size(10);
    for (name, engine) in &engines {
        let obj = pool.install(|| SimObjective::new(&job, engine, &base, &job.training).unwrap());
        g.bench_function(*name, |b| b.iter(|| pool.install(|| obj.evaluate(&cand))));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
