//! `quadform tune --evaluate-batch` (what an external evaluator's tasks run) and
//! `quadform tune --evaluator` failing: a chunk of a batch costs its points exactly as the
//! single-process search did; a batch of another job, a chunk outside its count and a runner
//! that fails (also in a Pareto-front job) are refused with what went wrong. (The Dask runner
//! itself: tests/python/test_dask_tune.py.)

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{json, Value};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli_tune_remote")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn quadform(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadform"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const JOB: &str = r#"
max_evals = 8
seed = 3
[training]
scenarios = ["nominal", "noise"]
seeds = [5]
duration = 1.0
[validation]
seeds = [7]
duration = 1.0
[solver]
particles = 4
pso_fraction = 0.5
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
"#;

/// The job file, a local run of it in `out`, and that run's trace lines.
fn local_run(dir: &Path) -> (PathBuf, PathBuf, Vec<Value>) {
    let job = dir.join("job.toml");
    std::fs::write(&job, JOB).unwrap();
    let out = dir.join("local");
    let r = quadform(&[
        "tune",
        "--job",
        job.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let report: Value = serde_json::from_slice(&r.stdout).unwrap();
    let hash = report["job_hash"].as_str().unwrap();
    let trace = std::fs::read_to_string(out.join(format!("trace-{hash}.jsonl"))).unwrap();
    let lines = trace
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (job, out, lines)
}

/// A batch file of the trace's evaluations `range`, for the job of `job_toml` with `hash`.
fn batch(path: &Path, job_toml: &str, hash: &str, trace: &[Value], range: std::ops::Range<usize>) {
    let b = json!({
        "format": "quadform-tune-batch/1",
        "job_hash": hash,
        "job": job_toml,
        "first": range.start,
        "points": trace[range].iter().map(|l| l["u"].clone()).collect::<Vec<_>>(),
    });
    std::fs::write(path, b.to_string()).unwrap();
}

/// Oracle: the single-process run's trace. A chunk's result lines carry, for each of its
/// points, the trace's cost (bit for bit) and its detail fields (every field but eval, phase,
/// cost and u).
#[test]
fn a_chunk_costs_its_points_as_the_local_search_did() {
    let dir = scratch("chunk");
    let (job, _, trace) = local_run(&dir);
    assert_eq!(trace.len(), 8);
    let printed = quadform(&["tune", "--job", job.to_str().unwrap(), "--print-job"]);
    assert!(printed.status.success(), "{}", stderr(&printed));
    let toml = String::from_utf8(printed.stdout).unwrap();
    let hash = dir.join("local").read_dir().unwrap().find_map(|e| {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        n.strip_prefix("trace-")
            .and_then(|n| n.strip_suffix(".jsonl"))
            .map(String::from)
    });
    let hash = hash.unwrap();
    let b = dir.join("batch.json");
    batch(&b, &toml, &hash, &trace, 3..8);
    let result = dir.join("chunk.jsonl");
    let r = quadform(&[
        "tune",
        "--evaluate-batch",
        b.to_str().unwrap(),
        "--chunk",
        "2/2",
        "--result",
        result.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let lines: Vec<Value> = std::fs::read_to_string(&result)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // Chunk 2 of 2 of five points: the last three, evaluations 5, 6, 7.
    let evals: Vec<u64> = lines.iter().map(|l| l["eval"].as_u64().unwrap()).collect();
    assert_eq!(evals, [5, 6, 7]);
    for l in &lines {
        let t = &trace[l["eval"].as_u64().unwrap() as usize];
        assert_eq!(l["job_hash"], hash.as_str());
        assert_eq!(l["u"], t["u"]);
        let (got, want) = (l["cost"].as_f64().unwrap(), t["cost"].as_f64().unwrap());
        assert_eq!(got.to_bits(), want.to_bits(), "evaluation {}", l["eval"]);
        let mut detail = t.as_object().unwrap().clone();
        for k in ["eval", "phase", "cost", "u"] {
            detail.remove(k);
        }
        assert_eq!(
            l["detail"],
            Value::Object(detail),
            "evaluation {}",
            l["eval"]
        );
    }

    // A batch whose job reads as another job is refused, naming both.
    batch(&b, &toml, "0123456789abcdef", &trace, 3..8);
    let r = quadform(&[
        "tune",
        "--evaluate-batch",
        b.to_str().unwrap(),
        "--result",
        result.to_str().unwrap(),
    ]);
    assert!(!r.status.success());
    let e = stderr(&r);
    assert!(e.contains(&hash) && e.contains("0123456789abcdef"), "{e}");
}

#[test]
fn bad_chunks_and_missing_results_are_refused_up_front() {
    let dir = scratch("flags");
    let b = dir.join("batch.json");
    std::fs::write(&b, "{}").unwrap();
    let r = quadform(&[
        "tune",
        "--evaluate-batch",
        b.to_str().unwrap(),
        "--chunk",
        "3/2",
        "--result",
        "r.jsonl",
    ]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(
        stderr(&r).contains("--chunk 3/2: k/K with 1 <= k <= K"),
        "{}",
        stderr(&r)
    );
    let r = quadform(&["tune", "--evaluate-batch", b.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("--result"), "{}", stderr(&r));
}

/// A runner that answers with an error, or ends without answering, ends the run with a
/// message naming the runner, the batch and what it said; resuming without a runner then
/// gives the uninterrupted single-process run's trace (oracle: that run).
#[test]
fn a_failing_runner_is_reported_and_the_job_resumes_here() {
    let dir = scratch("failing");
    let (job, local, _) = local_run(&dir);
    let (job, out) = (job.to_str().unwrap(), dir.join("out"));
    let outs = out.to_str().unwrap();
    let said = quadform(&[
        "tune",
        "--job",
        job,
        "--out",
        outs,
        "--evaluator",
        r#"read line; echo '{"error": "no workers"}'; read line"#,
    ]);
    assert!(!said.status.success());
    let e = stderr(&said);
    assert!(
        e.contains("evaluator `read line") && e.contains("no workers"),
        "{e}"
    );
    assert!(e.contains("(evaluations 0..4)"), "{e}");
    let gone = quadform(&["tune", "--job", job, "--out", outs, "--evaluator", "exit 3"]);
    assert!(!gone.status.success());
    let e = stderr(&gone);
    assert!(
        e.contains("the runner ended without an answer (exit status: 3)"),
        "{e}"
    );
    let r = quadform(&["tune", "--job", job, "--out", outs, "--resume", "--json"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let trace = |d: &Path| {
        let t = d.read_dir().unwrap().find_map(|e| {
            let p = e.unwrap().path();
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("trace-"))
                .then_some(p)
        });
        std::fs::read(t.unwrap()).unwrap()
    };
    assert_eq!(trace(&out), trace(&local));
}

/// A Pareto-front job whose runner fails mid-search: the run ends with the runner's own words
/// and the batch (one NSGA-II generation), keeps the checkpoint of the generations before it,
/// and resuming in this process gives the uninterrupted single-process run's pareto.json
/// (oracle: that run).
#[test]
fn a_failing_runner_of_a_front_job_is_reported_and_the_job_resumes_here() {
    let dir = scratch("failing-front");
    let job = dir.join("job.toml");
    std::fs::write(
        &job,
        JOB.replace(
            "max_evals = 8\n",
            "max_evals = 12\nobjectives = [\"cost\", \"effort.energy\"]\n",
        ),
    )
    .unwrap();
    let job = job.to_str().unwrap();
    let local = dir.join("local");
    let r = quadform(&["tune", "--job", job, "--out", local.to_str().unwrap()]);
    assert!(r.status.success(), "{}", stderr(&r));
    let out = dir.join("out");
    let outs = out.to_str().unwrap();
    // The initial population is evaluated here by the real quadform; the first generation
    // after it is refused.
    let exe = env!("CARGO_BIN_EXE_quadform");
    let runner = format!(
        "read line; b=$(echo \"$line\" | sed 's/.*\"batch\":\"\\([^\"]*\\)\".*/\\1/'); \
         {exe} tune --evaluate-batch \"$b\" --result \"$b.jsonl\" >&2 && \
         echo \"{{\\\"results\\\": [\\\"$b.jsonl\\\"]}}\"; \
         read line; echo '{{\"error\": \"no workers\"}}'; read line"
    );
    let said = quadform(&["tune", "--job", job, "--out", outs, "--evaluator", &runner]);
    assert!(!said.status.success());
    let e = stderr(&said);
    assert!(
        e.contains("no workers") && e.contains("(evaluations 4..8)"),
        "{e}"
    );
    // Its checkpoint holds the initial population: continuing needs --resume.
    let again = quadform(&["tune", "--job", job, "--out", outs]);
    assert!(!again.status.success());
    assert!(stderr(&again).contains("--resume"), "{}", stderr(&again));
    let r = quadform(&["tune", "--job", job, "--out", outs, "--resume", "--json"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let report: Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(report["resumed_at"], 4);
    assert_eq!(
        std::fs::read(out.join("pareto.json")).unwrap(),
        std::fs::read(local.join("pareto.json")).unwrap()
    );
}
