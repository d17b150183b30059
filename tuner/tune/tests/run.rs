//! A whole tuning run ([`quadform_tune::tune`]) and what it finds on disk: a directory another
//! process holds is refused before anything is written.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use quadform_tune::error::Refusal;
use quadform_tune::job::Job;
use quadform_tune::{tune, RunOptions, TuneError, TuneRequest, TuneSummary};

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
    }
}

fn run(dir: &Path, resume: bool) -> Result<TuneSummary, TuneError> {
    tune(&Job::from_toml_str(JOB).unwrap(), &request(dir, resume))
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
