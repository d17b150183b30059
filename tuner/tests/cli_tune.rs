//! `quadform tune` on the command line: reports, refusals and their exit codes, a time-limited
//! run resumed to the uninterrupted result, tuned presets and tuned FMUs written from the result,
//! problems with the FMU library found before the search; and what a kill, a second process or
//! a directory in the way does: a run killed between its search and its report finished by
//! --resume, --resume before the first checkpoint starting the job, the output directory's
//! lock, reports replaced whole, killed runs' leftovers removed, bad flags refused up front.

use std::path::{Path, PathBuf};
use std::process::Command;

use quadform_model::Scenario;
use quadform_output::{LOCK_FILE, TEMP_PREFIX};

/// The entries of `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli_tune")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn quadform(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_quadform"))
        .args(args)
        .output()
        .unwrap()
}

const CLI_JOB: &str = r#"
max_evals = 10
[training]
scenarios = ["nominal", "noise"]
seeds = [5, 6]
duration = 1.5
[validation]
seeds = [7, 8]
duration = 1.5
[solver]
particles = 4
pso_fraction = 0.8
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
"#;

#[test]
fn tune_command_reports_json_and_refuses_to_rerun_a_finished_job() {
    let dir = scratch("cli");
    let job = dir.join("job.toml");
    std::fs::write(&job, CLI_JOB).unwrap();
    let out = dir.join("out");
    let (jobs, outs) = (job.to_str().unwrap(), out.to_str().unwrap());
    let r = quadform(&[
        "tune",
        "--job",
        jobs,
        "--out",
        outs,
        "--json",
        "--threads",
        "2",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["evaluations"], 8);
    assert!(v["best"]["cost"].as_f64().unwrap() <= v["baseline"]["cost"].as_f64().unwrap());
    assert!(v["best"]["params"]["fuzzy.z.kp_min"].is_number());
    for side in ["before", "after"] {
        for scen in ["nominal", "noise"] {
            for axis in ["x", "y", "z"] {
                assert!(
                    v["validation"][side][scen][axis].is_number(),
                    "{side} {scen} {axis}"
                );
            }
        }
    }
    let hash = v["job_hash"].as_str().unwrap();
    assert_eq!(hash.len(), 16);
    for f in ["report.json", "report.md", "convergence.png", "tuned.toml"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // tuned.toml is a patch over paper that loads and holds the best values.
    let tuned = std::fs::read_to_string(out.join("tuned.toml")).unwrap();
    assert!(tuned.lines().any(|l| l.starts_with("#   quadform tune")));
    let s = Scenario::from_toml_str(&tuned).unwrap();
    assert_eq!(
        s.fuzzy.z.kp_min,
        v["best"]["params"]["fuzzy.z.kp_min"].as_f64().unwrap()
    );
    // Training "after" is the best point measured again: the same cost.
    assert_eq!(v["training"]["cost"]["after"], v["best"]["cost"]);

    // Running the finished job again is refused (exit 2), as is --resume.
    for extra in [&[][..], &["--resume"][..]] {
        let mut a = vec!["tune", "--job", jobs, "--out", outs];
        a.extend_from_slice(extra);
        let r = quadform(&a);
        assert_eq!(r.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&r.stderr).contains("already finished"));
    }
    // --resume --write-fmu packages the finished job's recorded result: no new evaluation,
    // the same best point, and an FMU whose start values are that point.
    let trace_before = std::fs::read(out.join(format!("trace-{hash}.jsonl"))).unwrap();
    let fmu = dir.join("finished.fmu");
    let r = quadform(&[
        "tune",
        "--job",
        jobs,
        "--out",
        outs,
        "--resume",
        "--json",
        "--write-fmu",
        fmu.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let again: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(again["evaluations"], v["evaluations"]);
    assert_eq!(again["best"], v["best"]);
    assert_eq!(again["validation"], v["validation"]);
    let trace_after = std::fs::read(out.join(format!("trace-{hash}.jsonl"))).unwrap();
    assert_eq!(trace_before, trace_after, "no evaluation was added");
    let f = quadform_fmi_import::Fmu::open(&fmu).unwrap();
    let start: f64 = f
        .variable("fuzzy.z.kp_min")
        .unwrap()
        .start
        .as_deref()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(
        start,
        v["best"]["params"]["fuzzy.z.kp_min"].as_f64().unwrap()
    );
    // A missing backend FMU is named, exit 2, before any work.
    let fmu_job = dir.join("fmu.toml");
    std::fs::write(&fmu_job, format!("backend = \"fmu:Q.fmu\"\n{CLI_JOB}")).unwrap();
    let r = quadform(&["tune", "--job", fmu_job.to_str().unwrap(), "--out", outs]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("backend = \"fmu:Q.fmu\""), "{err}");
    // A bad job file names the field and exits 2.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[solver]\nparticles = 0\n").unwrap();
    let r = quadform(&["tune", "--job", bad.to_str().unwrap(), "--out", outs]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("solver.particles"));
}

#[test]
fn time_limited_run_resumes_to_the_uninterrupted_result() {
    let dir = scratch("cli_time");
    let job = dir.join("job.toml");
    std::fs::write(&job, CLI_JOB).unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    let jobs = job.to_str().unwrap();
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "tune",
            "--job",
            jobs,
            "--out",
            out.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        let r = quadform(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        serde_json::from_slice::<serde_json::Value>(&r.stdout).unwrap()
    };
    let whole = run(&a, &[]);
    let first = run(&b, &["--time-limit", "1e-6"]);
    assert_eq!(first["status"], "stopped");
    assert_eq!(first["evaluations"], 4);
    let rest = run(&b, &["--resume", "--threads", "1"]);
    assert_eq!(rest["status"], "finished");
    assert_eq!(rest["resumed_at"], 4);
    for key in ["evaluations", "job_hash"] {
        assert_eq!(whole[key], rest[key], "{key}");
    }
    assert_eq!(whole["best"]["params"], rest["best"]["params"]);
    assert_eq!(whole["best"]["cost"], rest["best"]["cost"]);
    assert_eq!(whole["validation"], rest["validation"]);
    let trace = |d: &Path| {
        std::fs::read(d.join(format!(
            "trace-{}.jsonl",
            whole["job_hash"].as_str().unwrap()
        )))
        .unwrap()
    };
    assert_eq!(trace(&a), trace(&b));
}

#[test]
fn committed_tuned_preset_is_a_patch_over_paper_that_names_its_command() {
    use quadform_model::Preset;
    let text = quadform_model::preset::TUNED_TOML;
    assert!(text.lines().any(|l| l
        .trim_start_matches('#')
        .trim()
        .starts_with("quadform tune")));
    let tuned = Preset::Tuned.scenario().unwrap();
    let paper = Preset::Paper.scenario().unwrap();
    assert_eq!(Preset::DEFAULT, Preset::Paper);
    // Only the two controllers' searched values differ from paper (the default free sets:
    // x, y and z), x and y share theirs, and the PID's limits and filters are paper's.
    assert_ne!(tuned.fuzzy.z, paper.fuzzy.z);
    assert_eq!(tuned.fuzzy.x, tuned.fuzzy.y);
    assert_eq!(tuned.fuzzy.roll, paper.fuzzy.roll);
    assert_ne!(tuned.pid.z.kp, paper.pid.z.kp);
    assert_eq!(tuned.pid.x, tuned.pid.y);
    assert_eq!(tuned.pid.roll, paper.pid.roll);
    let mut gains_only = paper.pid.z.clone();
    (gains_only.kp, gains_only.ki, gains_only.kd) =
        (tuned.pid.z.kp, tuned.pid.z.ki, tuned.pid.z.kd);
    assert_eq!(tuned.pid.z, gains_only);
    let mut rest = tuned.clone();
    rest.fuzzy = paper.fuzzy.clone();
    rest.pid = paper.pid.clone();
    assert_eq!(rest, paper);
    // Each controller's job is committed, and the preset's header names it.
    for job in [
        "model/presets/jobs/fuzzy.toml",
        "model/presets/jobs/pid.toml",
    ] {
        assert!(text.contains(job), "the preset names {job}");
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(job);
        assert!(path.is_file(), "{job} is committed");
    }
}

#[test]
fn write_fmu_problems_are_found_before_the_search() {
    let dir = scratch("write_fmu_early");
    let job = dir.join("job.toml");
    std::fs::write(&job, CLI_JOB).unwrap();
    let out = dir.join("out");
    let run = |lib: &str| {
        Command::new(env!("CARGO_BIN_EXE_quadform"))
            .args(["tune", "--job", job.to_str().unwrap(), "--out"])
            .arg(&out)
            .arg("--write-fmu")
            .arg(dir.join("t.fmu"))
            .env("QUADFORM_FMU_LIBRARY", lib)
            .output()
            .unwrap()
    };
    // No such library: a usage error naming it.
    let r = run("/no/such/lib.so");
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("QUADFORM_FMU_LIBRARY = /no/such/lib.so"));
    // A library that is not an FMU: the trial write fails, before any evaluation.
    let r = run("/lib/x86_64-linux-gnu/libm.so.6");
    assert_eq!(r.status.code(), Some(1));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--write-fmu") && err.contains("libm.so.6"),
        "{err}"
    );
    assert_eq!(names(&out), [LOCK_FILE], "nothing was evaluated");
    assert!(!dir.join("t.fmu").exists());
    let leftovers: Vec<_> = names(&dir)
        .into_iter()
        .filter(|n| n.starts_with("t.fmu") || n.starts_with(TEMP_PREFIX))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_tuned_pid_says_so_in_tuned_toml() {
    let dir = scratch("pid_tuned");
    let job = dir.join("job.toml");
    std::fs::write(
        &job,
        "max_evals = 6\n[training]\nscenarios = [\"nominal\"]\nseeds = [5]\nduration = 1.0\n\
         [validation]\nseeds = [7]\nduration = 1.0\n[solver]\nparticles = 3\n",
    )
    .unwrap();
    let out = dir.join("out");
    let r = quadform(&[
        "tune",
        "--controller",
        "pid",
        "--json",
        "--job",
        job.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let tuned =
        Scenario::from_toml_str(&std::fs::read_to_string(out.join("tuned.toml")).unwrap()).unwrap();
    assert_eq!(
        tuned.controller,
        quadform_model::control::ControllerKind::Pid
    );
    let key = v["best"]["params"]
        .as_object()
        .unwrap()
        .keys()
        .find(|k| k.starts_with("pid."))
        .expect("a PID gain was searched")
        .clone();
    let got = tuned.get(&key).and_then(|t| t.as_float()).unwrap();
    assert_eq!(got, v["best"]["params"][&key].as_f64().unwrap(), "{key}");
}

/// A short search and a long validation: a run can be killed between the two.
const SLOW_REPORT_JOB: &str = r#"
max_evals = 8
[training]
scenarios = ["nominal", "noise"]
seeds = [5, 6]
duration = 1.5
[validation]
seeds = [7, 8, 9, 10, 11, 12, 13, 14]
duration = 8.0
[solver]
particles = 4
pso_fraction = 0.5
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
"#;

/// `quadform tune --job JOB --out OUT --json ARGS…`, not yet run.
fn tune_cmd(job: &Path, out: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_quadform"));
    c.args(["tune", "--json", "--job"])
        .arg(job)
        .arg("--out")
        .arg(out)
        .args(args);
    c
}

fn succeeded(r: &std::process::Output) -> serde_json::Value {
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    serde_json::from_slice(&r.stdout).unwrap()
}

/// Polls `ready` until it holds, then kills `child` (SIGKILL on Unix). Fails if the child ends
/// on its own first.
fn kill_when(child: &mut std::process::Child, what: &str, mut ready: impl FnMut() -> bool) {
    let began = std::time::Instant::now();
    while !ready() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before {what}");
        }
        assert!(
            began.elapsed() < std::time::Duration::from_secs(60),
            "{what}: not within a minute"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn a_tune_killed_between_its_search_and_its_report_is_finished_by_resume() {
    use quadform_tune::SearchStatus;
    let dir = scratch("killed_report");
    let job = dir.join("job.toml");
    std::fs::write(&job, SLOW_REPORT_JOB).unwrap();
    let (whole, out) = (dir.join("whole"), dir.join("killed"));
    let v = succeeded(&tune_cmd(&job, &whole, &[]).output().unwrap());
    let hash = v["job_hash"].as_str().unwrap();
    let evaluations = v["evaluations"].as_u64().unwrap();
    let trace_file = format!("trace-{hash}.jsonl");

    // Killed once the trace holds every evaluation and the checkpoint says the search has
    // finished: while the validation runs, before any report.
    let mut child = tune_cmd(&job, &out, &[])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    kill_when(&mut child, "the search finished", || {
        let lines = std::fs::read(out.join(&trace_file))
            .map(|t| t.iter().filter(|&&b| b == b'\n').count() as u64)
            .unwrap_or(0);
        lines == evaluations
            && matches!(
                quadform_tune::recorded(&out, hash),
                Ok(Some((SearchStatus::Finished, _)))
            )
    });
    assert!(!out.join("report.json").exists(), "killed after its report");
    let trace = std::fs::read(out.join(&trace_file)).unwrap();
    assert_eq!(trace, std::fs::read(whole.join(&trace_file)).unwrap());

    // A plain run says what is missing and how to finish it.
    let r = tune_cmd(&job, &out, &[]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("stopped before its report was written") && err.contains("--resume"),
        "{err}"
    );
    // --resume writes the report from the recorded result: no new evaluation, the result of
    // the uninterrupted run.
    let got = succeeded(&tune_cmd(&job, &out, &["--resume"]).output().unwrap());
    assert_eq!(got["evaluations"], evaluations);
    assert_eq!(got["resumed_at"], evaluations);
    for key in ["best", "training", "validation", "history", "status"] {
        assert_eq!(got[key], v[key], "{key}");
    }
    assert_eq!(std::fs::read(out.join(&trace_file)).unwrap(), trace);
    let on_disk: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(on_disk, got);
    for f in ["report.md", "convergence.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let tuned = |d: &Path| {
        Scenario::from_toml_str(&std::fs::read_to_string(d.join("tuned.toml")).unwrap()).unwrap()
    };
    assert_eq!(tuned(&out), tuned(&whole));
    // Now finished and reported: refused as any finished job.
    let r = tune_cmd(&job, &out, &["--resume"]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("already finished"));
}

#[test]
fn resume_before_the_first_checkpoint_starts_the_job() {
    let dir = scratch("resume_nothing");
    let job = dir.join("job.toml");
    std::fs::write(&job, CLI_JOB).unwrap();
    let j = quadform_tune::Job::from_toml_str(CLI_JOB).unwrap();
    let hash = quadform_tune::job_hash(&j, &quadform_tune::search_base(&j).unwrap());
    // What a run killed before its first checkpoint leaves: records and a torn trace line.
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(
        out.join(format!("trace-{hash}.jsonl")),
        "{\"eval\":0,\"phase\":\"sw",
    )
    .unwrap();
    std::fs::write(out.join(format!("evaluations-{hash}.bin")), [7u8; 20]).unwrap();
    let r = tune_cmd(&job, &out, &["--resume"]).output().unwrap();
    let v = succeeded(&r);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains(&format!("note: --resume: no checkpoint of job {hash}")),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert_eq!(v["job_hash"], hash.as_str());
    assert_eq!(v["resumed_at"], serde_json::Value::Null);
    // The same as a run started without --resume.
    let plain = dir.join("plain");
    let w = succeeded(&tune_cmd(&job, &plain, &[]).output().unwrap());
    for key in ["best", "evaluations", "validation"] {
        assert_eq!(v[key], w[key], "{key}");
    }
    let trace = |d: &Path| std::fs::read(d.join(format!("trace-{hash}.jsonl"))).unwrap();
    assert_eq!(trace(&out), trace(&plain));
}

#[test]
fn a_second_run_on_one_output_directory_is_refused() {
    use quadform_output::DirLock;
    let dir = scratch("locked");
    let job = dir.join("job.toml");
    std::fs::write(&job, CLI_JOB).unwrap();
    let out = dir.join("out");
    // Another process's run: its lock and its report.
    let held = DirLock::acquire(&out).unwrap();
    std::fs::write(out.join("report.json"), "another job's report").unwrap();
    let r = tune_cmd(&job, &out, &[]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--out: ") && err.contains("is in use by another quadform process"),
        "{err}"
    );
    assert_eq!(names(&out), [LOCK_FILE, "report.json"]);
    assert_eq!(
        std::fs::read_to_string(out.join("report.json")).unwrap(),
        "another job's report"
    );
    // The tuned FMU's directory, when another, is the run's too.
    let fmu_dir = dir.join("fmu");
    let fmu_held = DirLock::acquire(&fmu_dir).unwrap();
    drop(held);
    let r = tune_cmd(&job, &out, &["--write-fmu"])
        .arg(fmu_dir.join("t.fmu"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--write-fmu: ") && err.contains("is in use by another quadform process"),
        "{err}"
    );
    assert_eq!(names(&out), [LOCK_FILE, "report.json"]);
    assert_eq!(names(&fmu_dir), [LOCK_FILE]);
    drop(fmu_held);
}

#[test]
fn write_fmu_onto_a_directory_fails_before_the_search() {
    let dir = scratch("write_fmu_dir");
    let job = dir.join("job.toml");
    std::fs::write(&job, CLI_JOB).unwrap();
    let (out, target) = (dir.join("out"), dir.join("t.fmu"));
    std::fs::create_dir(&target).unwrap();
    let began = std::time::Instant::now();
    let r = tune_cmd(&job, &out, &["--write-fmu"])
        .arg(&target)
        .output()
        .unwrap();
    let took = began.elapsed();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains(&format!("--write-fmu {}: is a directory", target.display())),
        "{err}"
    );
    assert!(took < std::time::Duration::from_secs(1), "took {took:?}");
    assert_eq!(names(&out), [LOCK_FILE], "no trace line, no checkpoint");
    assert!(names(&target).is_empty());
}

#[test]
fn reports_are_replaced_whole_and_what_killed_runs_left_is_removed() {
    let dir = scratch("whole_files");
    let job = dir.join("job.toml");
    std::fs::write(&job, CLI_JOB).unwrap();
    let out = dir.join("out");
    succeeded(&tune_cmd(&job, &out, &[]).output().unwrap());
    // The reports as they are, kept by second links; and leftovers of killed runs.
    let old = dir.join("old");
    std::fs::create_dir(&old).unwrap();
    let reports = ["report.json", "report.md", "tuned.toml", "convergence.png"];
    for f in reports {
        std::fs::hard_link(out.join(f), old.join(f)).unwrap();
    }
    let before: Vec<Vec<u8>> = reports
        .iter()
        .map(|f| std::fs::read(old.join(f)).unwrap())
        .collect();
    std::fs::write(out.join(format!("{TEMP_PREFIX}abc.json")), "{\"half").unwrap();
    // Run again, the job writes its reports again: each a new file renamed into place, the
    // old one never rewritten in place.
    succeeded(&tune_cmd(&job, &out, &["--fresh"]).output().unwrap());
    use std::os::unix::fs::MetadataExt;
    let ino = |p: &Path| std::fs::metadata(p).unwrap().ino();
    for (f, was) in reports.iter().zip(&before) {
        assert_ne!(
            ino(&out.join(f)),
            ino(&old.join(f)),
            "{f} rewritten in place"
        );
        assert_eq!(&std::fs::read(old.join(f)).unwrap(), was, "{f}");
    }
    assert!(
        names(&out).iter().all(|n| !n.starts_with(TEMP_PREFIX)),
        "{:?}",
        names(&out)
    );
}

#[test]
fn what_a_killed_write_fmu_left_is_removed_by_the_next_run() {
    let dir = scratch("killed_fmu");
    let job = dir.join("job.toml");
    std::fs::write(&job, CLI_JOB).unwrap();
    let (out, fmu_dir) = (dir.join("out"), dir.join("fmu"));
    let target = fmu_dir.join("t.fmu");
    let staged = || {
        std::fs::read_dir(&fmu_dir)
            .map(|d| d.filter_map(|e| e.ok()).any(|e| e.file_name() != LOCK_FILE))
            .unwrap_or(false)
    };
    // Killed while it writes the trial FMU.
    let mut child = tune_cmd(&job, &out, &["--write-fmu"])
        .arg(&target)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    kill_when(&mut child, "the FMU was staged", staged);
    let left: Vec<String> = names(&fmu_dir)
        .into_iter()
        .filter(|n| n != LOCK_FILE)
        .collect();
    assert!(!left.is_empty());
    assert!(!target.exists());
    // The next run removes it as it takes the directory (this one then stops: no library).
    let r = tune_cmd(&job, &out, &["--write-fmu"])
        .arg(&target)
        .env("QUADFORM_FMU_LIBRARY", "/no/such/lib.so")
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert_eq!(names(&fmu_dir), [LOCK_FILE], "left by the kill: {left:?}");
}

#[test]
fn bad_flags_are_usage_errors_before_any_output() {
    let dir = scratch("bad_flags");
    let out = dir.join("out");
    for (flags, message) in [
        (
            &["--max-evals", "0"][..],
            "--max-evals 0: must be an integer in [1, ",
        ),
        (
            &["--time-limit", "0"][..],
            "--time-limit 0: must be a number of seconds > 0",
        ),
        (
            &["--time-limit=-1"][..],
            "--time-limit -1: must be a number of seconds > 0",
        ),
        (&["--threads", "0"][..], "--threads 0: must be at least 1"),
    ] {
        let mut args = vec!["tune", "--out", out.to_str().unwrap()];
        args.extend_from_slice(flags);
        let r = quadform(&args);
        assert_eq!(r.status.code(), Some(2), "{flags:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(message), "{flags:?}: {err}");
        assert!(!out.exists(), "{flags:?} created {}", out.display());
    }
}
