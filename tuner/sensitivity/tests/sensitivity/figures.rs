//! Outputs by figure path: a row's figure outputs checked against the runs simulated one by one
//! and read from the model's metrics fields directly (brute force, not through the JSON
//! accessor), the link keys as factors, and bad output names refused naming the output.

use quadform_model::disturbance::DisturbanceKind;
use quadform_model::{Scenario, Simulation};
use quadform_sensitivity::{plan, Job, Target};

use crate::fixtures::job;

/// A two-factor job (the link delay and the wind) over the nominal and wind cases, two seeds.
fn figure_job(outputs: &str) -> String {
    format!(
        r#"
method = "sobol"
samples = 4
seed = 9
outputs = {outputs}
[[factors]]
name = "delay"
distribution = "discrete"
values = [0.0, 0.1, 0.3]
[[factors]]
name = "wind"
lo = 2.0
hi = 6.0
[target.model]
scenarios = ["nominal", "wind"]
seeds = [3, 4]
duration = 1.5
[[target.model.factors]]
factor = "delay"
key = "formation.link.delay"
[[target.model.factors]]
factor = "wind"
key = "disturbance.wind.w20"
"#
    )
}

fn evaluator(job: &Job) -> quadform_sensitivity::ModelEvaluator {
    let p = plan(job).expect("plan");
    let Target::Model(m) = &p.target else {
        panic!("model target")
    };
    quadform_sensitivity::ModelEvaluator::new(m, &p.factors, &p.outputs).expect("evaluator")
}

/// Oracle: brute force. The evaluator's outputs for a row equal the runs of that row (nominal
/// once, wind at seeds 3 and 4) simulated one by one, with each figure taken from the
/// `Metrics` struct's own fields and reduced by hand: the mean over all runs, the max, the min
/// over the wind runs, and the formation RMSE as before.
#[test]
fn figure_outputs_are_the_runs_figures_reduced() {
    let outputs = r#"["formation.min_distance", "max(effort.energy)",
        "min(formation.min_distance@wind)", "mean(aggregate.rmse.z@nominal)",
        "formation.near_miss_time", "rmse.mean"]"#;
    let j = job(&figure_job(outputs));
    let ev = evaluator(&j);
    let row = [0.3, 5.0];
    let got = ev.eval_row(&row).unwrap();
    let scenarios = ev.scenarios(&row).unwrap();
    assert_eq!(scenarios.len(), 3);
    assert_eq!(scenarios[0].formation.link.delay, 0.3);
    let mut metrics = Vec::new();
    for s in &scenarios {
        // Built key by key from the defaults, as `quadform simulate --set` does.
        let mut by_hand = Scenario {
            duration: 1.5,
            seed: s.seed,
            ..Default::default()
        };
        by_hand.disturbance.kind = s.disturbance.kind;
        by_hand.set("formation.link.delay", "0.3").unwrap();
        by_hand.set("disturbance.wind.w20", "5.0").unwrap();
        assert_eq!(&by_hand, s);
        metrics.push(Simulation::new(s).unwrap().run().unwrap());
    }
    let wind: Vec<_> = scenarios
        .iter()
        .zip(&metrics)
        .filter(|(s, _)| s.disturbance.kind == DisturbanceKind::Wind)
        .map(|(_, m)| m)
        .collect();
    let min_d: Vec<f64> = metrics
        .iter()
        .map(|m| m.formation.min_distance.unwrap())
        .collect();
    let want = [
        min_d.iter().sum::<f64>() / 3.0,
        metrics
            .iter()
            .map(|m| m.effort.energy)
            .fold(f64::MIN, f64::max),
        wind.iter()
            .map(|m| m.formation.min_distance.unwrap())
            .fold(f64::MAX, f64::min),
        metrics[0].aggregate.rmse.z,
        metrics
            .iter()
            .map(|m| m.formation.near_miss_time)
            .sum::<f64>()
            / 3.0,
        (metrics[0].aggregate.rmse.mean()
            + (wind[0].aggregate.rmse.mean() + wind[1].aggregate.rmse.mean()) / 2.0)
            / 2.0,
    ];
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g.to_bits(), w.to_bits(), "output {i}: {g} vs {w}");
    }
    // The delay moves the figures (the factor reaches the model).
    let undelayed = ev.eval_row(&[0.0, 5.0]).unwrap();
    assert_ne!(undelayed[0], got[0]);
}

/// Oracle: the documented output grammar. Each bad name is refused when the job is planned,
/// naming the output's index, the name and why.
#[test]
fn bad_figure_outputs_name_the_output() {
    for (name, why) in [
        ("formation.nothing", "not a figure of a run report"),
        ("aggregate.step", "a group of figures"),
        ("max(effort.energy", "must end with `)`"),
        ("effort.energy@gale", "names no disturbance case"),
        (
            "effort.energy@noise",
            "is not one of target.model.scenarios",
        ),
        ("rmse.noise", "the listed cases"),
        ("uavs[3].rmse.x", "has 3 entries"),
    ] {
        let text = figure_job(&format!(r#"["rmse.mean", "{name}"]"#));
        let err = match Job::from_toml(&text).and_then(|j| plan(&j)) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(err.contains("outputs[1]"), "{name}: {err}");
        assert!(err.contains(name), "{name}: {err}");
        assert!(err.contains(why), "{name}: {err}");
    }
}

/// Oracle: the one-process run on one thread. The figure outputs of a link-and-wind job
/// evaluated on 3 threads, and as 2 shards merged, equal bit for bit the single-thread
/// evaluation, and so do their Sobol indices.
#[test]
fn figure_outputs_shard_and_thread_count_independently() {
    use quadform_sensitivity::{analyze, eval_shard, evaluate, merge_shards, Shard, Silent};

    let text = figure_job(r#"["min(formation.min_distance)", "effort.energy@wind"]"#)
        .replace("duration = 1.5", "duration = 0.5");
    let j = job(&text);
    let p = plan(&j).expect("plan");
    let ev = evaluator(&j);
    let f = |row: &[f64]| ev.eval(row);
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| evaluate(&p, f).expect("evaluate"))
    };
    let one = on(1);
    let bits = |v: &[Vec<f64>]| -> Vec<Vec<u64>> {
        v.iter()
            .map(|r| r.iter().map(|x| x.to_bits()).collect())
            .collect()
    };
    assert_eq!(bits(&on(3)), bits(&one));
    let dir = crate::fixtures::scratch("figure-shards");
    let paths: Vec<_> = (1..=2).map(|k| dir.join(format!("s{k}.jsonl"))).collect();
    for (k, path) in (1..=2).zip(&paths) {
        eval_shard(&p, Shard::new(k, 2).expect("shard"), path, f, &Silent).expect("shard");
    }
    let merged = merge_shards(&p, &paths).expect("merge");
    assert_eq!(bits(&merged), bits(&one));
    assert_eq!(
        analyze(&p, &merged).expect("analyze"),
        analyze(&p, &one).expect("analyze")
    );
    assert!(one.iter().all(|r| r.iter().all(|y| y.is_finite())));
}
