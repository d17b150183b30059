//! Jobs, plans and reports: bad jobs name the field, the model target's specs, the plan
//! file round trip and hash, the report keys.

use quadform_model::names::Named;
use quadform_sensitivity::{
    analyze, evaluate, plan, write_reports, Design, Evaluator, Job, JobRequest, JobSource, Method,
    ModelParameter, Plan, SensitivityError, Sobol, Target, TestFunction,
};

use crate::fixtures::{bits2, job, morris_job, plan_of, run_builtin, scratch, sobol_job};

#[test]
fn bad_job_toml_gives_an_error_naming_the_field() {
    let base = "[target]\nfunction = \"ishigami\"\n";
    let cases: &[(&str, &str)] = &[
        ("method = \"sobol\"\nsampels = 64\n", "sampels"),
        ("method = \"sobol\"\nsamples = 0\n", "samples"),
        ("method = \"sobol\"\nsamples = 100000\n", "samples"),
        ("method = \"sobol\"\nseed = \"one\"\n", "seed"),
        ("method = \"sobol\"\nconfidence = 1.5\n", "confidence"),
        ("method = \"sobol\"\nbootstrap = 1\n", "bootstrap"),
        ("method = \"sobol\"\ntrajectories = 4\n", "trajectories"),
        ("method = \"morris\"\nlevels = 3\n", "levels"),
        ("method = \"morris\"\ntrajectories = 1\n", "trajectories"),
        ("method = \"morris\"\nsamples = 64\n", "samples"),
        ("method = \"oat\"\nnominal = [0.0, 9.0, 0.0]\n", "nominal[1]"),
        ("method = \"oat\"\nnominal = [0.0]\n", "nominal"),
        ("method = \"sobel\"\n", "sobel"),
        ("samples = 64\n", "method"),
        ("method = \"sobol\"\noutputs = [\"y\", \"z\"]\n", "outputs"),
        (
            "method = \"sobol\"\n[[factors]]\nname = \"a\"\nlo = 0.0\nhi = 1.0\n[[factors]]\nname = \"b\"\nlo = 0.0\nhi = -1.0\n[[factors]]\nname = \"c\"\nlo = 0.0\nhi = 1.0\n",
            "factors[1].hi",
        ),
        (
            "method = \"sobol\"\n[[factors]]\nname = \"a\"\nlo = 0.0\nhi = 1.0\nwidth = 2\n",
            "width",
        ),
    ];
    for (head, field) in cases {
        let text = format!("{head}{base}");
        let err = Job::from_toml(&text).expect_err(&format!("should fail: {text}"));
        assert!(
            err.to_string().contains(field),
            "error for {head:?} does not name `{field}`: {err}"
        );
    }
    // A target table of an unknown function, and a missing target.
    let err = Job::from_toml("method = \"sobol\"\n[target]\nfunction = \"rosenbrock\"\n")
        .expect_err("unknown function");
    assert!(err.to_string().contains("rosenbrock"), "{err}");
    let err = Job::from_toml("method = \"sobol\"\n").expect_err("no target");
    assert!(err.to_string().contains("target"), "{err}");
}

const MODEL_JOB: &str = r#"
method = "morris"
trajectories = 4
outputs = ["rmse.mean", "rmse.wind"]
[[factors]]
name = "shift_xy"
lo = -0.5
hi = 0.5
[[factors]]
name = "width_att"
lo = 0.6
hi = 1.4
[target.model]
preset = "paper"
[[target.model.factors]]
factor = "shift_xy"
parameter = "center_shift"
channels = ["x", "y"]
[[target.model.factors]]
factor = "width_att"
parameter = "width_scale"
channels = ["roll", "pitch", "yaw"]
"#;

#[test]
fn model_target_parses_into_factor_specs() {
    let job = job(MODEL_JOB);
    let Target::Model(model) = &job.target else {
        panic!("model target")
    };
    assert_eq!(model.preset, "paper");
    assert_eq!(model.factors.len(), 2);
    assert_eq!(model.factors[1].parameter, Some(ModelParameter::WidthScale));
    assert_eq!(model.factors[1].channels.len(), 3);
    let plan = plan(&job).expect("plan");
    assert!(
        matches!(Evaluator::new(&plan), Ok(Evaluator::Model(_))),
        "the model is evaluated by ModelEvaluator"
    );
    assert_eq!(plan.outputs, ["rmse.mean", "rmse.wind"]);
    // Two outputs from a stand-in closure: two reports, in output order.
    let y = evaluate(&plan, |x: &[f64]| vec![x[0] * x[0], 3.0 * x[1]]).expect("evaluate");
    let a = analyze(&plan, &y).expect("analyze");
    let json = a.to_json();
    assert_eq!(json.as_array().map(|v| v.len()), Some(2));
    assert_eq!(json[1]["output"], "rmse.wind");
    assert!((json[1]["mu"][1].as_f64().expect("mu") - 3.0 * 0.8).abs() < 1e-12);

    // Specs must refer to job factors, and every factor must be driven.
    let bad = MODEL_JOB.replace("factor = \"width_att\"", "factor = \"width\"");
    let err = Job::from_toml(&bad).expect_err("unknown factor");
    assert!(
        err.to_string().contains("target.model.factors[1].factor"),
        "{err}"
    );
    let bad = MODEL_JOB.replace("channels = [\"x\", \"y\"]", "channels = [\"x\", \"w\"]");
    let err = Job::from_toml(&bad).expect_err("unknown channel");
    assert!(
        err.to_string().contains("channels") || err.to_string().contains("`w`"),
        "{err}"
    );
    // Wrong output count from the closure names the row.
    let err = evaluate(&plan, |_: &[f64]| vec![1.0]).expect_err("one output of two");
    assert!(
        matches!(
            err,
            SensitivityError::OutputCount {
                row: 0,
                got: 1,
                expected: 2
            }
        ),
        "{err}"
    );
}

#[test]
fn plan_round_trips_through_json_and_refuses_edits() {
    let dir = scratch("plan");
    let plan = plan_of(&sobol_job("ishigami", 32, 77));
    assert_eq!(plan.method(), Method::Sobol);
    assert!(matches!(
        plan.design,
        Design::Sobol(Sobol {
            samples: 32,
            second_order: false
        })
    ));
    let path = dir.join("plan.json");
    plan.save(&path).expect("save");
    let back = Plan::load(&path).expect("load");
    assert_eq!(bits2(&back.rows), bits2(&plan.rows));
    assert_eq!(back, plan);
    let text = std::fs::read_to_string(&path).expect("read");
    let json: serde_json::Value = serde_json::from_str(&text).expect("json");
    assert_eq!(json["method"], "sobol");
    assert_eq!(json["samples"], 32);
    // Same job, same hash and rows; another seed changes both.
    assert_eq!(plan_of(&sobol_job("ishigami", 32, 77)), plan);
    let edited = text.replace("\"seed\": 77", "\"seed\": 78");
    assert!(
        Plan::from_json(&edited).is_err(),
        "hash must catch an edited seed"
    );
}

#[test]
fn reports_have_the_issue_keys() {
    let plan = plan_of(&sobol_job("ishigami", 64, 1));
    let a = run_builtin(&plan);
    let json = a.to_json();
    for key in [
        "method",
        "factors",
        "S1",
        "S1_conf",
        "ST",
        "ST_conf",
        "evaluations",
    ] {
        assert!(json.get(key).is_some(), "sobol report lacks {key}: {json}");
    }
    assert_eq!(json["method"], "sobol");
    assert_eq!(json["evaluations"], 64 * 5);
    assert_eq!(json["factors"][2], "x3");
    let md = a.to_markdown();
    assert!(
        md.contains("| factor | S1 | ± | ST | ± |") && md.contains("| x2 |"),
        "{md}"
    );

    let plan = plan_of(&morris_job("ishigami", 6, 4, 1));
    let json = run_builtin(&plan).to_json();
    for key in [
        "method",
        "factors",
        "mu",
        "mu_star",
        "sigma",
        "mu_star_conf",
        "evaluations",
    ] {
        assert!(json.get(key).is_some(), "morris report lacks {key}: {json}");
    }
    assert_eq!(json["evaluations"], 6 * 4);
}

#[test]
fn every_registered_method_plans_analyses_and_writes_its_reports() {
    let dir = scratch("methods");
    for choice in Method::CHOICES {
        let method = choice.value;
        let mut job = Job::function(method, TestFunction::Ishigami);
        job.set_design_size(16);
        let plan = plan(&job).expect("plan");
        assert_eq!(plan.method(), method);
        assert_eq!(plan.rows.len(), plan.design.row_count(3), "{}", choice.name);
        // The design is stored under the method's name and reads back equal.
        let text = plan.to_json();
        let json: serde_json::Value = serde_json::from_str(&text).expect("plan json");
        assert_eq!(json["method"], choice.name);
        assert_eq!(Plan::from_json(&text).expect("plan back"), plan);

        let analysis = run_builtin(&plan);
        assert_eq!((analysis.method(), analysis.len()), (method, 1));
        assert_eq!(analysis.to_json()["method"], choice.name);
        let out = dir.join(choice.name);
        let written = write_reports(&out, &plan, &analysis).expect("reports");
        let png = format!("{}.png", choice.name);
        assert_eq!(
            written,
            [
                out.join("report.json"),
                out.join("report.md"),
                out.join(&png)
            ]
        );
        let report = std::fs::read_to_string(&written[0]).expect("report.json");
        assert_eq!(report, analysis.to_json_string() + "\n");
        let md = std::fs::read_to_string(&written[1]).expect("report.md");
        assert!(
            md.starts_with(&format!("# Sensitivity analysis ({})\n", choice.name))
                && md.contains(&analysis.to_markdown())
                && md.ends_with(&format!("![{} plot]({png})\n", choice.name)),
            "{md}"
        );
        let image = std::fs::read(&written[2]).expect("plot");
        assert!(image.starts_with(b"\x89PNG"), "{png} is no PNG");
    }
}

#[test]
fn a_job_request_overrides_its_source() {
    let request = |source: JobSource, method: Option<Method>, design_size: Option<usize>| {
        JobRequest {
            source,
            method,
            design_size,
            seed: Some(9),
        }
        .job()
    };
    // The design size goes to the method's own key.
    let job = request(JobSource::Builtin, Some(Method::Sobol), Some(32)).expect("sobol");
    assert_eq!(
        (job.method, job.samples, job.seed),
        (Method::Sobol, Some(32), Some(9))
    );
    let job = request(JobSource::Builtin, Some(Method::Oat), Some(7)).expect("oat");
    assert_eq!((job.levels, job.samples), (Some(7), None));
    let function = JobSource::Function(TestFunction::SobolG);
    let job = request(function, None, Some(12)).expect("morris");
    assert_eq!(
        (job.method, job.trajectories, job.factors.len()),
        (Method::DEFAULT, Some(12), 0)
    );
    assert_eq!(job.target, Target::Function(TestFunction::SobolG));
    // A file's key that does not apply to the method asked for is refused; a missing file
    // names itself.
    let dir = scratch("request");
    let path = dir.join("job.toml");
    std::fs::write(&path, sobol_job("ishigami", 64, 1)).expect("write job");
    let err = request(JobSource::File(path.clone()), Some(Method::Morris), None)
        .expect_err("samples for morris");
    assert!(
        err.to_string()
            .contains("samples = 64: does not apply to method = \"morris\""),
        "{err}"
    );
    let job = request(JobSource::File(path), None, Some(16)).expect("file");
    assert_eq!((job.method, job.samples), (Method::Sobol, Some(16)));
    let missing = dir.join("none.toml");
    let err = request(JobSource::File(missing.clone()), None, None).expect_err("missing");
    assert!(
        matches!(&err, SensitivityError::Io { path, .. } if *path == missing),
        "{err}"
    );
}
