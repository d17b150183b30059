//! Determinism: the same seed gives bit-identical designs, analyses and shard files on one and
//! two threads.

use quadform_sensitivity::{eval_shard, merge_shards, Shard, Silent};

use crate::fixtures::{
    analysis_bits, bits2, builtin, distributions_job, morris_job, plan_of, run_builtin, scratch,
    sobol_job,
};

/// (analysis, design rows, merged shard outputs) as bit patterns.
type RunBits = (String, Vec<Vec<u64>>, Vec<Vec<u64>>);

#[test]
fn same_seed_gives_identical_results_on_one_and_two_threads() {
    let dir = scratch("threads");
    for toml in [
        sobol_job("ishigami", 512, 31),
        morris_job("sobol_g", 30, 6, 31),
        distributions_job(256, 31),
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
                    eval_shard(&plan, Shard::whole(), &path, builtin(&plan), &Silent)
                        .expect("shard");
                    let merged = merge_shards(&plan, &[&path]).expect("merge");
                    (analysis_bits(&a), bits2(&plan.rows), bits2(&merged))
                })
            })
            .collect();
        assert_eq!(results[0], results[1], "1 and 2 threads differ for {toml}");
    }
}
