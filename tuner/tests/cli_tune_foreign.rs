//! `quadform tune --job FILE` with an `[fmu]` table (any Co-Simulation FMU): the run and its
//! files, the flags that make no sense for it refused with their names, a bad job refused with
//! its key (exit code 2), and a finished job refused with the flag that reruns it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli_tune_foreign")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// PiPlant.fmu (tests/fmu/pi_plant) built into `dir`.
fn pi_plant(dir: &Path) -> PathBuf {
    let out = dir.join("PiPlant.fmu");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fmu/pi_plant/build.sh");
    let status = Command::new("bash").arg(script).arg(&out).status().unwrap();
    assert!(status.success(), "build.sh failed");
    out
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

const BODY: &str = r#"
max_evals = 24
[solver]
particles = 4
[fmu]
stop_time = 2.0
step = 0.05
[fmu.params]
kp = [0.0, 10.0]
[fmu.figures.ise]
variable = "e"
of = "integral_square"
[fmu.cases.step]
r = 1.0
"#;

#[test]
fn a_foreign_fmu_job_runs_and_refuses_what_does_not_apply() {
    let dir = scratch("run");
    let fmu = pi_plant(&dir);
    let job = dir.join("job.toml");
    std::fs::write(&job, format!("backend = \"fmu:{}\"\n{BODY}", fmu.display())).unwrap();
    let out = dir.join("out");
    let (job_s, out_s) = (job.to_str().unwrap(), out.to_str().unwrap());
    let o = quadform(&["tune", "--job", job_s, "--out", out_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("tuned: kp = "), "{text}");
    for f in ["report.json", "report.md", "tuned.toml", "convergence.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // Finished: refused, naming the flag that reruns it (no --write-fmu advice).
    let o = quadform(&["tune", "--job", job_s, "--out", out_s]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("already finished") && e.contains("--fresh"),
        "{e}"
    );
    assert!(!e.contains("--write-fmu"), "{e}");
    // The search's seed and budget flags apply; a bad value names the flag.
    let o = quadform(&["tune", "--job", job_s, "--out", out_s, "--max-evals", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--max-evals 2: must be >= solver.particles = 4"),
        "{}",
        stderr(&o)
    );
    for (flag, value, says) in [
        ("--write-fmu", "x.fmu", "does not repackage"),
        ("--controller", "pid", "not a quadform controller"),
        ("--evaluator", "true", "evaluated in this process"),
    ] {
        let o = quadform(&["tune", "--job", job_s, "--out", out_s, flag, value]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        let e = stderr(&o);
        assert!(e.contains(flag) && e.contains(says), "{e}");
    }
    // A bad key: exit 2, the file, the key, the value and the range.
    std::fs::write(
        &job,
        format!(
            "backend = \"fmu:{}\"\n{}",
            fmu.display(),
            BODY.replace("step = 0.05", "step = 5.0")
        ),
    )
    .unwrap();
    let o = quadform(&["tune", "--job", job_s, "--out", out_s]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("job.toml: invalid tuning job: fmu.step = 5: must be at most fmu.stop_time = 2"),
        "{e}"
    );
    // A name the FMU lacks: refused before any evaluation, naming the key.
    std::fs::write(
        &job,
        format!(
            "backend = \"fmu:{}\"\n{}",
            fmu.display(),
            BODY.replace("kp = [", "gain = [")
        ),
    )
    .unwrap();
    let o = quadform(&[
        "tune",
        "--job",
        job_s,
        "--out",
        dir.join("out2").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("fmu.params.gain = \"gain\": must name a Real parameter"),
        "{e}"
    );
}
