//! Reliability of a run's files and of its size: outputs replace their files whole (a reader
//! or a hard link of the old file never sees a half-written one), a shard file is evaluated by
//! one process at a time, designs too large for memory are refused before a row is made, and
//! range messages name the allowed range.

use std::fs::File;
use std::path::Path;

use quadform_sensitivity::{
    eval_shard, plan, write_job, write_reports, Job, SensitivityError, Shard, Silent,
};

use crate::fixtures::{builtin, job, plan_of, run_builtin, scratch, sobol_job};

/// Puts `old` into `path` and a hard link of it beside, named `<name>.witness`.
fn witnessed(path: &Path) -> std::path::PathBuf {
    std::fs::write(path, "old").expect("old file");
    let witness = path.with_extension("witness");
    let _ = std::fs::remove_file(&witness);
    std::fs::hard_link(path, &witness).expect("hard link");
    witness
}

#[test]
fn reports_job_and_plan_replace_their_files_whole() {
    // A file rewritten in place changes under every hard link of it (and a reader sees it
    // half-written); one written beside and renamed into place leaves the old inode alone.
    let dir = scratch("whole");
    let job = job(&sobol_job("ishigami", 16, 1));
    let plan = plan(&job).expect("plan");
    let analysis = run_builtin(&plan);
    let names = [
        "job.toml",
        "plan.json",
        "report.json",
        "report.md",
        "sobol.png",
    ];
    let witnesses: Vec<_> = names.iter().map(|n| witnessed(&dir.join(n))).collect();
    write_job(&dir, &job, &plan).expect("job files");
    write_reports(&dir, &plan, &analysis).expect("reports");
    let standalone = dir.join("standalone-plan.json");
    let standalone_witness = witnessed(&standalone);
    plan.save(&standalone).expect("plan");
    for (name, witness) in names
        .iter()
        .zip(&witnesses)
        .chain([(&"standalone", &standalone_witness)])
    {
        assert_eq!(
            std::fs::read(witness).expect("witness"),
            b"old",
            "{name} was rewritten in place"
        );
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("plan.json")).expect("plan"),
        plan.to_json() + "\n"
    );
    assert_eq!(
        std::fs::read_to_string(&standalone).expect("plan"),
        plan.to_json() + "\n"
    );
    // No temporary file is left behind.
    for entry in std::fs::read_dir(&dir).expect("dir") {
        let name = entry
            .expect("entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        assert!(!name.starts_with(".quadform-partial-"), "left {name}");
    }
}

#[test]
fn a_shard_file_being_evaluated_is_refused_to_a_second_process() {
    let dir = scratch("shard-lock");
    let plan = plan_of(&sobol_job("ishigami", 8, 1));
    let path = dir.join("shard-1.jsonl");
    eval_shard(
        &plan,
        Shard::new(1, 2).expect("shard"),
        &path,
        builtin(&plan),
        &Silent,
    )
    .expect("first run");
    let before = std::fs::read(&path).expect("shard file");
    // Another process evaluating this shard holds the file's lock.
    let held = File::options()
        .read(true)
        .write(true)
        .open(&path)
        .expect("open");
    held.lock().expect("lock");
    let err = eval_shard(
        &plan,
        Shard::new(1, 2).expect("shard"),
        &path,
        builtin(&plan),
        &Silent,
    )
    .expect_err("the shard file is in use");
    assert!(matches!(err, SensitivityError::Busy(_)), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("shard-1.jsonl") && msg.contains("another process"),
        "{msg}"
    );
    assert_eq!(
        std::fs::read(&path).expect("shard file"),
        before,
        "the file was touched"
    );
    // Shards in the same directory do not exclude each other.
    let other = dir.join("shard-2.jsonl");
    eval_shard(
        &plan,
        Shard::new(2, 2).expect("shard"),
        &other,
        builtin(&plan),
        &Silent,
    )
    .expect("a sibling shard runs");
    drop(held);
    let run = eval_shard(
        &plan,
        Shard::new(1, 2).expect("shard"),
        &path,
        builtin(&plan),
        &Silent,
    )
    .expect("free again");
    assert_eq!(run.evaluated, 0);
}

/// A model job of `d` factors, each driving its own MF shape or gain-bound key.
fn wide_model_job(head: &str, d: usize) -> String {
    let mut keys = Vec::new();
    for ch in ["x", "y", "z", "roll", "pitch", "yaw"] {
        for p in ["center_shift", "width_scale", "overlap_ratio"] {
            for input in ["e", "de"] {
                keys.push((p, ch, Some(input)));
            }
        }
        for p in [
            "kp_min",
            "kp_max",
            "kd_min",
            "kd_max",
            "alpha_min",
            "alpha_max",
            "e_max",
            "de_max",
        ] {
            keys.push((p, ch, None));
        }
    }
    assert!(d <= keys.len());
    let mut s = format!("{head}\n[target.model]\nscenarios = [\"nominal\"]\n");
    for (i, (p, ch, input)) in keys.iter().take(d).enumerate() {
        s.push_str(&format!(
            "[[target.model.factors]]\nfactor = \"f{i}\"\nparameter = \"{p}\"\nchannels = [\"{ch}\"]\n"
        ));
        if let Some(input) = input {
            s.push_str(&format!("inputs = [\"{input}\"]\n"));
        }
    }
    for i in 0..d {
        s.push_str(&format!(
            "[[factors]]\nname = \"f{i}\"\nlo = 0.9\nhi = 1.0\n"
        ));
    }
    s
}

#[test]
fn designs_too_large_for_memory_are_refused_naming_the_key_and_its_range() {
    // rows x (factors + outputs) numbers may not exceed 2^26 (512 MiB as f64).
    let cases = [
        // Morris of the 9 built-in factors, 2 outputs: 10^7 rows x 11 > 2^26; the largest r is
        // 2^26 / 11 / 10 = 610080.
        (
            "method = \"morris\"\ntrajectories = 1000000\noutputs = [\"rmse.mean\", \"rmse.nominal\"]",
            9,
            "trajectories = 1000000",
            "[2, 610080]",
        ),
        // Sobol of 60 factors: N (D + 2) rows x 62 numbers; N <= 2^26 / 62 / 62 = 17458.
        (
            "method = \"sobol\"\nsamples = 65536\noutputs = [\"rmse.mean\", \"rmse.nominal\"]",
            60,
            "samples = 65536",
            "[2, 17458]",
        ),
        // One-at-a-time of 60 factors: 60 levels rows x 62; levels <= 2^26 / 62 / 60 = 18040.
        (
            "method = \"oat\"\nlevels = 100000\noutputs = [\"rmse.mean\", \"rmse.nominal\"]",
            60,
            "levels = 100000",
            "[2, 18040]",
        ),
    ];
    for (head, d, value, range) in cases {
        let text = wide_model_job(head, d);
        let err = Job::from_toml(&text).expect_err("design too large");
        let msg = err.to_string();
        assert!(
            msg.contains(value) && msg.contains(range) && msg.contains("2^26"),
            "{head}: {msg}"
        );
    }
    // At the limit the job is accepted (no rows are made by resolving it).
    let ok = wide_model_job(
        "method = \"morris\"\ntrajectories = 610080\noutputs = [\"rmse.mean\", \"rmse.nominal\"]",
        9,
    );
    Job::from_toml(&ok).expect("at the limit");
    let over = ok.replace("610080", "610081");
    assert!(Job::from_toml(&over).is_err());
}

#[test]
fn range_messages_name_the_allowed_range() {
    let base = "method = \"sobol\"\n[target]\nfunction = \"ishigami\"\n";
    let factors = |lo: &str, hi: &str| {
        format!(
            "{base}[[factors]]\nname = \"a\"\nlo = 0.0\nhi = 1.0\n[[factors]]\nname = \"b\"\nlo = 0.0\nhi = 1.0\n\
             [[factors]]\nname = \"c\"\nlo = {lo}\nhi = {hi}\n"
        )
    };
    let err = Job::from_toml(&factors("nan", "1.0")).expect_err("NaN lo");
    assert!(
        err.to_string()
            .contains("factors[2].lo = NaN: must be a finite number below hi = 1"),
        "{err}"
    );
    let err = Job::from_toml(&factors("0.0", "inf")).expect_err("infinite hi");
    assert!(
        err.to_string()
            .contains("factors[2].hi = inf: must be a finite number above lo = 0"),
        "{err}"
    );
}
