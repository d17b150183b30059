//! Every scenario, tuning job and sensitivity job committed in the repository still loads:
//! presets, the jobs behind them, the documented studies and the golden jobs. A TOML file in
//! these folders that the list below does not place fails the test, so a new one is placed
//! (and then checked) rather than skipped.

use std::path::{Path, PathBuf};

use quadform_model::Scenario;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Scenario,
    Tune,
    Sensitivity,
}

/// What a committed TOML file is, from where it lies (path relative to the workspace root).
fn kind(rel: &str) -> Kind {
    if rel.starts_with("model/presets/jobs/")
        || rel.starts_with("docs/tune/")
        || rel == "tests/golden/tune-job.toml"
        || rel == "tuner/tune/src/default_job.toml"
    {
        Kind::Tune
    } else if rel.starts_with("docs/sensitivity/")
        || rel.starts_with("docs/study/")
        || rel == "tests/golden/sensitivity-job.toml"
    {
        Kind::Sensitivity
    } else if rel.starts_with("model/presets/") || rel == "tests/golden/data/tune/tuned.toml" {
        Kind::Scenario
    } else {
        panic!("{rel}: a committed TOML file this test does not place; add it to `kind`")
    }
}

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            toml_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "toml") {
            out.push(path);
        }
    }
}

#[test]
fn every_committed_scenario_and_job_file_loads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in ["model/presets", "docs", "tests/golden", "tuner/tune/src"] {
        toml_files(&root.join(dir), &mut files);
    }
    files.sort();
    let mut counts = [0usize; 3];
    for path in &files {
        let rel = path
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let text = std::fs::read_to_string(path).unwrap();
        let k = kind(&rel);
        match k {
            Kind::Scenario => {
                Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{rel}: {e}"));
            }
            Kind::Tune => {
                quadform_tune::Job::from_toml_str(&text).unwrap_or_else(|e| panic!("{rel}: {e}"));
            }
            Kind::Sensitivity => {
                let job =
                    quadform_sensitivity::Job::load(path).unwrap_or_else(|e| panic!("{rel}: {e}"));
                quadform_sensitivity::plan(&job).unwrap_or_else(|e| panic!("{rel}: {e}"));
            }
        }
        counts[k as usize] += 1;
    }
    // The files this was written against: 2 scenarios, 6 tuning jobs, 6 sensitivity jobs.
    assert!(
        counts[0] >= 2 && counts[1] >= 6 && counts[2] >= 6,
        "{counts:?} in {files:?}"
    );
}
