//! A whole tuning run ([`quadform_tune::tune`]) and what it finds on disk: a job whose search
//! finished but whose report was not written is reported from its recorded result on resume
//! (refused without it), a resume with no checkpoint starts the job and says so, and a
//! directory another process holds is refused before anything is written.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use quadform_tune::error::Refusal;
use quadform_tune::job::Job;
use quadform_tune::{tune, Notice, RunOptions, SearchStatus, TuneError, TuneRequest, TuneSummary};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("tune_run")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const JOB: &str = r#"
max_evals = 6
[training]
scenarios = ["nominal"]
seeds = [5]
duration = 1.0
[validation]
seeds = [7]
duration = 1.0
[solver]
particles = 3
[params.z]
kp_min = [0.3, 4.0]
"#;

static NOTICES: AtomicUsize = AtomicUsize::new(0);

fn count(n: &Notice) {
    assert!(matches!(n, Notice::NothingToResume { .. }), "{n:?}");
    assert!(
        !n.to_string().contains("--"),
        "a library names no flag: {n}"
    );
    NOTICES.fetch_add(1, Ordering::SeqCst);
}

fn request(dir: &Path, resume: bool) -> TuneRequest {
    TuneRequest {
        options: RunOptions {
            dir: dir.to_path_buf(),
            resume,
            checkpoint_interval: Duration::ZERO,
            ..RunOptions::default()
        },
        write_fmu: None,
        command: "test".into(),
        threads: 1,
        began: Instant::now(),
        notify: count,
    }
}

fn run(dir: &Path, resume: bool) -> Result<TuneSummary, TuneError> {
    tune(&Job::from_toml_str(JOB).unwrap(), &request(dir, resume))
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap()
}

#[test]
fn a_finished_search_without_its_report_is_reported_on_resume() {
    let dir = scratch("unreported");
    // Resuming with nothing to resume starts the job, and says so once.
    let before = NOTICES.load(Ordering::SeqCst);
    let whole = run(&dir, true).unwrap();
    assert_eq!(NOTICES.load(Ordering::SeqCst), before + 1);
    assert_eq!(whole.status, SearchStatus::Finished);
    let first = report(&dir);
    let trace = dir.join(format!("trace-{}.jsonl", whole.job_hash));
    let trace_bytes = std::fs::read(&trace).unwrap();
    // As a run stopped between its search and its report leaves it.
    for f in ["report.json", "report.md", "tuned.toml", "convergence.png"] {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    match run(&dir, false) {
        Err(TuneError::Refused(r @ Refusal::Unreported { .. })) => {
            assert!(
                !r.to_string().contains("--"),
                "a library names no flag: {r}"
            )
        }
        other => panic!("expected a refusal, got {:?}", other.map(|s| s.evaluations)),
    }
    let again = run(&dir, true).unwrap();
    assert_eq!(again.evaluations, whole.evaluations);
    assert_eq!(again.training, whole.training);
    assert_eq!(again.validation, whole.validation);
    assert_eq!(
        std::fs::read(&trace).unwrap(),
        trace_bytes,
        "no new evaluation"
    );
    let second = report(&dir);
    assert_eq!(second["resumed_at"], whole.evaluations);
    for key in ["best", "training", "validation", "history", "job_hash"] {
        assert_eq!(second[key], first[key], "{key}");
    }
    for f in ["report.md", "tuned.toml", "convergence.png"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    // Reported now: a finished job, refused with or without resume.
    for resume in [false, true] {
        assert!(matches!(
            run(&dir, resume),
            Err(TuneError::Refused(Refusal::Finished { .. }))
        ));
    }
}

#[test]
fn a_directory_another_process_holds_is_refused_untouched() {
    let dir = scratch("held");
    let held = quadform_output::DirLock::acquire(&dir).unwrap();
    match run(&dir, false) {
        Err(TuneError::Refused(Refusal::InUse { dir: d })) => assert_eq!(d, dir),
        other => panic!("expected a refusal, got {:?}", other.map(|s| s.evaluations)),
    }
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, [quadform_output::LOCK_FILE]);
    drop(held);
    assert!(run(&dir, false).is_ok());
}

/// A constrained job stopped mid-search (the test hook panics as a kill would stop the process,
/// after the trace line, before the checkpoint) and resumed ends on the uninterrupted run's
/// result: the merit is a pure function of the point, so the checkpoint restores it exactly.
#[test]
fn a_constrained_job_resumed_after_a_kill_equals_the_uninterrupted_run() {
    let job = Job::from_toml_str(&format!(
        "{}\n[[constraints]]\nfigure = \"aggregate.step.z.overshoot_pct\"\nmax = 5.0\n\
         [[constraints]]\nfigure = \"formation.min_distance\"\nmin = 0.3\n",
        JOB.replace("max_evals = 6", "max_evals = 9")
    ))
    .unwrap();
    let whole_dir = scratch("constrained-whole");
    let whole = tune(&job, &request(&whole_dir, false)).unwrap();
    let dir = scratch("constrained-killed");
    let mut killed = request(&dir, false);
    killed.options.kill_after = Some(5);
    let stopped = std::panic::catch_unwind(|| tune(&job, &killed));
    assert!(stopped.is_err(), "the hook stops the run");
    let resumed = tune(&job, &request(&dir, true)).unwrap();
    assert_eq!(resumed.evaluations, whole.evaluations);
    assert_eq!(resumed.feasible, whole.feasible);
    assert_eq!(resumed.training, whole.training);
    assert_eq!(resumed.validation, whole.validation);
    let (a, b) = (report(&whole_dir), report(&dir));
    for key in ["best", "constraints", "history"] {
        assert_eq!(a[key], b[key], "{key}");
    }
    let trace =
        |d: &Path| std::fs::read(d.join(format!("trace-{}.jsonl", whole.job_hash))).unwrap();
    assert_eq!(trace(&dir), trace(&whole_dir));
}
