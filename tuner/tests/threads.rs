//! Results do not depend on the thread count (design §2.6, §11, §12): the paper study, a small
//! tuning run, a small Pareto-front run and a small sensitivity analysis, each run in rayon
//! pools of 1, 2, 3 and 8 threads (more threads than this machine may have cores, and an odd
//! count that splits work unevenly).
//!
//! Oracle: the one-thread run. Every output file the runs write (reports, traces, plots) must
//! be byte-identical across the pools, apart from the few report fields that record how the
//! run was executed (thread count, wall time, paths), which are removed before comparing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use quadform_model::Preset;
use quadform_sensitivity::{analyze, plan, Evaluator, Job as SensitivityJob, Silent};
use quadform_tune::{tune, Job as TuneJob, RunOptions, TuneRequest};
use quadform_tuner::study::{self, Levels, StudyOptions};
use serde_json::Value;

const THREADS: [usize; 4] = [1, 2, 3, 8];

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("threads")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    assert_eq!(pool.current_num_threads(), threads);
    pool.install(f)
}

/// Every file under `dir` (relative path → bytes), except the output-directory lock.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                if !rel.contains("lock") {
                    out.insert(rel, std::fs::read(&path).unwrap());
                }
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Asserts that every run wrote the same files as the one-thread run.
fn same_files(what: &str, runs: &[(usize, BTreeMap<String, Vec<u8>>)]) {
    let (_, reference) = &runs[0];
    for (threads, got) in &runs[1..] {
        assert_eq!(
            reference.keys().collect::<Vec<_>>(),
            got.keys().collect::<Vec<_>>(),
            "{what}: file names differ on {threads} threads"
        );
        for (name, bytes) in reference {
            assert!(
                got[name] == *bytes,
                "{what}: {name} differs between 1 and {threads} threads"
            );
        }
    }
}

#[test]
fn paper_study_is_identical_on_1_2_3_and_8_threads() {
    // {nominal, noise, wind} × {PID, fuzzy}, seeds 1 and 2: 10 runs of 5 s.
    let runs: Vec<(usize, BTreeMap<String, Vec<u8>>)> = THREADS
        .iter()
        .map(|&threads| {
            let out = scratch(&format!("study{threads}"));
            let opts = StudyOptions {
                preset: Preset::DEFAULT,
                seeds: 2,
                seed: 1,
                levels: Levels::Realistic,
                duration: 5.0,
                out: out.clone(),
                quiet: true,
            };
            let report = in_pool(threads, || study::run(&opts)).expect("study");
            let mut f = files(&out);
            // The returned report is the written one.
            let written: Value = serde_json::from_slice(&f["report.json"]).unwrap();
            assert_eq!(written, report.json);
            f.insert("(returned markdown)".into(), report.markdown.into_bytes());
            (threads, f)
        })
        .collect();
    let f = &runs[0].1;
    assert!(f.contains_key("report.json") && f.contains_key("report.md"));
    let traces = f.keys().filter(|k| k.ends_with(".csv")).count();
    assert_eq!(traces, 10, "one trace per run: {:?}", f.keys());
    assert!(f.keys().any(|k| k.ends_with(".png")));
    same_files("paper study", &runs);
}

const TUNE_JOB: &str = r#"
max_evals = 10
seed = 5
[training]
scenarios = ["nominal", "wind"]
seeds = [11]
duration = 1.5
[validation]
scenarios = ["nominal", "noise"]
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

/// report.json without what records the execution rather than the result.
fn tune_report_result(text: &str) -> Value {
    let mut v: Value = serde_json::from_str(text).unwrap();
    let o = v.as_object_mut().unwrap();
    for key in [
        "threads",
        "search_time_s",
        "evaluations_per_second",
        "wall_time_s",
        "command",
        "files",
    ] {
        assert!(o.remove(key).is_some(), "report.json has no {key}");
    }
    v
}

/// report.md without the search speed, thread count and times (one sentence) and with the
/// output directory written as `<out>`.
fn tune_markdown_result(text: &str, dir: &Path) -> String {
    let dir = dir.to_string_lossy();
    let mut timing = 0;
    let lines: Vec<String> = text
        .lines()
        .map(|line| match line.find(" Search ") {
            Some(i) if line.contains("evaluations/s on") => {
                timing += 1;
                line[..i].to_string()
            }
            _ => line.replace(dir.as_ref(), "<out>"),
        })
        .collect();
    assert_eq!(timing, 1, "report.md states the search time once:\n{text}");
    lines.join("\n")
}

/// Runs the tuning job `text` in every pool and requires the same results and files; the
/// runs must make `evaluations` evaluations and write `written` among their files.
fn tuning_is_identical_on_every_pool(what: &str, text: &str, evaluations: u64, written: &str) {
    let job = TuneJob::from_toml_str(text).unwrap();
    let runs: Vec<(usize, Value, BTreeMap<String, Vec<u8>>)> = THREADS
        .iter()
        .map(|&threads| {
            let dir = scratch(&format!("{what}{threads}"));
            let request = TuneRequest {
                options: RunOptions {
                    dir: dir.clone(),
                    ..RunOptions::default()
                },
                write_fmu: None,
                command: "threads test".into(),
                threads,
                began: Instant::now(),
                notify: |_| {},
                pick: quadform_tune::front::Pick::Knee,
            };
            let summary = in_pool(threads, || tune(&job, &request)).expect("tune");
            assert_eq!(summary.evaluations, evaluations);
            let result = tune_report_result(&summary.report_json);
            let mut f = files(&dir);
            // Compared on its own, without the execution fields.
            f.remove("report.json");
            let md = String::from_utf8(f.remove("report.md").unwrap()).unwrap();
            f.insert(
                "report.md".into(),
                tune_markdown_result(&md, &dir).into_bytes(),
            );
            (threads, result, f)
        })
        .collect();
    let (_, reference, _) = &runs[0];
    for (threads, result, _) in &runs[1..] {
        assert_eq!(
            result, reference,
            "{what}: report differs between 1 and {threads} threads"
        );
    }
    let files: Vec<_> = runs.into_iter().map(|(t, _, f)| (t, f)).collect();
    assert!(
        files[0].1.keys().any(|k| k == written),
        "{:?}",
        files[0].1.keys()
    );
    same_files(what, &files);
}

#[test]
fn tuning_is_identical_on_1_2_3_and_8_threads() {
    // trace, checkpoint, evaluations, tuned.toml, convergence.png.
    tuning_is_identical_on_every_pool("tune", TUNE_JOB, 10, "tuned.toml");
}

/// A constrained two-objective job: each NSGA-II generation is one batch of the rayon pool.
/// Oracle, as above: the one-thread run (pareto.json, pareto.png, the front checkpoint too).
#[test]
fn front_tuning_is_identical_on_1_2_3_and_8_threads() {
    let text = format!(
        "{}[[constraints]]\nfigure = \"effort.energy\"\nmax = 5.2e6\n",
        TUNE_JOB.replace(
            "max_evals = 10\n",
            "max_evals = 15\nobjectives = [\"cost\", \"effort.energy\"]\n"
        )
    );
    tuning_is_identical_on_every_pool("front", &text, 12, "pareto.json");
}

const SENSITIVITY_JOB: &str = r#"
method = "morris"
trajectories = 3
levels = 4
seed = 9
[[factors]]
name = "shift_xy"
lo = -1.0
hi = 1.0
[[factors]]
name = "width_z"
lo = 0.5
hi = 1.5
[target.model]
scenarios = ["nominal", "wind"]
seeds = [3]
duration = 2.0
[[target.model.factors]]
factor = "shift_xy"
parameter = "center_shift"
channels = ["x", "y"]
[[target.model.factors]]
factor = "width_z"
parameter = "width_scale"
channels = ["z"]
"#;

#[test]
fn sensitivity_is_identical_on_1_2_3_and_8_threads() {
    // Morris, 3 trajectories of 3 rows, two runs per row.
    let job = SensitivityJob::from_toml(SENSITIVITY_JOB).unwrap();
    let runs: Vec<(usize, BTreeMap<String, Vec<u8>>)> = THREADS
        .iter()
        .map(|&threads| {
            in_pool(threads, || {
                let p = plan(&job).expect("plan");
                assert_eq!(p.rows.len(), 9);
                let evaluator = Evaluator::new(&p).expect("evaluator");
                let outputs = evaluator.evaluate(&p, &Silent).expect("evaluate");
                let analysis = analyze(&p, &outputs).expect("analyze");
                let bits: Vec<u8> = outputs
                    .iter()
                    .flatten()
                    .flat_map(|v| v.to_bits().to_le_bytes())
                    .collect();
                let mut f = BTreeMap::new();
                f.insert("plan".into(), p.to_json().into_bytes());
                f.insert("outputs (bits)".into(), bits);
                f.insert("analysis".into(), analysis.to_json_string().into_bytes());
                (threads, f)
            })
        })
        .collect();
    same_files("sensitivity", &runs);
}
