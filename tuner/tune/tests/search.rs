//! The search loop (design §11) on a cost with a known optimum: it reaches the optimum through
//! the reparameterisation, gives identical results on one and two threads, resumes after a
//! kill bit for bit (trace and evaluation records included), and applies the resume rules.

use std::path::{Path, PathBuf};

use quadform_model::Scenario;
use quadform_tune::error::Refusal;
use quadform_tune::job::Job;
use quadform_tune::objective::{Engine, Evaluation, Objective, SimObjective};
use quadform_tune::{search_base, tune_with, Outcome, RunOptions, SearchStatus, TuneError};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("tune")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn opts(dir: &Path) -> RunOptions {
    RunOptions {
        dir: dir.to_path_buf(),
        ..RunOptions::default()
    }
}

/// A quadratic bowl in the *physical* parameters, with its minimum (0) at known values that the
/// search can only reach through the reparameterisation (spans, the fraction of the
/// integral-gain bound, the symmetric center form).
struct Bowl;

const TARGET: [(&str, f64); 11] = [
    ("fuzzy.x.kp_min", 0.9),
    ("fuzzy.x.kp_max", 1.7),
    ("fuzzy.x.kd_min", 1.1),
    ("fuzzy.x.kd_max", 1.9),
    ("fuzzy.x.alpha_max", 0.1),
    ("fuzzy.x.alpha_min", 0.03),
    ("fuzzy.x.e_mf.centers[3]", 0.7),
    ("fuzzy.x.e_mf.centers[4]", 1.6),
    ("fuzzy.z.kp_min", 1.4),
    ("fuzzy.z.kp_max", 2.9),
    ("fuzzy.z.de_max", 6.5),
];

fn bowl_values(s: &Scenario) -> [f64; 11] {
    let (x, z) = (&s.fuzzy.x, &s.fuzzy.z);
    [
        x.kp_min,
        x.kp_max,
        x.kd_min,
        x.kd_max,
        x.alpha_max,
        x.alpha_min,
        x.e_mf.centers[3],
        x.e_mf.centers[4],
        z.kp_min,
        z.kp_max,
        z.de_max,
    ]
}

impl Objective for Bowl {
    fn evaluate(&self, s: &Scenario) -> Evaluation {
        let cost = bowl_values(s)
            .iter()
            .zip(TARGET)
            .map(|(v, (_, t))| (v - t) * (v - t))
            .sum();
        Evaluation {
            cost,
            ..Evaluation::default()
        }
    }
}

const BOWL_JOB: &str = r#"
max_evals = 5000
seed = 7
[solver]
particles = 24
pso_fraction = 0.3
nm_step = 0.2
nm_tolerance = 1e-15
starts = 2
[params.xy]
kp_min = [0.2, 2.0]
kp_span = [0.0, 2.0]
kd_min = [0.4, 3.0]
kd_span = [0.0, 2.0]
alpha_max_frac = [0.0, 0.95]
alpha_min_frac = [0.0, 1.0]
e_centers = "symmetric"
[params.z]
kp_min = [0.3, 4.0]
kp_span = [0.0, 3.0]
de_max = [0.5, 12.0]
"#;

#[test]
fn search_finds_the_known_optimum_through_the_reparameterisation() {
    let job = Job::from_toml_str(BOWL_JOB).unwrap();
    let dir = scratch("bowl");
    let o = RunOptions {
        checkpoint_interval: std::time::Duration::from_millis(500),
        ..opts(&dir)
    };
    let (space, out) = tune_with(&job, &Bowl, &o).unwrap();
    assert_eq!(space.dim(), 11);
    assert!(out.evaluations <= job.max_evals);
    let best = space.apply(&search_base(&job).unwrap(), &out.best_u);
    best.validate().unwrap();
    for (v, (name, t)) in bowl_values(&best).iter().zip(TARGET) {
        assert!((v - t).abs() < 1e-4, "{name}: found {v}, optimum {t}");
    }
    // The group writes both of its channels.
    assert_eq!(best.fuzzy.x, best.fuzzy.y);
    assert!(out.best_cost < 1e-8, "best cost {}", out.best_cost);
    // It started from the paper preset, which is far from the optimum.
    assert!(out.start_cost > 1.0);
}

const SIM_JOB: &str = r#"
max_evals = 14
seed = 3
[training]
scenarios = ["nominal", "noise"]
seeds = [11, 12]
duration = 2.0
[validation]
seeds = [21]
duration = 1.0
[solver]
particles = 4
pso_fraction = 0.6
nm_step = 0.2
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
de_max = [0.5, 12.0]
"#;

fn sim_run(threads: usize, dir: &Path) -> (Outcome, Vec<u8>) {
    let job = Job::from_toml_str(SIM_JOB).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let base = search_base(&job).unwrap();
        let obj = SimObjective::new(&job, &Engine::Native, &base, &job.training).unwrap();
        let (_, out) = tune_with(&job, &obj, &opts(dir)).unwrap();
        let trace = std::fs::read(&out.trace).unwrap();
        (out, trace)
    })
}

#[test]
fn same_seed_gives_identical_results_on_one_and_two_threads() {
    let (a, ta) = sim_run(1, &scratch("threads1"));
    let (b, tb) = sim_run(2, &scratch("threads2"));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(a.evaluations, 14);
    assert_eq!(bits(&a.costs), bits(&b.costs));
    assert_eq!(bits(&a.best_u), bits(&b.best_u));
    assert_eq!(a.best_cost.to_bits(), b.best_cost.to_bits());
    assert_eq!(ta, tb, "the JSONL traces differ");
    // The search moved: not every evaluation costs the same.
    assert!(a.costs.iter().any(|&c| c != a.costs[0]));
}

fn same_outcome(a: &Outcome, b: &Outcome) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(a.evaluations, b.evaluations);
    assert_eq!(a.swarm_evaluations, b.swarm_evaluations);
    assert_eq!(bits(&a.costs), bits(&b.costs));
    assert_eq!(bits(&a.best_u), bits(&b.best_u));
    assert_eq!(a.best_index, b.best_index);
    assert_eq!(a.status, b.status);
}

const RESUME_JOB: &str = r#"
max_evals = 400
seed = 11
[solver]
particles = 10
pso_fraction = 0.5
starts = 2
separation = 0.05
nm_tolerance = 1e-12
[params.xy]
kp_min = [0.2, 2.0]
kp_span = [0.0, 2.0]
alpha_max_frac = [0.0, 0.95]
e_centers = "symmetric"
[params.z]
kp_min = [0.3, 4.0]
kp_span = [0.0, 3.0]
"#;

#[test]
fn resume_after_a_kill_reproduces_the_uninterrupted_result() {
    let job = Job::from_toml_str(RESUME_JOB).unwrap();
    let whole_dir = scratch("resume_whole");
    let (_, whole) = tune_with(&job, &Bowl, &opts(&whole_dir)).unwrap();
    assert_eq!(whole.evaluations, 400);
    let files = |o: &Outcome| {
        (
            std::fs::read(&o.trace).unwrap(),
            std::fs::read(
                o.checkpoint.with_file_name(
                    o.checkpoint
                        .file_name()
                        .unwrap()
                        .to_string_lossy()
                        .replace("checkpoint-", "evaluations-"),
                ),
            )
            .unwrap(),
        )
    };

    // Killed inside the swarm (mid-iteration: trace lines past the checkpoint), then inside the
    // polish, then resumed to the end.
    let dir = scratch("resume_killed");
    for kill in [15, 230, 333] {
        let resume = kill != 15;
        let o = RunOptions {
            resume,
            kill_after: Some(kill),
            ..opts(&dir)
        };
        let r =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| tune_with(&job, &Bowl, &o)));
        assert!(r.is_err(), "the kill hook at {kill} did not fire");
    }
    // The kill tore the last line of the trace and the last record: both are cut back to what
    // the checkpoint recorded.
    let trace_name = whole
        .trace
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let append = |name: String, bytes: &[u8]| {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(dir.join(name))
            .unwrap();
        f.write_all(bytes).unwrap();
    };
    append(trace_name.clone(), b"{\"eval\":333,\"phase\":\"pol");
    append(
        trace_name
            .replace("trace-", "evaluations-")
            .replace(".jsonl", ".bin"),
        &[0x3f; 13],
    );
    let o = RunOptions {
        resume: true,
        ..opts(&dir)
    };
    let (_, resumed) = tune_with(&job, &Bowl, &o).unwrap();
    assert_eq!(resumed.resumed_at.map(|r| r >= 200), Some(true));
    same_outcome(&whole, &resumed);
    assert_eq!(
        files(&whole),
        files(&resumed),
        "trace or evaluation records differ"
    );

    // A finished job is not silently resumed or rerun; reopened, it is the recorded result.
    for resume in [false, true] {
        let o = RunOptions {
            resume,
            ..opts(&dir)
        };
        match tune_with(&job, &Bowl, &o) {
            Err(TuneError::Refused(Refusal::Finished { evaluations, .. })) => {
                assert_eq!(evaluations, 400)
            }
            other => panic!(
                "expected a refusal, got {:?}",
                other.map(|r| r.1.evaluations)
            ),
        }
    }
    let reopen = RunOptions {
        resume: true,
        reopen_finished: true,
        ..opts(&dir)
    };
    let (_, reopened) = tune_with(&job, &Bowl, &reopen).unwrap();
    same_outcome(&whole, &reopened);
    assert_eq!(reopened.resumed_at, Some(400));
    // --fresh starts over and gives the same result again.
    let o = RunOptions {
        fresh: true,
        ..opts(&dir)
    };
    let (_, again) = tune_with(&job, &Bowl, &o).unwrap();
    same_outcome(&whole, &again);
}

#[test]
fn an_unfinished_checkpoint_needs_resume_and_resume_without_one_starts() {
    let job = Job::from_toml_str(RESUME_JOB).unwrap();
    let dir = scratch("refusals");
    let killed = RunOptions {
        kill_after: Some(25),
        ..opts(&dir)
    };
    assert!(
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| tune_with(
            &job, &Bowl, &killed
        )))
        .is_err()
    );
    match tune_with(&job, &Bowl, &opts(&dir)) {
        Err(TuneError::Refused(r @ Refusal::Unfinished { evaluations, .. })) => {
            // A checkpoint after every swarm iteration of 10: the last before the kill at 30
            // holds 20.
            assert_eq!(evaluations, 20);
            assert!(
                !r.to_string().contains("--"),
                "a library names no flag: {r}"
            );
        }
        other => panic!(
            "expected a refusal, got {:?}",
            other.map(|r| r.1.evaluations)
        ),
    }
    // Resuming where no checkpoint was written yet starts the search from the beginning.
    let (_, whole) = tune_with(&job, &Bowl, &opts(&scratch("refusals_whole"))).unwrap();
    let o = RunOptions {
        resume: true,
        ..opts(&scratch("refusals_nothing"))
    };
    let (_, started) = tune_with(&job, &Bowl, &o).unwrap();
    assert_eq!(started.resumed_at, None);
    same_outcome(&whole, &started);
}

#[test]
fn a_time_limit_stops_after_one_iteration_and_resuming_finishes_the_job() {
    let job = Job::from_toml_str(RESUME_JOB).unwrap();
    let whole_dir = scratch("time_whole");
    let (_, whole) = tune_with(&job, &Bowl, &opts(&whole_dir)).unwrap();
    let dir = scratch("time_stopped");
    let o = RunOptions {
        time_limit: Some(std::time::Duration::ZERO),
        ..opts(&dir)
    };
    let (_, first) = tune_with(&job, &Bowl, &o).unwrap();
    assert_eq!(first.status, SearchStatus::Stopped);
    // The initial population: one iteration of 10 particles.
    assert_eq!(first.evaluations, 10);
    let o = RunOptions {
        resume: true,
        ..opts(&dir)
    };
    let (_, rest) = tune_with(&job, &Bowl, &o).unwrap();
    assert_eq!(rest.resumed_at, Some(10));
    same_outcome(&whole, &rest);
    assert_eq!(
        std::fs::read(&whole.trace).unwrap(),
        std::fs::read(&rest.trace).unwrap()
    );
}
