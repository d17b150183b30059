//! `quadform tune` with `[[constraints]]` (design §11): a job whose start point violates an
//! overshoot bound returns a point that meets its overshoot, settling and minimum-distance
//! bounds on every validation run — checked run by run with `quadform simulate --json`, not
//! with the tuner's own aggregation — and a job that cannot be met exits with status 3 and
//! still writes its point of least violation.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli_tune_constraints")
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

/// Two training seeds of the nominal and noise cases, 10 s runs, the z channel free.
const RUNS: &str = r#"
max_evals = 40
[training]
scenarios = ["nominal", "noise"]
seeds = [5, 6]
duration = 10.0
[validation]
seeds = [7, 8]
duration = 10.0
[solver]
particles = 8
pso_fraction = 0.75
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 8.0]
kd_span = [0.0, 8.0]
"#;

const OVERSHOOT_MAX: f64 = 15.0;
const SETTLING_MAX: f64 = 8.0;
const DISTANCE_MIN: f64 = 0.3;

fn feasible_job() -> String {
    format!(
        "{RUNS}
[[constraints]]
figure = \"aggregate.step.z.overshoot_pct\"
max = {OVERSHOOT_MAX:?}
[[constraints]]
figure = \"aggregate.step.z.settling_time\"
max = {SETTLING_MAX:?}
scenarios = [\"nominal\"]
[[constraints]]
figure = \"formation.min_distance\"
min = {DISTANCE_MIN:?}
"
    )
}

fn tune(dir: &Path, job: &str) -> (Output, serde_json::Value) {
    let file = dir.join("job.toml");
    std::fs::write(&file, job).unwrap();
    let out = dir.join("T");
    let r = quadform(&[
        "tune",
        "--job",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    let report = std::fs::read(out.join("report.json")).unwrap_or_else(|e| {
        panic!(
            "no report.json ({e}): {}",
            String::from_utf8_lossy(&r.stderr)
        )
    });
    (r, serde_json::from_slice(&report).unwrap())
}

/// The run report of the tuned point on one run, from `quadform simulate --json`.
fn simulate(tuned: &Path, case: &str, seed: u64) -> serde_json::Value {
    let seed = seed.to_string();
    let r = quadform(&[
        "simulate",
        "--preset",
        "paper",
        "--config",
        tuned.to_str().unwrap(),
        "--scenario",
        case,
        "--seed",
        &seed,
        "--duration",
        "10",
        "--json",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    serde_json::from_slice(&r.stdout).unwrap()
}

#[test]
fn a_constrained_job_meets_every_bound_on_every_validation_run() {
    let dir = scratch("feasible");
    let (r, report) = tune(&dir, &feasible_job());
    assert!(
        r.status.success(),
        "exit {:?}: {}",
        r.status.code(),
        String::from_utf8_lossy(&r.stderr)
    );
    let c = &report["constraints"];
    assert_eq!(c["feasible"], true, "{c:#}");
    // The start point overshoots: the bound had to move the search.
    let start = c["training"]["before"][0]["value"].as_f64().unwrap();
    assert!(
        start > OVERSHOOT_MAX,
        "the paper preset overshoots {start} %"
    );
    // Every validation run, measured by `quadform simulate` on the written tuned.toml.
    let tuned = dir.join("T").join("tuned.toml");
    for case in ["nominal", "noise"] {
        let seeds: &[u64] = if case == "nominal" { &[7] } else { &[7, 8] };
        for &seed in seeds {
            let run = simulate(&tuned, case, seed);
            let step = &run["aggregate"]["step"]["z"];
            let overshoot = step["overshoot_pct"].as_f64().unwrap();
            assert!(
                overshoot <= OVERSHOOT_MAX,
                "{case} seed {seed}: overshoot {overshoot} %"
            );
            let distance = run["formation"]["min_distance"].as_f64().unwrap();
            assert!(
                distance >= DISTANCE_MIN,
                "{case} seed {seed}: distance {distance} m"
            );
            if case == "nominal" {
                let settling = step["settling_time"].as_f64().unwrap();
                assert!(
                    settling <= SETTLING_MAX,
                    "{case} seed {seed}: settling {settling} s"
                );
            }
        }
    }
}

#[test]
fn an_unmeetable_job_exits_3_with_its_least_violation_point() {
    let dir = scratch("infeasible");
    // No quadcopter of this plant climbs 2 m and settles within 0.5 s.
    let job = format!(
        "{RUNS}
[[constraints]]
figure = \"aggregate.step.z.settling_time\"
max = 0.5
[[constraints]]
figure = \"aggregate.step.z.overshoot_pct\"
max = {OVERSHOOT_MAX:?}
"
    )
    .replace("max_evals = 40", "max_evals = 16")
    .replace("particles = 8", "particles = 4");
    let (r, report) = tune(&dir, &job);
    assert_eq!(
        r.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("violates the job's constraints"),
        "{stderr}"
    );
    assert_eq!(report["constraints"]["feasible"], false);
    for f in ["tuned.toml", "report.md", "convergence.png"] {
        assert!(dir.join("T").join(f).is_file(), "{f} is missing");
    }
    let md = std::fs::read_to_string(dir.join("T").join("report.md")).unwrap();
    assert!(md.contains("No feasible point was found"), "{md}");
    // The chosen point has the least violation of every evaluation in the trace.
    let hash = report["job_hash"].as_str().unwrap();
    let trace = std::fs::read_to_string(dir.join("T").join(format!("trace-{hash}.jsonl"))).unwrap();
    let violations: Vec<f64> = trace
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["violation"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert_eq!(
        violations.len() as u64,
        report["evaluations"].as_u64().unwrap()
    );
    assert!(violations.len() >= 12);
    let least = violations.iter().copied().fold(f64::INFINITY, f64::min);
    let best = report["best"]["evaluation"].as_u64().unwrap() as usize;
    assert_eq!(violations[best], least, "{violations:?}");
    assert!(least > 0.0);
    assert_eq!(report["best"]["violation"].as_f64().unwrap(), least);
}
