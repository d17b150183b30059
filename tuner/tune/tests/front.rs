//! A multi-objective tuning job (design §11, `objectives`): its front is mutually
//! non-dominated (checked here from pareto.json), the picked point's energy is recomputed with
//! the model's `Simulation` and run report directly, `--pick` weights select the ends of the
//! front, a job stopped by its time limit and resumed equals the uninterrupted one bit for
//! bit, constraints keep every front member feasible, and bad `objectives` are refused by field.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use quadform_model::disturbance::DisturbanceKind;
use quadform_model::report::RunReport;
use quadform_model::{Scenario, Simulation};
use quadform_tune::front::{decode, FrontCost, Pick, Plants};
use quadform_tune::job::Job;
use quadform_tune::objective::Engine;
use quadform_tune::pareto::{dominates, Objectives};
use quadform_tune::remote::{evaluate_chunk, BatchFile, Chunk, ResultLine, BATCH_FORMAT};
use quadform_tune::run::training_objectives;
use quadform_tune::search::PointCost;
use quadform_tune::{
    job_hash, search_base, tune, Notice, RunOptions, SearchStatus, TuneRequest, TuneSummary,
};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("tune_front")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const JOB: &str = r#"
max_evals = 48
objectives = ["cost", "effort.energy"]
[training]
scenarios = ["nominal"]
seeds = [5]
duration = 4.0
[validation]
scenarios = ["nominal"]
seeds = [7]
duration = 4.0
[solver]
particles = 8
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
"#;

fn ignore(_: &Notice) {}

fn request(dir: &Path, resume: bool, pick: Pick, time_limit: Option<Duration>) -> TuneRequest {
    TuneRequest {
        options: RunOptions {
            dir: dir.to_path_buf(),
            resume,
            time_limit,
            ..RunOptions::default()
        },
        write_fmu: None,
        command: "test".into(),
        threads: 2,
        began: Instant::now(),
        notify: ignore,
        pick,
    }
}

fn run(dir: &Path, text: &str, pick: Pick) -> TuneSummary {
    tune(
        &Job::from_toml_str(text).unwrap(),
        &request(dir, false, pick, None),
    )
    .unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The front's objective pairs, from pareto.json.
fn front_points(dir: &Path) -> Vec<Vec<f64>> {
    let p = json(&dir.join("pareto.json"));
    p["front"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            p["population"][i.as_u64().unwrap() as usize]["objectives"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect()
}

#[test]
fn the_front_is_non_dominated_and_its_points_are_what_they_say() {
    let dir = scratch("knee");
    let done = run(&dir, JOB, Pick::Knee);
    let front = front_points(&dir);
    assert!(front.len() >= 3, "{front:?}");
    for (i, a) in front.iter().enumerate() {
        for (j, b) in front.iter().enumerate() {
            assert!(i == j || !dominates(a, b), "{a:?} dominates {b:?}");
        }
    }
    assert!(dir.join("pareto.png").is_file());
    // The picked point's energy, from the written preset patch run by the model directly.
    let tuned = std::fs::read_to_string(dir.join("tuned.toml")).unwrap();
    let mut s = Scenario::from_toml_str(&tuned).unwrap();
    s.disturbance.kind = DisturbanceKind::Nominal;
    s.seed = 5;
    s.duration = 4.0;
    let metrics = Simulation::new(&s).unwrap().run().unwrap();
    let energy = RunReport::new(&s, metrics)
        .figure("effort.energy")
        .unwrap()
        .unwrap();
    let f = done.front.expect("a front job reports its front");
    let picked = &f.population[f.picked];
    assert_eq!(picked.objectives[1], Some(energy));
    assert!(f.front.contains(&f.picked));
    let report = json(&dir.join("report.json"));
    assert_eq!(report["pareto"]["front_size"], front.len());
    // Weights on one objective pick that objective's end of the front.
    let low_cost = run(&scratch("cost"), JOB, Pick::Weights(vec![1.0, 0.0]));
    let low_energy = run(&scratch("energy"), JOB, Pick::Weights(vec![0.0, 1.0]));
    let min = |k: usize| front.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
    let value = |s: &TuneSummary, k: usize| {
        let f = s.front.as_ref().unwrap();
        f.population[f.picked].objectives[k].unwrap()
    };
    assert_eq!(value(&low_cost, 0), min(0));
    assert_eq!(value(&low_energy, 1), min(1));
}

#[test]
fn a_front_job_stopped_by_its_time_limit_resumes_to_the_uninterrupted_result() {
    let whole_dir = scratch("whole");
    let whole = run(&whole_dir, JOB, Pick::Knee);
    let dir = scratch("stopped");
    let job = Job::from_toml_str(JOB).unwrap();
    let stopped = tune(
        &job,
        &request(&dir, false, Pick::Knee, Some(Duration::from_nanos(1))),
    )
    .unwrap();
    assert_eq!(stopped.status, SearchStatus::Stopped);
    assert!(stopped.evaluations < whole.evaluations);
    let resumed = tune(&job, &request(&dir, true, Pick::Knee, None)).unwrap();
    assert_eq!(resumed.status, SearchStatus::Finished);
    assert_eq!(resumed.evaluations, whole.evaluations);
    assert_eq!(resumed.front, whole.front);
    assert_eq!(
        std::fs::read(dir.join("pareto.json")).unwrap(),
        std::fs::read(whole_dir.join("pareto.json")).unwrap()
    );
}

#[test]
fn constraints_keep_every_front_member_feasible() {
    let dir = scratch("constrained");
    let text = format!(
        "{JOB}\n[[constraints]]\nfigure = \"aggregate.step.z.overshoot_pct\"\nmax = 20.0\n"
    );
    let done = run(&dir, &text, Pick::Knee);
    let f = done.front.unwrap();
    assert!(!f.front.is_empty());
    for &i in &f.front {
        assert_eq!(f.population[i].violation, 0.0);
    }
    assert_eq!(done.feasible.map(|x| x.training), Some(true));
}

/// A front over sampled plants (`[uncertainty]`, worst case): each objective of a point is its
/// worst over the training plants. Oracle: the picked point's motor energy re-simulated on every
/// training plant with the model's `Simulation` and run report directly; the reported
/// objective is their maximum, and the front is still mutually non-dominated.
#[test]
fn a_front_over_sampled_plants_scores_each_point_by_its_worst_plant() {
    let dir = scratch("robust");
    let text = format!(
        "{JOB}\n[uncertainty]\nsamples = 3\nvalidation_samples = 2\naggregate = \"worst\"\n\
         [uncertainty.parameters]\n\"plant.m\" = {{ relative = 0.1 }}\n"
    );
    let done = run(&dir, &text, Pick::Knee);
    let samples = done
        .robust
        .as_ref()
        .expect("a robust front job reports its samples")
        .training_samples
        .clone();
    assert_eq!(samples.len(), 3);
    let tuned = std::fs::read_to_string(dir.join("tuned.toml")).unwrap();
    let tuned = Scenario::from_toml_str(&tuned).unwrap();
    let energies: Vec<f64> = samples
        .iter()
        .map(|sample| {
            let mut s = tuned.with_settings(sample).unwrap();
            s.disturbance.kind = DisturbanceKind::Nominal;
            s.seed = 5;
            s.duration = 4.0;
            let metrics = Simulation::new(&s).unwrap().run().unwrap();
            RunReport::new(&s, metrics)
                .figure("effort.energy")
                .unwrap()
                .unwrap()
        })
        .collect();
    let worst = energies.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        energies.iter().any(|e| *e != worst),
        "the plants differ: {energies:?}"
    );
    let f = done.front.expect("a front job reports its front");
    assert_eq!(f.population[f.picked].objectives[1], Some(worst));
    let front = front_points(&dir);
    for (i, a) in front.iter().enumerate() {
        for (j, b) in front.iter().enumerate() {
            assert!(i == j || !dominates(a, b), "{a:?} dominates {b:?}");
        }
    }
}

/// A small constrained front job (4 members, 3 generations); its energy bound rules out part
/// of the box.
const SMALL: &str = r#"
max_evals = 16
seed = 9
objectives = ["rmse", "effort.energy"]
[training]
scenarios = ["nominal", "noise"]
seeds = [5]
duration = 1.0
[validation]
seeds = [7]
duration = 1.0
[solver]
particles = 4
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
[[constraints]]
figure = "effort.energy"
max = 5.2e6
"#;

/// Regression/consistency test of the worker side: the scores an external evaluator's task
/// writes for a front job's points (`evaluate_chunk`, what `quadform tune --evaluate-batch`
/// runs, reading the job from the batch and making its baselines and samples anew), read back
/// as the driver reads them, are bit for bit the local front scoring's — on the nominal plant
/// and over sampled plants. Oracles: the final population a local run recorded (the search's
/// own scores of those points), and for points of the box's corners and centre, which violate
/// the bound, `FrontCost::objectives` in this process.
#[test]
fn regression_a_chunk_scores_front_points_as_the_local_search_does() {
    let sampled = "[uncertainty]\nsamples = 2\nvalidation_samples = 1\naggregate = \"worst\"\n\
                   [uncertainty.parameters]\n\"plant.m\" = { relative = 0.1 }\n";
    for (name, extra) in [("chunk-nominal", ""), ("chunk-sampled", sampled)] {
        let dir = scratch(name);
        let text = format!("{SMALL}{extra}");
        let done = run(&dir, &text, Pick::Knee);
        let f = done.front.expect("a front job reports its front");
        let job = Job::from_toml_str(&text).unwrap();
        let base = search_base(&job).unwrap();
        let hash = job_hash(&job, &base);
        let engine = Engine::open(&job.backend).unwrap();
        let (training, robust) = training_objectives(&job, &engine, &base).unwrap();
        assert_eq!(robust.is_some(), !extra.is_empty());
        let space = job.space(&base).unwrap();
        let here = FrontCost {
            job: &job,
            space: &space,
            base: &base,
            plants: Plants::of(&training, robust.as_ref()),
        };
        let mut points: Vec<Vec<f64>> = f.population.iter().map(|p| p.u.clone()).collect();
        points.extend([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0], [0.5, 0.5]].map(Vec::from));
        let want: Vec<Objectives> = points.iter().map(|u| here.objectives(u)).collect();
        for (i, p) in f.population.iter().enumerate() {
            let recorded: Vec<Option<f64>> = want[i]
                .f
                .iter()
                .map(|v| v.is_finite().then_some(*v))
                .collect();
            assert_eq!((&recorded, want[i].violation), (&p.objectives, p.violation));
        }
        assert!(
            want.iter().any(|o| o.violation > 0.0),
            "{name}: no point violates the bound, the violation is not checked"
        );
        let first = 100;
        let batch = BatchFile {
            format: BATCH_FORMAT.into(),
            job_hash: hash.clone(),
            job: job.to_toml(),
            first,
            points: points.clone(),
        };
        let path = dir.join("batch.json");
        std::fs::write(&path, serde_json::to_string(&batch).unwrap()).unwrap();
        let mut seen = vec![false; points.len()];
        for k in 1..=2 {
            let result = dir.join(format!("chunk-{k}.jsonl"));
            evaluate_chunk(&path, Chunk { k, of: 2 }, &result).unwrap();
            for line in std::fs::read_to_string(&result).unwrap().lines() {
                let r: ResultLine = serde_json::from_str(line).unwrap();
                assert_eq!(r.job_hash, hash);
                let i = (r.eval - first) as usize;
                assert!(!std::mem::replace(&mut seen[i], true), "{name}: {i} twice");
                let got = decode(
                    &PointCost {
                        cost: r.cost.unwrap_or(f64::NAN),
                        detail: r.detail,
                    },
                    job.objectives.len(),
                )
                .unwrap();
                let bits = |o: &Objectives| {
                    let mut b: Vec<u64> = o.f.iter().map(|x| x.to_bits()).collect();
                    b.push(o.violation.to_bits());
                    b
                };
                assert_eq!(bits(&got), bits(&want[i]), "{name}: point {i}");
            }
        }
        assert!(seen.iter().all(|&s| s), "{name}: {seen:?}");
    }
}

#[test]
fn bad_objectives_name_the_field() {
    let cases = [
        ("objectives = [\"cost\"]", "objectives"),
        ("objectives = [\"cost\", \"effort.energy\", \"formation.min_distance\", \"effort.saturation_fraction\"]", "objectives"),
        ("objectives = [\"cost\", \"rmse\"]", "objectives[1]"),
        ("objectives = [\"cost\", \"effort.power\"]", "objectives[1]"),
        ("objectives = [\"cost\", 3]", "objectives[1]"),
        ("objectives = \"cost\"", "objectives"),
        ("backend = \"fmu:/x.fmu\"\nobjectives = [\"cost\", \"effort.energy\"]", "objectives"),
    ];
    for (text, field) in cases {
        match Job::from_toml_str(text) {
            Err(e) => assert_eq!(e.field, field, "job {text:?}: {e}"),
            Ok(_) => panic!("job {text:?} was accepted"),
        }
    }
}
