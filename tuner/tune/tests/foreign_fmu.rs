//! Tuning a foreign Co-Simulation FMU: PiPlant (tests/fmu/pi_plant, C against the FMI 2.0
//! headers, built here by its build.sh), a PI loop on a first-order plant.
//!
//! Oracles: the FMU's own RK4 integrals of e² and u² (states of the model, integrated at
//! ≤ 1 ms) against the tuner's trapezoid over the communication points, whose error must fall
//! as step² (halving the step quarters it); the exact integral of a constant; an uninterrupted
//! run against a killed-and-resumed and a time-stopped-and-resumed one (bit for bit); one
//! thread against two. Names the FMU lacks, or of the wrong type or causality, are refused
//! naming the job's key. The optimum itself is checked against scipy in
//! tests/python/test_foreign_fmu.py.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use quadform_tune::error::Refusal;
use quadform_tune::foreign::{assess, tune_foreign, ForeignFmu, ForeignJob, ForeignSummary};
use quadform_tune::{RunOptions, SearchStatus, TuneError, TuneRequest};

/// Builds PiPlant into `name` under the test directory (`extra`: build.sh's options).
fn build(name: &str, extra: &[&str]) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("foreign_fmu")
        .join(name);
    let status = Command::new("bash")
        .arg(root.join("tests/fmu/pi_plant/build.sh"))
        .arg(&out)
        .args(extra)
        .status()
        .expect("bash runs");
    assert!(status.success(), "tests/fmu/pi_plant/build.sh failed");
    out
}

/// PiPlant.fmu, built once per test process.
fn pi_plant() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| build("PiPlant.fmu", &[]))
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("foreign_fmu")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A job on PiPlant with `body` after the backend line.
fn job(body: &str) -> ForeignJob {
    let text = format!("backend = \"fmu:{}\"\n{body}", pi_plant().display());
    ForeignJob::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

const TUNE: &str = r#"
max_evals = 60
[solver]
particles = 6
[fmu]
stop_time = 5.0
step = 0.05
[fmu.params]
kp = [0.0, 10.0]
ki = [0.0, 5.0]
[fmu.figures.ise]
variable = "e"
of = "integral_square"
[fmu.figures.effort]
variable = "u"
of = "integral_square"
weight = 0.1
[fmu.cases.step]
r = 1.0
[fmu.cases.half]
r = 0.5
x0 = 0.2
[fmu.validation.large]
r = 2.0
"#;

fn request(dir: &Path, resume: bool) -> TuneRequest {
    TuneRequest {
        options: RunOptions {
            dir: dir.to_path_buf(),
            resume,
            checkpoint_interval: Duration::ZERO,
            ..RunOptions::default()
        },
        write_fmu: None,
        command: "test".into(),
        threads: 1,
        began: Instant::now(),
        notify: |_| {},
        pick: quadform_tune::front::Pick::Knee,
    }
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap()
}

fn same(a: &ForeignSummary, b: &ForeignSummary) {
    assert_eq!(a.job_hash, b.job_hash);
    assert_eq!(a.evaluations, b.evaluations);
    assert_eq!(
        a.best, b.best,
        "the result is the uninterrupted run's, bit for bit"
    );
    assert_eq!(a.start, b.start);
    assert_eq!(a.validation, b.validation);
}

#[test]
fn the_trapezoid_figures_converge_to_the_fmus_own_integrals_as_step_squared() {
    let figures = r#"
[fmu.params]
kp = [0.0, 10.0]
[fmu.figures.ise]
variable = "e"
of = "integral_square"
[fmu.figures.ise_rk4]
variable = "ise"
of = "final"
[fmu.figures.isu]
variable = "u"
of = "integral_square"
[fmu.figures.isu_rk4]
variable = "isu"
of = "final"
[fmu.figures.r]
variable = "r"
of = "integral"
[fmu.figures.abs_e]
variable = "e"
of = "integral_abs"
[fmu.figures.int_e]
variable = "e"
of = "integral"
[fmu.cases.step]
r = 1.5
"#;
    let mut errors = Vec::new();
    for step in [0.04, 0.02, 0.01] {
        // 7.3 s is no multiple of the step: the last step is shorter.
        let j = job(&format!("[fmu]\nstop_time = 7.3\nstep = {step}\n{figures}"));
        let fmu = ForeignFmu::bind(&j).unwrap();
        let a = assess(&j, &fmu, &[2.5]);
        assert_eq!(a.failures, 0, "{:?}", a.cases);
        let f = &a.cases[0].figures;
        // Figures by name, sorted: abs_e, int_e, ise, ise_rk4, isu, isu_rk4, r.
        let [abs_e, int_e, ise, ise_rk4, isu, isu_rk4, r] =
            [f[0], f[1], f[2], f[3], f[4], f[5], f[6]];
        // ∫ 1.5 dt over 7.3 s, exact up to rounding.
        assert!((r - 1.5 * 7.3).abs() < 1e-12, "∫r dt = {r}");
        // With kp alone x rises monotonically from 0 to K·kp·r/(1 + K·kp) < r: e > 0
        // throughout, so ∫|e| and ∫e are the same sums.
        assert!(int_e > 0.0);
        assert_eq!(abs_e, int_e);
        errors.push(((ise - ise_rk4).abs(), (isu - isu_rk4).abs()));
        assert!((ise - ise_rk4).abs() < 1e-2 * ise_rk4, "{ise} vs {ise_rk4}");
    }
    for w in errors.windows(2) {
        for (coarse, fine, what) in [(w[0].0, w[1].0, "∫e²"), (w[0].1, w[1].1, "∫u²")] {
            let ratio = coarse / fine;
            assert!(
                (3.6..4.4).contains(&ratio),
                "{what}: halving the step divides the trapezoid error by {ratio}, not ≈ 4 \
                 ({errors:?})"
            );
        }
    }
}

#[test]
fn names_the_fmu_lacks_or_cannot_set_are_refused_with_the_jobs_key() {
    let base = |params: &str, figure: &str, case: &str| {
        job(&format!(
            "[fmu]\nstop_time = 1.0\nstep = 0.1\n[fmu.params]\n{params}\n\
             [fmu.figures.f]\nvariable = \"{figure}\"\nof = \"final\"\n[fmu.cases.c]\n{case}\n"
        ))
    };
    let cases = [
        (
            base("kq = [0, 1]", "e", ""),
            "fmu.params.kq",
            "\"kq\"",
            "Real parameter or input",
        ),
        (
            base("x = [0, 1]", "e", ""),
            "fmu.params.x",
            "\"x\"",
            "tau, K, kp, ki, r, x0",
        ),
        (
            base("kp = [0, 1]", "err", ""),
            "fmu.figures.f.variable",
            "\"err\"",
            "Real variable",
        ),
        (
            base("kp = [0, 1]", "e", "rr = 1.0"),
            "fmu.cases.c.rr",
            "\"rr\"",
            "parameter or input",
        ),
        (
            base("kp = [0, 1]", "e", "u = 1.0"),
            "fmu.cases.c.u",
            "\"u\"",
            "parameter or input",
        ),
        (
            base("kp = [0, 1]", "e", "r = true"),
            "fmu.cases.c.r",
            "true",
            "the variable is Real",
        ),
    ];
    for (j, field, value, allowed) in cases {
        match ForeignFmu::bind(&j) {
            Err(TuneError::Config(e)) => {
                assert_eq!(e.field, field, "{e}");
                assert_eq!(e.value, value, "{e}");
                assert!(e.allowed.contains(allowed), "{e}");
            }
            other => panic!("{field}: expected a refusal, got {other:?}"),
        }
    }
    let mut missing = base("kp = [0, 1]", "e", "");
    missing.fmu = "no/such.fmu".into();
    let e = ForeignFmu::bind(&missing).unwrap_err();
    assert!(matches!(e, TuneError::Backend { .. }), "{e}");
    assert!(
        e.to_string().contains("backend = \"fmu:no/such.fmu\""),
        "{e}"
    );
}

#[test]
fn a_failing_run_costs_the_penalty_and_names_the_fmus_message() {
    let j = job(
        "[fmu]\nstop_time = 1.0\nstep = 0.1\npenalty = 1e6\n[fmu.params]\ntau = [-1.0, 1.0]\n\
         [fmu.figures.f]\nvariable = \"e\"\nof = \"integral_square\"\n[fmu.cases.c]\n",
    );
    let fmu = ForeignFmu::bind(&j).unwrap();
    let a = assess(&j, &fmu, &[-0.5]);
    assert_eq!(a.failures, 1);
    assert_eq!(a.cost, 1e6);
    let err = a.cases[0].error.as_deref().unwrap();
    assert!(err.contains("fmi2ExitInitializationMode"), "{err}");
    assert!(err.contains("tau = -0.5: must be > 0"), "{err}");
    assert_eq!(assess(&j, &fmu, &[0.5]).failures, 0);
}

#[test]
fn a_killed_or_time_stopped_run_resumes_to_the_uninterrupted_result() {
    let j = job(TUNE);
    let whole_dir = scratch("whole");
    let whole = tune_foreign(&j, &request(&whole_dir, false)).unwrap();
    assert_eq!(whole.status, SearchStatus::Finished);
    assert!(
        whole.best.cost < whole.start.cost,
        "the search improves on the start"
    );
    assert_eq!(whole.names, ["ki", "kp"]);

    let dir = scratch("killed");
    let mut killed = request(&dir, false);
    killed.options.kill_after = Some(20);
    let stopped = std::panic::catch_unwind(|| tune_foreign(&j, &killed));
    assert!(stopped.is_err(), "the hook stops the run");
    // Without --resume the unfinished checkpoint is refused.
    match tune_foreign(&j, &request(&dir, false)) {
        Err(TuneError::Refused(Refusal::Unfinished { .. })) => {}
        other => panic!("expected a refusal, got {other:?}"),
    }
    let resumed = tune_foreign(&j, &request(&dir, true)).unwrap();
    same(&whole, &resumed);
    let (a, b) = (report(&whole_dir), report(&dir));
    for key in ["best", "start", "history", "figures", "cases", "job_hash"] {
        assert_eq!(a[key], b[key], "{key}");
    }
    let trace =
        |d: &Path| std::fs::read(d.join(format!("trace-{}.jsonl", whole.job_hash))).unwrap();
    assert_eq!(
        trace(&whole_dir),
        trace(&dir),
        "the trace continues where it was cut"
    );

    let dir = scratch("time-limit");
    let mut limited = request(&dir, false);
    limited.options.time_limit = Some(Duration::from_nanos(1));
    let first = tune_foreign(&j, &limited).unwrap();
    assert_eq!(first.status, SearchStatus::Stopped);
    assert!(first.evaluations < whole.evaluations);
    let mut rest = request(&dir, true);
    let mut sessions = 1;
    let last = loop {
        // Each session stops after its first iteration; resuming continues.
        rest.options.time_limit = Some(Duration::from_nanos(1));
        let s = tune_foreign(&j, &rest).unwrap();
        sessions += 1;
        if s.status == SearchStatus::Finished {
            break s;
        }
        assert!(sessions < 1000);
    };
    same(&whole, &last);

    // Finished and reported: a rerun is refused.
    match tune_foreign(&j, &request(&whole_dir, false)) {
        Err(TuneError::Refused(Refusal::Finished { .. })) => {}
        other => panic!("expected a refusal, got {other:?}"),
    }
    // The report names the figures and parameters.
    let r = report(&whole_dir);
    assert_eq!(r["kind"], "fmu");
    assert_eq!(r["fmu"]["model_name"], "PiPlant");
    assert_eq!(
        r["best"]["params"]["kp"],
        serde_json::json!(whole.best.params[1])
    );
    assert!(r["best"]["cases"]["half"]["figures"]["effort"].is_number());
    // The held-out case: a linear loop, so r = 2 costs exactly 4 × (r = 1)'s ∫e² and ∫u²
    // (from x0 = 0; rounding aside).
    let (vb, va) = whole.validation.as_ref().unwrap();
    assert_eq!(va.params, whole.best.params);
    assert_eq!(vb.params, whole.start.params);
    let step = &whole.best.cases[1];
    assert_eq!(step.case, "step");
    let large = &va.cases[0];
    for (l, s) in large.figures.iter().zip(&step.figures) {
        assert!((l - 4.0 * s).abs() < 1e-9 * l, "{l} vs 4 × {s}");
    }
    assert_eq!(
        r["validation"]["best"]["cases"]["large"]["cost"],
        serde_json::json!(large.cost)
    );
    let tuned = std::fs::read_to_string(whole_dir.join("tuned.toml")).unwrap();
    let t: toml::Table = toml::from_str(&tuned).unwrap();
    assert_eq!(t["kp"].as_float(), Some(whole.best.params[1]));
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let j = job(TUNE);
    let run = |threads: usize, name: &str| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let dir = scratch(name);
        pool.install(|| tune_foreign(&j, &request(&dir, false)).unwrap())
    };
    same(&run(1, "one-thread"), &run(2, "two-threads"));
}

#[test]
fn a_tuned_fmu_is_refused_for_a_foreign_fmu() {
    let j = job(TUNE);
    let dir = scratch("write-fmu");
    let mut r = request(&dir, false);
    r.write_fmu = Some(dir.join("tuned.fmu"));
    match tune_foreign(&j, &r) {
        Err(TuneError::Fmu { message, .. }) => {
            assert!(message.contains("does not repackage"), "{message}")
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert!(!dir.join("report.json").exists(), "refused before any work");
}

#[test]
fn a_co_simulation_only_fmu_runs_like_one_with_both_interfaces() {
    // The same model without the Model Exchange functions in its library.
    let cs_only = build("PiPlantCS.fmu", &["--cs-only"]);
    let full = job(TUNE);
    let mut lean = full.clone();
    lean.fmu = cs_only.clone();
    let (a, b) = (
        ForeignFmu::bind(&full).unwrap(),
        ForeignFmu::bind(&lean).unwrap(),
    );
    for x in [[0.5, 2.0], [3.0, 7.5]] {
        assert_eq!(assess(&full, &a, &x), assess(&lean, &b, &x));
    }
    // The library lacks exactly the ten Model Exchange functions.
    use quadform_fmi_import::{Api, Fmu, Interface};
    let fmu = Fmu::open(&cs_only).unwrap();
    let api = Api::load(&fmu.binary_path(Interface::CoSimulation).unwrap()).unwrap();
    assert_eq!(
        api.lacks(Interface::ModelExchange),
        Some("fmi2EnterEventMode")
    );
    assert_eq!(api.lacks(Interface::CoSimulation), None);
    assert_eq!(api.missing.len(), 10, "{:?}", api.missing);
}

#[test]
fn a_shorter_last_step_is_refused_for_an_fmu_without_variable_steps() {
    // PiPlant repackaged with canHandleVariableCommunicationStepSize="false".
    let src = std::fs::File::open(pi_plant()).unwrap();
    let mut zin = zip::ZipArchive::new(src).unwrap();
    let fixed = pi_plant().with_file_name("PiPlantFixedStep.fmu");
    let mut zout = zip::ZipWriter::new(std::fs::File::create(&fixed).unwrap());
    for i in 0..zin.len() {
        let mut f = zin.by_index(i).unwrap();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut bytes).unwrap();
        if f.name() == "modelDescription.xml" {
            let xml = String::from_utf8(bytes).unwrap().replace(
                "canHandleVariableCommunicationStepSize=\"true\"",
                "canHandleVariableCommunicationStepSize=\"false\"",
            );
            bytes = xml.into_bytes();
        }
        zout.start_file(f.name(), zip::write::SimpleFileOptions::default())
            .unwrap();
        std::io::Write::write_all(&mut zout, &bytes).unwrap();
    }
    zout.finish().unwrap();
    let body = |stop: &str| {
        format!(
            "[fmu]\nstop_time = {stop}\nstep = 0.1\n[fmu.params]\nkp = [0, 1]\n\
             [fmu.figures.f]\nvariable = \"e\"\nof = \"final\"\n[fmu.cases.c]\n"
        )
    };
    let mut uneven = job(&body("1.05"));
    uneven.fmu = fixed.clone();
    match ForeignFmu::bind(&uneven) {
        Err(TuneError::Config(e)) => {
            assert_eq!(e.field, "fmu.step");
            assert!(
                e.allowed.contains("must divide fmu.stop_time = 1.05"),
                "{e}"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    // 1.0 s in steps of 0.1 s: ten equal steps, accepted.
    let mut even = job(&body("1.0"));
    even.fmu = fixed;
    ForeignFmu::bind(&even).unwrap();
}
