//! The formation as a sensitivity target (design §12): design rows map onto the documented
//! scenario keys (checked against scenarios built key by key with `Scenario::set`), the outputs
//! are the per-case formation RMSE and their mean (checked against direct simulations), invalid
//! rows are refused at plan time naming the row and key, and diverged runs get the penalty.

use quadform_model::metrics::Metrics;
use quadform_model::{Scenario, SimError, Simulation};
use quadform_sensitivity::model::{default_job, default_job_toml, formation_rmse};
use quadform_sensitivity::{
    plan, Evaluator, Job, Method, ModelEvaluator, Morris, SensitivityError, SensitivityMethod,
    Silent, Target, DIVERGED_RMSE,
};

use crate::fixtures::job;

fn evaluator(job: &Job) -> ModelEvaluator {
    let r = job.resolve().expect("resolve");
    let Target::Model(m) = &r.target else {
        panic!("model target")
    };
    ModelEvaluator::new(m, &r.factors, &r.outputs).expect("evaluator")
}

const MAPPING_JOB: &str = r#"
method = "oat"
levels = 3
[[factors]]
name = "shift_xy"
lo = -1.0
hi = 1.0
[[factors]]
name = "width_att_de"
lo = 0.5
hi = 1.5
[[factors]]
name = "kp_max_z"
lo = 2.0
hi = 3.0
[target.model]
scenarios = ["nominal", "wind"]
seeds = [7, 9]
duration = 4.0
[target.model.set]
"pid.z.kp" = 2.0
"disturbance.noise_scale" = 0.5
[[target.model.factors]]
factor = "shift_xy"
parameter = "center_shift"
channels = ["x", "y"]
[[target.model.factors]]
factor = "width_att_de"
parameter = "width_scale"
channels = ["roll", "pitch", "yaw"]
inputs = ["de"]
[[target.model.factors]]
factor = "kp_max_z"
parameter = "kp_max"
channels = ["z"]
"#;

/// The scenario of one run built the long way: one `Scenario::set` per key.
fn by_hand(row: &[f64], kind: &str, seed: u64) -> Scenario {
    let mut s = Scenario::default();
    s.set("pid.z.kp", "2.0").expect("pid");
    s.set("disturbance.noise_scale", "0.5")
        .expect("noise_scale");
    s.set("duration", "4.0").expect("duration");
    s.set("seed", &seed.to_string()).expect("seed");
    s.set("disturbance.kind", &format!("\"{kind}\""))
        .expect("kind");
    for ch in ["x", "y"] {
        for input in ["e_mf", "de_mf"] {
            s.set(
                &format!("fuzzy.{ch}.{input}.shift"),
                &format!("{:?}", row[0]),
            )
            .expect("shift");
        }
    }
    for ch in ["roll", "pitch", "yaw"] {
        s.set(&format!("fuzzy.{ch}.de_mf.width"), &format!("{:?}", row[1]))
            .expect("width");
    }
    s.set("fuzzy.z.kp_max", &format!("{:?}", row[2]))
        .expect("kp_max");
    s
}

#[test]
fn rows_map_onto_the_documented_scenario_keys() {
    let job = job(MAPPING_JOB);
    let ev = evaluator(&job);
    // nominal once (first seed), wind once per seed.
    assert_eq!(ev.runs_per_row(), 3);
    let row = [-0.4, 1.3, 2.75];
    let got = ev.scenarios(&row).expect("valid row");
    let want = [
        by_hand(&row, "nominal", 7),
        by_hand(&row, "wind", 7),
        by_hand(&row, "wind", 9),
    ];
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g, w);
    }
    // What did not move kept the preset's value: z MFs, the e input of the attitude MFs.
    let s = &got[0];
    assert_eq!(s.fuzzy.z.e_mf, Scenario::default().fuzzy.z.e_mf);
    assert_eq!(s.fuzzy.roll.e_mf.width, 1.0);
    assert_eq!(s.fuzzy.roll.de_mf.width, 1.3);
    assert_eq!(s.fuzzy.x.de_mf.shift, -0.4);
    assert_eq!(s.fuzzy.z.kp_min, Scenario::default().fuzzy.z.kp_min);
    // Default outputs: the mean, then one per case.
    assert_eq!(
        job.resolve().expect("resolve").outputs,
        ["rmse.mean", "rmse.nominal", "rmse.wind"]
    );
}

#[test]
fn a_patch_is_validated_once_so_key_order_does_not_matter() {
    // kp_min = 2.5 is above the preset's z kp_max = 2; applied one key at a time in this order
    // it would be refused, as one patch with kp_max = 3 it is valid.
    let mut stepwise = Scenario::default();
    assert!(stepwise.set("fuzzy.z.kp_min", "2.5").is_err());
    let text = r#"
method = "morris"
trajectories = 2
[[factors]]
name = "kp_min_z"
lo = 2.5
hi = 2.6
[[factors]]
name = "kp_max_z"
lo = 3.0
hi = 3.1
[target.model]
scenarios = ["nominal"]
duration = 1.0
[[target.model.factors]]
factor = "kp_min_z"
parameter = "kp_min"
channels = ["z"]
[[target.model.factors]]
factor = "kp_max_z"
parameter = "kp_max"
channels = ["z"]
"#;
    let p = plan(&job(text)).expect("every row valid as one patch");
    let ev = evaluator(&job(text));
    let s = ev.scenarios(&p.rows[0]).expect("valid");
    assert_eq!(
        (s[0].fuzzy.z.kp_min, s[0].fuzzy.z.kp_max),
        (p.rows[0][0], p.rows[0][1])
    );
}

fn formation(m: &Metrics) -> f64 {
    let r = m.aggregate.rmse;
    (r.x + r.y + r.z) / 3.0
}

#[test]
fn outputs_are_the_per_case_formation_rmse_and_their_mean() {
    let text = r#"
method = "oat"
levels = 2
outputs = ["rmse.noise", "rmse.mean", "rmse.nominal"]
[[factors]]
name = "overlap_z"
lo = 0.5
hi = 1.0
[target.model]
scenarios = ["nominal", "noise"]
seeds = [3, 4]
duration = 3.0
[[target.model.factors]]
factor = "overlap_z"
parameter = "overlap_ratio"
channels = ["z"]
"#;
    let job = job(text);
    let ev = evaluator(&job);
    let row = [0.5];
    let y = ev.eval_row(&row).expect("valid");
    // Direct simulations of the same runs.
    let run = |kind: &str, seed: u64| {
        let mut s = Scenario::default();
        s.set("duration", "3.0").expect("duration");
        s.set("seed", &seed.to_string()).expect("seed");
        s.set("disturbance.kind", &format!("\"{kind}\""))
            .expect("kind");
        s.set("fuzzy.z.e_mf.overlap", "0.5").expect("overlap");
        s.set("fuzzy.z.de_mf.overlap", "0.5").expect("overlap");
        let m = Simulation::new(&s).expect("sim").run().expect("run");
        formation(&m)
    };
    let nominal = run("nominal", 3);
    let noise = (run("noise", 3) + run("noise", 4)) / 2.0;
    let mean = (nominal + noise) / 2.0;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(close(y[0], noise), "{} vs {noise}", y[0]);
    assert!(close(y[1], mean), "{} vs {mean}", y[1]);
    assert!(close(y[2], nominal), "{} vs {nominal}", y[2]);
    // The seeds matter for the noisy case (else the mean over seeds would be untested).
    assert_ne!(run("noise", 3), run("noise", 4));
    // And the factor matters: the paper point gives another nominal value.
    let paper = ev.eval_row(&[1.0]).expect("valid");
    assert_ne!(paper[2], y[2]);
    assert_eq!(ev.diverged_runs(), 0);
}

#[test]
fn invalid_rows_are_refused_at_plan_time_naming_the_row_and_key() {
    // Overlap o needs (1 - o)/2 < w: with w down to 0.25, o up to 0.5 is invalid there.
    let text = r#"
method = "morris"
trajectories = 20
seed = 5
[[factors]]
name = "width_xy"
lo = 0.25
hi = 1.5
[[factors]]
name = "overlap_xy"
lo = 0.05
hi = 1.0
[target.model]
[[target.model.factors]]
factor = "width_xy"
parameter = "width_scale"
channels = ["x", "y"]
[[target.model.factors]]
factor = "overlap_xy"
parameter = "overlap_ratio"
channels = ["x", "y"]
"#;
    let job = job(text);
    let r = job.resolve().expect("resolve");
    // The first invalid row of the same design, found independently from the constraint.
    let rows = Morris {
        trajectories: 20,
        levels: 4,
    }
    .rows(&r.factors, 5);
    let first_bad = rows
        .iter()
        .position(|x| (1.0 - x[1]) / 2.0 >= x[0])
        .expect("the design has an invalid row");
    let err = plan(&job).expect_err("invalid rows");
    match &err {
        SensitivityError::Row { row, source, .. } => {
            assert_eq!(*row, first_bad);
            assert_eq!(source.field, "fuzzy.x.e_mf.overlap");
        }
        other => panic!("expected a row error, got {other}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains(&format!("row {first_bad} (width_xy = ")),
        "{msg}"
    );
}

#[test]
fn bad_model_targets_name_the_field() {
    let base = r#"
method = "morris"
[[factors]]
name = "shift_z"
lo = -1.0
hi = 1.0
[target.model]
"#;
    let spec = "[[target.model.factors]]\nfactor = \"shift_z\"\nparameter = \"center_shift\"\nchannels = [\"z\"]\n";
    let cases: [(&str, &str, &str); 9] = [
        ("preset = \"fancy\"\n", "", "target.model.preset"),
        ("scenarios = []\n", "", "target.model.scenarios"),
        ("seeds = [1, 1]\n", "", "target.model.seeds"),
        ("duration = 0.0\n", "", "target.model.duration"),
        (
            "[target.model.set]\n\"seed\" = 3\n",
            "",
            "target.model.set.\"seed\"",
        ),
        (
            "[target.model.set]\n\"fuzzy.z.e_mf.shift\" = 0.5\n",
            "",
            "target.model.factors[0]",
        ),
        (
            "[target.model.set]\n\"fuzzy.z.kp_mx\" = 2.5\n",
            "",
            "fuzzy.z.kp_mx",
        ),
        ("", "inputs = [\"e\"]\nparameter2 = 1\n", "parameter2"),
        ("", "", "outputs[0]"),
    ];
    for (i, (model, extra, field)) in cases.iter().enumerate() {
        let outputs = if i == 8 {
            "outputs = [\"energy\"]\n"
        } else {
            ""
        };
        let text = format!("{outputs}{base}{model}{spec}{extra}");
        let err = Job::from_toml(&text)
            .and_then(|j| plan(&j).map(|_| ()))
            .expect_err(&format!("should fail: {text}"));
        assert!(
            err.to_string().contains(field),
            "error for case {i} does not name `{field}`: {err}"
        );
    }
    // inputs on a gain bound is refused.
    let text = format!(
        "{base}[[target.model.factors]]\nfactor = \"shift_z\"\nparameter = \"kp_max\"\nchannels = [\"z\"]\ninputs = [\"e\"]\n"
    );
    let err = Job::from_toml(&text).expect_err("inputs on a gain");
    assert!(
        err.to_string().contains("target.model.factors[0].inputs"),
        "{err}"
    );
}

#[test]
fn diverged_runs_count_as_the_penalty() {
    let diverged: Result<Metrics, SimError> = Err(SimError::Diverged {
        time: 3.0,
        vehicle: 2,
        what: "left the envelope".into(),
    });
    assert_eq!(formation_rmse(&diverged), None);
    let mut m = Simulation::new(&{
        let mut s = Scenario::default();
        s.set("duration", "0.5").expect("duration");
        s
    })
    .expect("sim")
    .run()
    .expect("run");
    assert_eq!(formation_rmse(&Ok(m.clone())), Some(formation(&m)));
    m.aggregate.rmse.y = f64::NAN;
    assert_eq!(formation_rmse(&Ok(m)), None, "non-finite metrics");
    const { assert!(DIVERGED_RMSE > 10.0 && DIVERGED_RMSE < 1e6) };
}

#[test]
fn the_built_in_job_is_the_paper_mfs_per_channel_group() {
    for method in [Method::Oat, Method::Morris, Method::Sobol] {
        let job = default_job(method).expect("built-in job");
        assert_eq!(job.method, method);
        let r = job.resolve().expect("resolve");
        let names: Vec<&str> = r.factors.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "shift_xy",
                "width_xy",
                "overlap_xy",
                "shift_z",
                "width_z",
                "overlap_z",
                "shift_att",
                "width_att",
                "overlap_att"
            ]
        );
        let Target::Model(m) = &r.target else {
            panic!("model target")
        };
        assert_eq!(m.preset, "paper");
        // Every factor drives both inputs of every channel of its group.
        let keys: Vec<String> = m.factors.iter().flat_map(|s| s.keys()).collect();
        assert_eq!(keys.len(), 3 * (2 + 1 + 3) * 2);
        assert!(keys.contains(&"fuzzy.yaw.de_mf.overlap".to_string()));
        // The text round-trips through the TOML writer (what `job.toml` holds).
        let back = Job::from_toml(&toml::to_string(&job).expect("toml")).expect("parse");
        assert_eq!(back, job);
        assert!(default_job_toml(method).contains("[[target.model.factors]]"));
    }
    // The OAT job sweeps around the paper point, which the evaluator maps to the preset.
    let job = default_job(Method::Oat).expect("oat job");
    let ev = evaluator(&job);
    let nominal = job.nominal.clone().expect("nominal");
    let s = ev.scenarios(&nominal).expect("valid");
    let mut paper = Scenario::default();
    paper.set("duration", "30.0").expect("duration");
    assert_eq!(s[0], paper, "the paper point is the untouched preset");
    // Every row of the built-in designs is valid (plan checks them all).
    for method in [Method::Oat, Method::Morris, Method::Sobol] {
        plan(&default_job(method).expect("job")).expect("all rows valid");
    }
}

#[test]
fn a_row_made_invalid_after_planning_fails_the_evaluation() {
    // The rows are not hashed: a plan whose row was edited to an invalid overlap still loads,
    // and the evaluation counts that row, writes NaN for it and fails naming it.
    let text = r#"
method = "oat"
levels = 2
[[factors]]
name = "overlap_z"
lo = 0.5
hi = 1.0
[target.model]
scenarios = ["nominal"]
duration = 0.2
[[target.model.factors]]
factor = "overlap_z"
parameter = "overlap_ratio"
channels = ["z"]
"#;
    let mut p = plan(&job(text)).expect("plan");
    p.rows[1][0] = 0.0;
    p.check().expect("still a consistent plan");
    let ev = Evaluator::new(&p).expect("evaluator");
    assert_eq!(ev.simulations_per_row(), Some(1));
    let err = ev.evaluate(&p, &Silent).expect_err("invalid row");
    match &err {
        SensitivityError::InvalidRows { count: 1, first } => {
            assert!(
                first.starts_with("overlap_z = 0: fuzzy.z.e_mf.overlap = 0"),
                "{first}"
            )
        }
        other => panic!("expected invalid rows, got {other}"),
    }
    // The NaN output is what the analysis would refuse.
    assert!(ev.eval(&p.rows[1]).iter().all(|y| y.is_nan()));
    assert!(ev.eval(&p.rows[0]).iter().all(|y| y.is_finite()));
}
