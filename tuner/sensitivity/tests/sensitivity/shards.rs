//! Sharded evaluation: shards merge to the unsharded outputs bit for bit, foreign and missing
//! shards are refused naming the rows, a shard resumes (also after a truncated line) and
//! reports its progress, non-finite outputs are refused.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use quadform_model::Named;
use quadform_sensitivity::{
    analyze, analyze_files, eval_shard, evaluate, merge_shards, read_shard, Progress,
    SensitivityError, Shard, Silent,
};

use crate::fixtures::{
    analysis_bits, bits2, builtin, distributions_job, morris_job, plan_of, scratch, sobol_job,
};

#[test]
fn shard_and_merge_equal_the_unsharded_run_exactly() {
    let dir = scratch("merge");
    for toml in [
        sobol_job("ishigami", 256, 9),
        morris_job("sobol_g", 20, 4, 9),
        distributions_job(128, 9),
    ] {
        let plan = plan_of(&toml);
        let f = builtin(&plan);
        let whole = evaluate(&plan, &f).expect("evaluate");
        let reference = analyze(&plan, &whole).expect("analyze");
        let n = 3;
        let paths: Vec<PathBuf> = (1..=n)
            .map(|k| {
                dir.join(format!(
                    "{}-{}-{k}.jsonl",
                    plan.method().name(),
                    &plan.job_hash[..8]
                ))
            })
            .collect();
        for (k, path) in (1..=n).zip(&paths) {
            let run = eval_shard(&plan, Shard::new(k, n).expect("shard"), path, &f, &Silent)
                .expect("shard run");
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
    eval_shard(&plan_a, Shard::whole(), &path, builtin(&plan_a), &Silent).expect("run");
    let err = merge_shards(&plan_b, &[&path]).expect_err("foreign shard");
    assert!(err.to_string().contains(&plan_a.job_hash), "{err}");
    // Resuming into a file of another shard is refused too.
    let err = eval_shard(
        &plan_a,
        Shard::new(1, 2).expect("shard"),
        &path,
        |_: &[f64]| vec![0.0],
        &Silent,
    )
    .expect_err("wrong shard");
    assert!(err.to_string().contains("not shard 1/2"), "{err}");
}

/// A [`Progress`] that records what it is told.
#[derive(Default)]
struct Recorder {
    starts: Mutex<Vec<(usize, usize)>>,
    rows: AtomicUsize,
    finished: AtomicUsize,
}

impl Progress for Recorder {
    fn start(&self, rows: usize, done: usize) {
        self.starts.lock().expect("lock").push((rows, done));
    }

    fn row_done(&self) {
        self.rows.fetch_add(1, Ordering::SeqCst);
    }

    fn finish(&self) {
        self.finished.fetch_add(1, Ordering::SeqCst);
    }
}

impl Recorder {
    /// (start calls, rows done, finish calls).
    fn seen(&self) -> (Vec<(usize, usize)>, usize, usize) {
        (
            self.starts.lock().expect("lock").clone(),
            self.rows.load(Ordering::SeqCst),
            self.finished.load(Ordering::SeqCst),
        )
    }
}

#[test]
fn resume_skips_completed_rows_and_tolerates_a_truncated_line() {
    let dir = scratch("resume");
    let plan = plan_of(&sobol_job("ishigami", 64, 4));
    let f = builtin(&plan);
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
    let err = eval_shard(&plan, shard, &path, failing, &Silent).expect_err("interrupted run");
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
    let progress = Recorder::default();
    let run = eval_shard(&plan, shard, &path, counted, &progress).expect("resume");
    assert_eq!(run.skipped, complete);
    assert_eq!(run.evaluated, in_shard - complete);
    assert_eq!(
        calls.load(Ordering::SeqCst),
        in_shard - complete,
        "only the missing rows are evaluated"
    );
    // The observer heard of the shard's rows, those already done, each new row, and the end.
    assert_eq!(
        progress.seen(),
        (vec![(in_shard, complete)], in_shard - complete, 1)
    );

    // A second resume evaluates nothing.
    calls.store(0, Ordering::SeqCst);
    let run = eval_shard(&plan, shard, &path, counted, &Silent).expect("resume again");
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
    let run = eval_shard(&plan, shard, &path, counted, &Silent).expect("resume without newline");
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
            eval_shard(&plan, Shard::new(k, 3).expect("shard"), &p, &f, &Silent).expect("run");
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
    eval_shard(
        &plan,
        Shard::whole(),
        &path,
        |x: &[f64]| {
            vec![if x == bad_row.as_slice() {
                f64::NAN
            } else {
                1.0
            }]
        },
        &Silent,
    )
    .expect("run");
    let err = analyze_files(&plan, &[&path]).expect_err("NaN output");
    assert!(
        matches!(err, SensitivityError::NonFinite { row: 13, .. }),
        "{err}"
    );
}
