//! The tuner (SPEC §11): the search machinery on a cost with a known optimum, determinism over
//! thread counts, exact resume after a kill, reparameterisation invariants, the error
//! integrals, and the `quadform tune` command.

use std::path::{Path, PathBuf};
use std::process::Command;

use proptest::prelude::*;
use quadform_model::disturbance::{DisturbanceConfig, DisturbanceKind};
use quadform_model::{Scenario, Simulation};
use quadform_tune::driver::{Outcome, RunOptions};
use quadform_tune::job::Job;
use quadform_tune::objective::{error_integrals, Engine, Evaluation, Objective, SimObjective};
use quadform_tune::{search_base, tune_with, TuneError};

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
            failures: 0,
            scenarios: Vec::new(),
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

    // A finished job is not silently resumed or rerun.
    for resume in [false, true] {
        let o = RunOptions {
            resume,
            ..opts(&dir)
        };
        match tune_with(&job, &Bowl, &o) {
            Err(TuneError::Usage(m)) => assert!(m.contains("already finished"), "{m}"),
            other => panic!(
                "expected a refusal, got {:?}",
                other.map(|r| r.1.evaluations)
            ),
        }
    }
    // --fresh starts over and gives the same result again.
    let o = RunOptions {
        fresh: true,
        ..opts(&dir)
    };
    let (_, again) = tune_with(&job, &Bowl, &o).unwrap();
    same_outcome(&whole, &again);
}

#[test]
fn an_unfinished_checkpoint_needs_resume_and_resume_needs_a_checkpoint() {
    let job = Job::from_toml_str(RESUME_JOB).unwrap();
    let dir = scratch("refusals");
    match tune_with(
        &job,
        &Bowl,
        &RunOptions {
            resume: true,
            ..opts(&dir)
        },
    ) {
        Err(TuneError::Usage(m)) => assert!(m.contains("no checkpoint"), "{m}"),
        other => panic!(
            "expected a refusal, got {:?}",
            other.map(|r| r.1.evaluations)
        ),
    }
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
        Err(TuneError::Usage(m)) => assert!(m.contains("--resume"), "{m}"),
        other => panic!(
            "expected a refusal, got {:?}",
            other.map(|r| r.1.evaluations)
        ),
    }
}

fn all_free_job() -> Job {
    Job::from_toml_str(
        r#"
[params.xy]
kp_min = [0.2, 2.0]
kp_span = [0.0, 2.0]
kd_min = [0.4, 3.0]
kd_span = [0.0, 2.0]
alpha_max_frac = [0.0, 0.95]
alpha_min_frac = [0.0, 1.0]
e_max = [0.25, 4.0]
de_max = [0.5, 12.0]
e_centers = "symmetric"
de_centers = "free"
center_extent = [0.3, 2.0]
center_split = [0.05, 0.95]
[params.z]
kp_min = [0.3, 4.0]
kp_span = [0.0, 3.0]
kd_min = [0.5, 5.0]
alpha_max_frac = [0.0, 0.95]
e_centers = "free"
center_extent = [0.3, 2.0]
center_split = [0.05, 0.95]
[params.attitude]
kp_min = [2.0, 12.0]
kp_span = [0.0, 8.0]
kd_min = [0.8, 4.0]
kd_span = [0.0, 3.0]
alpha_max_frac = [0.0, 0.95]
alpha_min_frac = [0.0, 1.0]
"#,
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Every point of the box (and beyond it: clamped) is a configuration the model accepts,
    /// with the orderings and the integral-gain bound α_max < 0.5·kd_min²/kp_max holding.
    #[test]
    fn every_point_of_the_box_is_a_valid_configuration(u in prop::collection::vec(-0.5f64..1.5, 30)) {
        let job = all_free_job();
        let base = search_base(&job).unwrap();
        let space = job.space(&base).unwrap();
        prop_assert_eq!(space.dim(), 30);
        let s = space.apply(&base, &u);
        prop_assert!(s.validate().is_ok(), "{:?}", s.validate());
        prop_assert!(Simulation::new(&s).is_ok());
        for c in [&s.fuzzy.x, &s.fuzzy.z, &s.fuzzy.roll, &s.fuzzy.yaw] {
            prop_assert!(c.kp_min <= c.kp_max && c.kd_min <= c.kd_max && c.alpha_min <= c.alpha_max);
            prop_assert!(c.alpha_max < 0.5 * c.kd_min * c.kd_min / c.kp_max);
        }
    }
}

#[test]
fn the_start_point_is_the_base_configuration() {
    let job = all_free_job();
    let base = search_base(&job).unwrap();
    let space = job.space(&base).unwrap();
    let s = space.apply(&base, &space.start());
    for key in space.scenario_keys() {
        let (a, b) = (s.get(&key).unwrap(), base.get(&key).unwrap());
        let nums = |v: &toml::Value| -> Vec<f64> {
            match v {
                toml::Value::Array(a) => a.iter().map(|x| x.as_float().unwrap()).collect(),
                x => vec![x.as_float().unwrap()],
            }
        };
        for (x, y) in nums(&a).iter().zip(nums(&b)) {
            assert!(
                (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                "{key}: {x} vs {y}"
            );
        }
    }
    // Quantities that no free dimension touches stay bit-identical.
    assert_eq!(s.fuzzy.z.kd_max, base.fuzzy.z.kd_max);
    assert_eq!(s.fuzzy.z.de_max, base.fuzzy.z.de_max);
    assert_eq!(s.pid, base.pid);
}

#[test]
fn sampled_error_integral_matches_the_model_mse() {
    // ISE from the tuner's step-by-step sampler against T·MSE from the model's own recorder.
    let s = Scenario {
        duration: 3.0,
        disturbance: DisturbanceConfig::preset(DisturbanceKind::Noise),
        ..Scenario::default()
    };
    let mut sim = Simulation::new(&s).unwrap();
    let ints = error_integrals(&mut sim).unwrap();
    let m = sim.metrics();
    let ise_model = m.aggregate.mse.mean() * s.duration;
    assert!(
        (ints.ise - ise_model).abs() <= 1e-9 * ise_model,
        "{} vs {}",
        ints.ise,
        ise_model
    );
    // |e| ≤ the RMS bound: (1/T)∫|e| ≤ sqrt((1/T)∫e²) per signal, so on average too.
    assert!(ints.iae / s.duration <= (ints.ise / s.duration).sqrt() + 1e-12);
    // t|e| ≤ T|e|.
    assert!(ints.itae <= s.duration * ints.iae);
    assert!(ints.iae > 0.0);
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
    use quadform_tuner::cli::PresetName;
    use quadform_tuner::presets;
    let text = presets::TUNED;
    assert!(text.lines().any(|l| l
        .trim_start_matches('#')
        .trim()
        .starts_with("quadform tune")));
    let tuned = presets::preset(PresetName::Tuned).unwrap();
    let paper = presets::preset(PresetName::Paper).unwrap();
    assert_eq!(presets::default_preset(), PresetName::Tuned);
    // Only the fuzzy controller's searched values differ from paper (the default free set:
    // x, y and z), and x and y share theirs.
    assert_ne!(tuned.fuzzy.z, paper.fuzzy.z);
    assert_eq!(tuned.fuzzy.x, tuned.fuzzy.y);
    assert_eq!(tuned.fuzzy.roll, paper.fuzzy.roll);
    assert_eq!(tuned.pid, paper.pid);
    let mut rest = tuned.clone();
    rest.fuzzy = paper.fuzzy.clone();
    assert_eq!(rest, paper);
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
    let searched = std::fs::read_dir(&out).map(|d| d.count()).unwrap_or(0);
    assert_eq!(searched, 0, "nothing was evaluated");
    assert!(!dir.join("t.fmu").exists());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("t.fmu"))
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
