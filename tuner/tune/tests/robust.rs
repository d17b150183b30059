//! Robust tuning over sampled plants (design §11, `[uncertainty]`): a job over ±10 % mass and
//! inertia starting from the nominal-tuned `tuned` preset reports mean and worst-case costs on
//! fresh validation plants, its validation worst case is no worse than the preset's on the
//! same samples, and one sample's reported cost is recomputed here from its definition with the
//! model's `Simulation` directly (RMSE per run over the PID's on the same plant). A constraint
//! must hold on the sampled plants as well as on the nominal one.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use quadform_model::disturbance::DisturbanceKind;
use quadform_model::preset::Preset;
use quadform_model::report::RunReport;
use quadform_model::{Scenario, Simulation};
use quadform_tune::job::Job;
use quadform_tune::{tune, Notice, RunOptions, TuneRequest};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("tune_robust")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const JOB: &str = r#"
max_evals = 30
preset = "tuned"
[training]
scenarios = ["nominal", "noise"]
seeds = [5]
duration = 6.0
[validation]
scenarios = ["nominal", "noise"]
seeds = [7]
duration = 6.0
[solver]
particles = 6
[params.xy]
kp_min = [0.2, 4.0]
kd_min = [0.3, 4.0]
[params.z]
kp_min = [0.3, 4.0]
kd_min = [0.5, 5.0]
[uncertainty]
samples = 4
validation_samples = 6
aggregate = "worst"
[uncertainty.parameters]
"plant.m" = { relative = 0.1 }
"plant.ixx" = { relative = 0.1 }
"plant.iyy" = { relative = 0.1 }
"plant.izz" = { relative = 0.1 }
"#;

fn ignore(_: &Notice) {}

/// A two-thread run in `dir` that checkpoints every evaluation and shows nothing.
fn request(dir: &Path) -> TuneRequest {
    TuneRequest {
        options: RunOptions {
            dir: dir.to_path_buf(),
            checkpoint_interval: Duration::ZERO,
            ..RunOptions::default()
        },
        write_fmu: None,
        command: "test".into(),
        threads: 2,
        began: Instant::now(),
        notify: ignore,
        pick: quadform_tune::front::Pick::Knee,
    }
}

/// Mean RMSE over x, y, z of one run of `s` on case `kind`, seed `seed`, 6 s.
fn rmse(s: &Scenario, kind: DisturbanceKind, seed: u64) -> f64 {
    let mut s = s.clone();
    s.disturbance.kind = kind;
    s.seed = seed;
    s.duration = 6.0;
    Simulation::new(&s)
        .unwrap()
        .run()
        .unwrap()
        .aggregate
        .rmse
        .mean()
}

#[test]
fn a_robust_job_reports_mean_and_worst_case_and_keeps_the_worst_case() {
    let dir = scratch("mass-inertia");
    let job = Job::from_toml_str(JOB).unwrap();
    let request = request(&dir);
    let done = tune(&job, &request).unwrap();
    let r = done.robust.expect("a robust job reports its samples");
    assert_eq!(r.training_samples.len(), 4);
    assert_eq!(r.validation_samples.len(), 6);
    let nominal = Preset::Tuned.scenario().unwrap();
    for sample in r.training_samples.iter().chain(&r.validation_samples) {
        for (key, value) in sample {
            let (v, n) = (
                value.as_float().unwrap(),
                nominal.get(key).unwrap().as_float().unwrap(),
            );
            assert!(
                (v - n).abs() <= 0.1 * n * (1.0 + 1e-12),
                "{key} = {v}, nominal {n}"
            );
        }
    }
    assert_ne!(
        r.training_samples,
        r.validation_samples[..4].to_vec(),
        "fresh samples"
    );
    // The search starts at the preset and keeps its best: no worse on the training plants
    // (here it improves them: the xy gains of the nominal-tuned preset are not the robust ones).
    assert!(
        r.training.after.worst < r.training.before.worst,
        "{:?}",
        r.training
    );
    // Measured on the fresh plants, both ways.
    let v = &r.validation;
    assert_eq!(v.after.costs.len(), 6);
    assert!(v.after.mean <= v.after.worst && v.before.mean <= v.before.worst);
    assert!(
        v.after.worst <= v.before.worst,
        "validation worst case {} against the preset's {}",
        v.after.worst,
        v.before.worst
    );
    // The preset's cost on validation sample 1, from the definition: per case the run's RMSE
    // over the PID's on the same plant (one seed each), mean over the two cases.
    let plant = nominal.with_settings(&r.validation_samples[0]).unwrap();
    let mut pid = plant.clone();
    pid.controller = quadform_model::control::ControllerKind::Pid;
    let cost = [DisturbanceKind::Nominal, DisturbanceKind::Noise]
        .iter()
        .map(|&k| rmse(&plant, k, 7) / rmse(&pid, k, 7))
        .sum::<f64>()
        / 2.0;
    assert!(
        (cost - v.before.costs[0]).abs() <= 1e-12 * cost,
        "recomputed {cost}, reported {}",
        v.before.costs[0]
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(
        report["robustness"]["validation"]["after"]["worst"],
        v.after.worst
    );
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("## Robustness over sampled plants (cost aggregated by worst)"));
}

/// A job whose energy bound every candidate meets on the nominal plant but none on plants
/// 50–60 % heavier (hover thrust, so hover energy, grows with the mass) is infeasible: a robust
/// constraint holds on every sampled plant, not on the nominal one alone. Oracle: the bound is
/// set from the preset's own nominal energy, measured with the model's `Simulation` directly.
#[test]
fn a_constraint_that_fails_on_a_sampled_plant_makes_the_robust_job_infeasible() {
    let dir = scratch("infeasible-on-samples");
    let mut s = Preset::Tuned.scenario().unwrap();
    s.disturbance.kind = DisturbanceKind::Nominal;
    s.seed = 5;
    s.duration = 3.0;
    let metrics = Simulation::new(&s).unwrap().run().unwrap();
    let energy = RunReport::new(&s, metrics)
        .figure("effort.energy")
        .unwrap()
        .unwrap();
    let m = s.plant.m;
    let text = format!(
        r#"
max_evals = 8
preset = "tuned"
[training]
scenarios = ["nominal"]
seeds = [5]
duration = 3.0
[validation]
scenarios = ["nominal"]
seeds = [7]
duration = 3.0
[solver]
particles = 4
[params.z]
kp_min = [0.3, 4.0]
[[constraints]]
figure = "effort.energy"
max = {bound:e}
[uncertainty]
samples = 2
validation_samples = 2
[uncertainty.parameters]
"plant.m" = {{ range = [{lo:e}, {hi:e}] }}
"#,
        bound = 1.2 * energy,
        lo = 1.5 * m,
        hi = 1.6 * m
    );
    let job = Job::from_toml_str(&text).unwrap();
    let request = request(&dir);
    let done = tune(&job, &request).unwrap();
    let r = done.robust.as_ref().unwrap();
    assert!(!r.training.after.feasible && !r.validation.after.feasible);
    let f = done
        .feasible
        .expect("a constrained job says whether it is feasible");
    assert!(!f.met() && !f.training && !f.validation, "{f:?}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["robustness"]["training"]["after"]["feasible"], false);
    assert_eq!(report["constraints"]["feasible"], false);
    // The nominal plant alone would have passed it.
    assert_eq!(report["constraints"]["training"]["feasible"], true);
    assert_eq!(report["constraints"]["validation"]["feasible"], true);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("violates a constraint on a training sample plant"),
        "{md}"
    );
}

/// Bad `[uncertainty]` keys name the field, the value and what is allowed.
#[test]
fn bad_uncertainty_settings_name_the_field() {
    let u = "[uncertainty]\n";
    let cases = [
        (format!("{u}samples = 0\n[uncertainty.parameters]\n\"plant.m\" = {{ relative = 0.1 }}"), "uncertainty.samples"),
        (format!("{u}aggregate = \"median\"\n[uncertainty.parameters]\n\"plant.m\" = {{ relative = 0.1 }}"), "uncertainty.aggregate"),
        (format!("{u}level = 1.5\n[uncertainty.parameters]\n\"plant.m\" = {{ relative = 0.1 }}"), "uncertainty.level"),
        (format!("{u}[uncertainty.parameters]"), "uncertainty.parameters"),
        (format!("{u}[uncertainty.parameters]\n\"plant.mass\" = {{ relative = 0.1 }}"), "uncertainty.parameters.\"plant.mass\""),
        (format!("{u}[uncertainty.parameters]\n\"controller\" = {{ relative = 0.1 }}"), "uncertainty.parameters.\"controller\""),
        (format!("{u}[uncertainty.parameters]\n\"plant.m\" = {{ relative = 1.5 }}"), "uncertainty.parameters.\"plant.m\".relative"),
        (format!("{u}[uncertainty.parameters]\n\"plant.m\" = {{ relative = 0.1, sd_relative = 0.1 }}"), "uncertainty.parameters.\"plant.m\""),
        (format!("{u}[uncertainty.parameters]\n\"plant.m\" = {{ range = [1.0, 0.5] }}"), "uncertainty.parameters.\"plant.m\".range"),
        (format!("{u}[uncertainty.parameters]\n\"plant.m\" = {{ range = [-1.0, -0.5] }}"), "uncertainty.parameters"),
        (format!("{u}[uncertainty.parameters]\n\"plant.m\" = {{ spread = 0.1 }}"), "uncertainty.parameters.plant.m.spread"),
        ("preset = \"best\"".to_string(), "preset"),
    ];
    for (text, field) in &cases {
        match Job::from_toml_str(text) {
            Err(e) => assert_eq!(&e.field, field, "job {text:?}: {e}"),
            Ok(_) => panic!("job {text:?} was accepted"),
        }
    }
}
