//! The foreign-FMU job form (a job file with an `[fmu]` table): a good job reads back as itself
//! through its TOML form, the shared keys take the built-in defaults, and every bad value of a
//! new key is refused with its dotted key, the value as written and what is allowed.

use quadform_tune::foreign::ForeignJob;
use quadform_tune::job::Job;

const GOOD: &str = r#"
backend = "fmu:PiPlant.fmu"
max_evals = 40

[fmu]
stop_time = 10.0
step = 0.01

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

[fmu.cases.offset]
r = 2
x0 = 0.5

[fmu.validation.big]
r = 3.0
"#;

/// The good job with tables appended.
fn with(tables: &str) -> String {
    format!("{GOOD}\n{tables}\n")
}

/// The good job with top-level keys put first.
fn top(keys: &str) -> String {
    format!("{keys}\n{GOOD}")
}

/// The error of a job text (it must be refused).
fn refused(text: &str) -> quadform_model::ConfigError {
    match ForeignJob::from_toml_str(text) {
        Err(e) => e,
        Ok(j) => panic!("accepted:\n{text}\n{j:?}"),
    }
}

#[test]
fn a_good_job_reads_back_as_itself_with_the_shared_defaults() {
    let job = ForeignJob::from_toml_str(GOOD).unwrap();
    let quad = Job::default_job();
    assert_eq!(job.seed, quad.seed);
    assert_eq!(job.solver, quad.solver);
    assert_eq!(job.max_evals, 40);
    assert_eq!(job.time_limit, None);
    // Names sorted: the identity does not depend on the order keys are written in.
    let names: Vec<&str> = job.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["ki", "kp"]);
    let figures: Vec<(&str, f64)> = job
        .figures
        .iter()
        .map(|g| (g.name.as_str(), g.weight))
        .collect();
    assert_eq!(figures, [("effort", 0.1), ("ise", 1.0)]);
    assert_eq!(job.cases.len(), 2);
    assert_eq!(job.validation.len(), 1);
    assert_eq!(job.validation[0].name, "big");
    assert_eq!(job.penalty, 1e12);
    let again = ForeignJob::from_toml_str(&job.to_toml()).unwrap();
    assert_eq!(again, job);
    assert!(quadform_tune::foreign::is_foreign(&job.to_table()));
}

#[test]
fn every_bad_value_is_refused_with_its_key_value_and_range() {
    // (patch or whole text, field, a piece of the value as shown, a piece of what is allowed)
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            top("controller = \"pid\""),
            "controller",
            "pid",
            "allowed: backend",
        ),
        (
            with("[training]\nseeds = [1]"),
            "training",
            "seeds",
            "not a key of a job with an [fmu] table",
        ),
        (
            GOOD.replace("fmu:PiPlant.fmu", "native"),
            "backend",
            "native",
            "must be \"fmu:PATH\"",
        ),
        (
            GOOD.replace("backend = \"fmu:PiPlant.fmu\"", ""),
            "backend",
            "(missing)",
            "must be \"fmu:PATH\"",
        ),
        (
            GOOD.replace("stop_time = 10.0", "stop_time = \"long\""),
            "fmu.stop_time",
            "long",
            "must be a number in [0.000000001, 1000000000]",
        ),
        (
            GOOD.replace("stop_time = 10.0", "stop_time = -1.0"),
            "fmu.stop_time",
            "-1",
            "[0.000000001, 1000000000]",
        ),
        (
            GOOD.replace("stop_time = 10.0\n", ""),
            "fmu.stop_time",
            "(missing)",
            "must be a number",
        ),
        (
            GOOD.replace("step = 0.01", "step = 0.0"),
            "fmu.step",
            "0",
            "[0.000000000001, 1000000000]",
        ),
        (
            GOOD.replace("step = 0.01", "step = 20.0"),
            "fmu.step",
            "20",
            "at most fmu.stop_time = 10",
        ),
        (
            GOOD.replace("step = 0.01", "step = 1e-8"),
            "fmu.step",
            "0.00000001",
            "at most 1e8 communication steps",
        ),
        (
            GOOD.replace("step = 0.01", "step = 0.01\npenalty = 0.5"),
            "fmu.penalty",
            "0.5",
            "[1, ",
        ),
        (
            GOOD.replace("step = 0.01", "step = 0.01\naggregate = \"median\""),
            "fmu.aggregate",
            "median",
            "must be \"mean\" or \"max\"",
        ),
        (
            GOOD.replace("step = 0.01", "step = 0.01\nhorizon = 3"),
            "fmu.horizon",
            "3",
            "unknown key; allowed: stop_time, step",
        ),
        (
            GOOD.replace("kp = [0.0, 10.0]\nki = [0.0, 5.0]", ""),
            "fmu.params",
            "{}",
            "at least one FMU variable",
        ),
        (
            GOOD.replace("kp = [0.0, 10.0]", "kp = [10.0, 1.0]"),
            "fmu.params.kp",
            "[10.0, 1.0]",
            "lower < upper",
        ),
        (
            GOOD.replace("kp = [0.0, 10.0]", "kp = [0.0, \"x\"]"),
            "fmu.params.kp",
            "\"x\"",
            "[lower, upper]: two finite numbers",
        ),
        (
            GOOD.replace("kp = [0.0, 10.0]", "kp = 3.0"),
            "fmu.params.kp",
            "3",
            "[lower, upper]",
        ),
        (
            GOOD.replace("kp = [0.0, 10.0]", "\"k p\" = [0.0, nan]"),
            "fmu.params.\"k p\"",
            "nan",
            "finite",
        ),
        (
            GOOD.replace(
                "of = \"integral_square\"\n\n[fmu.figures.effort]",
                "of = \"rms\"\n\n[fmu.figures.effort]",
            ),
            "fmu.figures.ise.of",
            "rms",
            "must be \"integral\", \"integral_abs\", \"integral_square\" or \"final\"",
        ),
        (
            GOOD.replace("variable = \"e\"\n", ""),
            "fmu.figures.ise.variable",
            "(missing)",
            "name of a Real variable",
        ),
        (
            GOOD.replace("weight = 0.1", "weight = -1.0"),
            "fmu.figures.effort.weight",
            "-1",
            "[0, 1e12]",
        ),
        (
            GOOD.replace("weight = 0.1", "weight = \"light\""),
            "fmu.figures.effort.weight",
            "light",
            "[0, 1e12]",
        ),
        (
            GOOD.replace("weight = 0.1", "weight = 0.1\nscale = 2"),
            "fmu.figures.effort.scale",
            "2",
            "unknown key; allowed: variable, of, weight",
        ),
        (
            GOOD.replace(
                "of = \"integral_square\"\n\n[fmu.figures.effort]",
                "of = \"integral_square\"\nweight = 0\n\n[fmu.figures.effort]",
            )
            .replace("weight = 0.1", "weight = 0.0"),
            "fmu.figures",
            "effort",
            "at least one figure with weight > 0",
        ),
        (
            GOOD.replace("[fmu.figures.effort]", "[fmu.figures.effort]\n")
                .replace(
                    "[fmu.figures.ise]\nvariable = \"e\"\nof = \"integral_square\"\n",
                    "[fmu.figures]\nise = 3\n",
                ),
            "fmu.figures.ise",
            "3",
            "must be a table",
        ),
        (
            GOOD.replace(
                "r = 1.0\n\n[fmu.cases.offset]",
                "r = \"one\"\n\n[fmu.cases.offset]",
            ),
            "fmu.cases.step.r",
            "one",
            "finite number or a boolean",
        ),
        (
            GOOD.replace("x0 = 0.5", "kp = 2.0"),
            "fmu.cases.offset.kp",
            "2",
            "is searched (fmu.params.kp)",
        ),
        (
            GOOD.replace(
                "[fmu.cases.step]\nr = 1.0\n\n[fmu.cases.offset]\nr = 2\nx0 = 0.5\n",
                "[fmu.cases]\n",
            ),
            "fmu.cases",
            "{}",
            "at least one case",
        ),
        (
            GOOD.replace(
                "[fmu.cases.step]\nr = 1.0\n\n[fmu.cases.offset]\nr = 2\nx0 = 0.5\n",
                "[fmu.cases]\nstep = 1.0\n",
            ),
            "fmu.cases.step",
            "1",
            "must be a table of start values",
        ),
        (
            GOOD.replace(
                "[fmu.validation.big]\nr = 3.0",
                "[fmu.validation.big]\nki = 3.0",
            ),
            "fmu.validation.big.ki",
            "3",
            "is searched (fmu.params.ki)",
        ),
        (
            GOOD.replace("[fmu.validation.big]\nr = 3.0", "[fmu.validation]"),
            "fmu.validation",
            "{}",
            "at least one case: [fmu.validation.NAME]",
        ),
        (
            with("[solver]\nparticles = 1"),
            "solver.particles",
            "1",
            "[2, 1000]",
        ),
        (
            with("[solver]\nparticles = 50"),
            "max_evals",
            "40",
            ">= solver.particles = 50",
        ),
        (
            with("[solver]\nswarm = 3"),
            "solver.swarm",
            "3",
            "unknown key",
        ),
        (
            GOOD.replace("max_evals = 40", "max_evals = 0"),
            "max_evals",
            "0",
            "[1, 10000000]",
        ),
        (
            GOOD.replace("max_evals = 40", "max_evals = 40\ntime_limit = -5"),
            "time_limit",
            "-5",
            "[0, 1000000000]",
        ),
        (
            GOOD.replace("kp = [0.0, 10.0]", "\"pid.kp\" = [1.0, 1.0]"),
            "fmu.params.\"pid.kp\"",
            "[1.0, 1.0]",
            "lower < upper",
        ),
    ];
    for (text, field, value, allowed) in &cases {
        let e = refused(text);
        assert_eq!(&e.field, field, "{e}\n---\n{text}");
        assert!(
            e.value.contains(value),
            "value {:?} lacks {value:?}: {e}",
            e.value
        );
        assert!(
            e.allowed.contains(allowed),
            "allowed {:?} lacks {allowed:?}: {e}",
            e.allowed
        );
    }
}

#[test]
fn an_fmu_key_that_is_not_a_table_is_refused() {
    let e = refused("backend = \"fmu:a.fmu\"\nfmu = 3\n");
    assert_eq!(e.field, "fmu");
    assert_eq!(e.value, "3");
    assert!(e.allowed.contains("must be a table"), "{e}");
}
