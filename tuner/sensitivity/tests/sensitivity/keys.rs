//! Factors over any numeric scenario key, and factor distributions: a row's keys become one
//! patch (checked against scenarios built key by key with `Scenario::set`), unbounded
//! distributions on bounded keys are truncated to the key's valid range (checked against the
//! model's own validation at the bound and one number past it), the time grid and integer keys
//! take discrete values, bad keys and ranges are refused naming the factor, key and value, and
//! the designs follow the distributions (their moments in closed form).

use quadform_model::Scenario;
use quadform_sensitivity::{plan, Distribution, Job, SensitivityError, Target};

use crate::fixtures::{job, plan_of, run_builtin};

const KEY_JOB: &str = r#"
method = "sobol"
samples = 16
seed = 3
outputs = ["rmse.mean"]
[[factors]]
name = "mass"
distribution = "normal"
mean = 0.468
sd = 0.3
[[factors]]
name = "wind"
distribution = "triangular"
lo = 0.0
mode = 2.0
hi = 8.0
[[factors]]
name = "period"
distribution = "discrete"
values = [0.001, 0.002, 0.004]
[[factors]]
name = "spacing"
lo = 0.8
hi = 1.5
[[factors]]
name = "vehicles"
distribution = "discrete"
values = [2.0, 3.0, 4.0]
[[factors]]
name = "kp_max_z"
lo = 2.0
hi = 3.0
[target.model]
scenarios = ["nominal", "wind"]
seeds = [5]
duration = 2.0
[target.model.set]
"formation.shape" = "line"
[[target.model.factors]]
factor = "mass"
key = "plant.m"
[[target.model.factors]]
factor = "wind"
key = "disturbance.wind.w20"
[[target.model.factors]]
factor = "period"
key = "ctrl.period"
[[target.model.factors]]
factor = "spacing"
key = "formation.d"
[[target.model.factors]]
factor = "vehicles"
key = "formation.vehicles"
[[target.model.factors]]
factor = "kp_max_z"
parameter = "kp_max"
channels = ["z"]
"#;

fn model_evaluator(job: &Job) -> quadform_sensitivity::ModelEvaluator {
    let p = plan(job).expect("plan");
    let Target::Model(m) = &p.target else {
        panic!("model target")
    };
    quadform_sensitivity::ModelEvaluator::new(m, &p.factors, &p.outputs).expect("evaluator")
}

#[test]
fn key_factors_write_their_keys_as_one_patch() {
    let job = job(KEY_JOB);
    let ev = model_evaluator(&job);
    let row = [0.5, 3.25, 0.004, 1.2, 4.0, 2.5];
    let got = ev.scenarios(&row).expect("valid row");
    // The same runs built key by key.
    let by_hand = |kind: &str| {
        let mut s = Scenario::default();
        for (k, v) in [
            ("formation.shape", "\"line\""),
            ("duration", "2.0"),
            ("seed", "5"),
            ("disturbance.kind", &format!("\"{kind}\"")),
            ("plant.m", "0.5"),
            ("disturbance.wind.w20", "3.25"),
            ("ctrl.period", "0.004"),
            ("formation.d", "1.2"),
            ("formation.vehicles", "4"),
            ("fuzzy.z.kp_max", "2.5"),
        ] {
            s.set(k, v).unwrap_or_else(|e| panic!("{k}: {e}"));
        }
        s
    };
    assert_eq!(got, [by_hand("nominal"), by_hand("wind")]);
    assert_eq!(got[1].disturbance.wind.w20, Some(3.25));
    assert_eq!(got[0].formation.vehicles, 4);
    // job.toml (the job as run) reads back to the same job.
    let text = job.to_toml().expect("toml");
    assert!(text.contains("key = \"plant.m\"") && text.contains("distribution = \"normal\""));
    assert_eq!(Job::from_toml(&text).expect("job.toml reads back"), job);
    // The factors' keys are listed in the report's table of the plan.
    let p = plan(&job).expect("plan");
    let md = quadform_sensitivity::describe_plan(&p);
    assert!(
        md.contains("| period | one of {0.001, 0.002, 0.004} | ctrl.period |"),
        "{md}"
    );
    assert!(
        md.contains("| spacing | [0.8, 1.5] | formation.d |"),
        "{md}"
    );
}

#[test]
fn unbounded_distributions_are_truncated_to_the_keys_valid_range() {
    let p = plan_of(KEY_JOB);
    let mass = &p.factors[0];
    assert_eq!(mass.distribution, Distribution::Normal);
    let (lo, hi) = (mass.lo.expect("lo found"), mass.hi.expect("hi found"));
    // plant.m must be in [1e-3, 100] kg, and the motors must lift it: 4 k w_max^2 > m g.
    let valid = |m: f64| {
        let mut s = Scenario::default();
        s.set("formation.shape", "\"line\"").expect("shape");
        s.set("plant.m", &format!("{m:?}")).is_ok()
    };
    assert_eq!(lo, 1e-3, "the lower end is plant.m's own bound");
    assert!(valid(lo) && !valid(lo.next_down()));
    assert!(
        valid(hi) && !valid(hi.next_up()),
        "the upper end is the last liftable mass"
    );
    let lift = 4.0 * 2.98e-6 * 1000.0f64.powi(2) / 9.81;
    assert!((hi - lift).abs() < 1e-12, "{hi} vs {lift}");
    // Every row lies within the truncation; the triangular and discrete factors keep their
    // support; the job's own factor (written to job.toml) is untouched.
    for row in &p.rows {
        assert!(row[0] >= lo && row[0] <= hi);
        assert!((0.0..=8.0).contains(&row[1]));
        assert!([0.001, 0.002, 0.004].contains(&row[2]));
        assert!([2.0, 3.0, 4.0].contains(&row[4]));
    }
    assert_eq!(job(KEY_JOB).factors[0].lo, None);
    // A normal on disturbance.wind.w20 in [0, 50] m/s meets its upper bound exactly.
    let w = KEY_JOB.replace(
        "distribution = \"triangular\"\nlo = 0.0\nmode = 2.0\nhi = 8.0",
        "distribution = \"normal\"\nmean = 45.0\nsd = 5.0",
    );
    let p = plan_of(&w);
    assert_eq!((p.factors[1].lo, p.factors[1].hi), (None, Some(50.0)));
    // A truncation found for a two-sided range makes the factor bounded, so Morris accepts it.
    let morris = KEY_JOB.replace(
        "method = \"sobol\"\nsamples = 16",
        "method = \"morris\"\ntrajectories = 10",
    );
    let p = plan_of(&morris);
    assert!(p.factors[0].is_bounded());
    let ends = [p.factors[0].lo.expect("lo"), p.factors[0].hi.expect("hi")];
    assert!(p.rows.iter().all(|r| r[0] >= ends[0] && r[0] <= ends[1]));
    assert!(
        p.rows.iter().any(|r| ends.contains(&r[0])),
        "levels 0 and 1 are the ends"
    );
}

#[test]
fn bad_keys_and_ranges_are_refused_naming_the_factor_key_and_value() {
    let spec = |name: &str, key: &str| {
        format!(
            "method = \"sobol\"\nsamples = 4\n[target.model]\nscenarios = [\"nominal\"]\n\
             [[target.model.factors]]\nfactor = \"{name}\"\nkey = \"{key}\"\n"
        )
    };
    let uniform =
        |lo: f64, hi: f64| format!("[[factors]]\nname = \"f\"\nlo = {lo:?}\nhi = {hi:?}\n");
    let cases: Vec<(String, &str)> = vec![
        (
            spec("f", "plant.mass") + &uniform(0.4, 0.5),
            "factors[0] = 0.4: factor `f` (plant.mass) at lo gives an invalid scenario: plant.mass",
        ),
        (
            spec("f", "formation.d") + &uniform(-1.0, 2.0),
            "factors[0] = -1: factor `f` (formation.d) at lo gives an invalid scenario: formation.d = -1: must be in [0.05, 1000] m",
        ),
        (
            spec("f", "ctrl.period") + &uniform(0.001, 0.004),
            "factors[0].distribution = uniform: factor `f` drives ctrl.period, which is tied to the time grid",
        ),
        (
            spec("f", "ctrl.period")
                + "[[factors]]\nname = \"f\"\ndistribution = \"discrete\"\nvalues = [0.001, 0.0015]\n",
            "factors[0] = 0.0015: factor `f` (ctrl.period) at values[1] gives an invalid scenario: ctrl.period = 0.0015: must be an integer multiple of sim.dt",
        ),
        (
            spec("f", "formation.link.delay") + &uniform(0.0, 0.5),
            "factors[0].distribution = uniform: factor `f` drives formation.link.delay, which is tied to the time grid",
        ),
        (
            spec("f", "formation.link.delay")
                + "[[factors]]\nname = \"f\"\ndistribution = \"discrete\"\nvalues = [0.0, 0.003]\n",
            "factors[0] = 0.003: factor `f` (formation.link.delay) at values[1] gives an invalid scenario: formation.link.delay = 0.003: must be a multiple of ctrl.period = 0.002 s",
        ),
        (
            spec("f", "formation.vehicles") + &uniform(2.0, 4.0),
            "factor `f` drives formation.vehicles, which holds an integer",
        ),
        (
            spec("f", "controller") + &uniform(0.0, 1.0),
            "target.model.factors[0].key = controller: holds a string",
        ),
        (
            spec("f", "duration") + &uniform(1.0, 2.0),
            "target.model.factors[0].key = duration: is set from target.model.seeds",
        ),
        (
            spec("f", "plant.m").replace("key = ", "channels = [\"z\"]\nkey = ")
                + &uniform(0.4, 0.5),
            "target.model.factors[0].channels",
        ),
        (
            spec("f", "plant.m").replace("key = ", "parameter = \"kp_max\"\nkey = ")
                + &uniform(0.4, 0.5),
            "target.model.factors[0].key = plant.m: a spec sets either `parameter`",
        ),
        (
            spec("f", "plant.m")
                + "[[factors]]\nname = \"f\"\ndistribution = \"normal\"\nmean = 5.0\nsd = 0.1\n",
            "factors[0] = 5: factor `f` (plant.m) at its median gives an invalid scenario",
        ),
        (
            spec("f", "plant.m")
                + "[[factors]]\nname = \"f\"\ndistribution = \"normal\"\nmean = 0.4\nsd = 0.1\nhi = 2.0\n",
            "factors[0] = 2: factor `f` (plant.m) at hi gives an invalid scenario",
        ),
    ];
    for (text, want) in cases {
        let err = Job::from_toml(&text)
            .and_then(|j| plan(&j).map(|_| ()))
            .expect_err(&text);
        assert!(
            err.to_string().contains(want),
            "expected `{want}`\n got `{err}`\n for {text}"
        );
    }
    // A grid method refuses a factor that stays unbounded (a normal on an unbounded input).
    let text = "method = \"morris\"\n[target]\nfunction = \"ishigami\"\n\
        [[factors]]\nname = \"a\"\ndistribution = \"normal\"\nmean = 0.0\nsd = 1.0\n\
        [[factors]]\nname = \"b\"\nlo = 0.0\nhi = 1.0\n[[factors]]\nname = \"c\"\nlo = 0.0\nhi = 1.0\n";
    let err = plan(&job(text)).expect_err("unbounded for morris");
    assert!(
        matches!(&err, SensitivityError::Config(c) if c.field == "factors[0].distribution"),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("method = \"morris\" puts levels at both ends"),
        "{err}"
    );
}

#[test]
fn designs_follow_the_factor_distributions() {
    // Ishigami's three inputs drawn from a normal, a triangular and a lognormal truncated
    // above: the Sobol design's A and B columns have the closed-form moments.
    let text = r#"
method = "sobol"
samples = 4096
seed = 8
[target]
function = "ishigami"
[[factors]]
name = "n"
distribution = "normal"
mean = 1.0
sd = 0.5
[[factors]]
name = "t"
distribution = "triangular"
lo = -1.0
mode = 0.0
hi = 2.0
[[factors]]
name = "l"
distribution = "lognormal"
log_mean = 0.0
log_sd = 0.5
hi = 3.0
"#;
    let p = plan_of(text);
    let n = 4096;
    let col =
        |i: usize| -> Vec<f64> { p.rows.chunks(5).flat_map(|b| [b[0][i], b[4][i]]).collect() };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let var = |v: &[f64]| {
        let m = mean(v);
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64
    };
    let (a, b, c) = (col(0), col(1), col(2));
    assert_eq!(a.len(), 2 * n);
    // Scrambled Sobol points integrate these smooth functions to far better than 1/sqrt(N).
    assert!((mean(&a) - 1.0).abs() < 2e-3 && (var(&a) - 0.25).abs() < 2e-3);
    // Triangular(-1, 0, 2): mean (a + c + b)/3, variance (a² + b² + c² − ab − ac − bc)/18.
    assert!((mean(&b) - 1.0 / 3.0).abs() < 2e-3);
    assert!((var(&b) - 7.0 / 18.0).abs() < 2e-3);
    // Lognormal truncated above at 3: E[X | X ≤ 3] = e^{σ²/2} Φ((ln 3 − σ²)/σ) / Φ(ln 3 / σ).
    let phi = quadform_sensitivity::stats::normal_cdf;
    let want = (0.125f64).exp() * phi((3f64.ln() - 0.25) / 0.5) / phi(3f64.ln() / 0.5);
    assert!((mean(&c) - want).abs() < 2e-3, "{} vs {want}", mean(&c));
    assert!(c.iter().all(|&x| x > 0.0 && x <= 3.0));
    // And the analysis runs on these rows.
    let quadform_sensitivity::Analysis::Sobol(r) = run_builtin(&p) else {
        panic!("sobol")
    };
    assert!(r[0].st.iter().all(|s| s.is_finite()));
}

/// A factor may drive a degree-named old key (`ctrl.max_tilt_deg`): its values are degrees,
/// converted as the scenario converts them (oracle: deg · π/180, the literal computed outside
/// Rust), and an unbounded distribution is truncated to the key's range in degrees.
#[test]
fn a_factor_on_an_old_degree_key_drives_the_rad_key() {
    let text = |key: &str, lo: f64, hi: f64| {
        format!(
            "method = \"sobol\"\nsamples = 4\nseed = 3\noutputs = [\"rmse.mean\"]\n\
             [[factors]]\nname = \"tilt\"\nlo = {lo:?}\nhi = {hi:?}\n\
             [target.model]\nscenarios = [\"nominal\"]\nseeds = [5]\nduration = 1.0\n\
             [[target.model.factors]]\nfactor = \"tilt\"\nkey = \"{key}\"\n"
        )
    };
    let old = model_evaluator(&job(&text("ctrl.max_tilt_deg", 20.0, 40.0)));
    let new = model_evaluator(&job(&text("ctrl.max_tilt", 0.3, 0.7)));
    assert_eq!(
        old.scenarios(&[30.0]).expect("30 deg"),
        new.scenarios(&[0.5235987755982988])
            .expect("the same in rad")
    );
    let e = old.validate(&[85.0]).expect_err("beyond 80 deg");
    assert_eq!(
        (e.field.as_str(), e.allowed.as_str()),
        ("ctrl.max_tilt_deg", "must be in [1, 80] deg"),
        "{e}"
    );
    // An unbounded distribution stops at the ends of the range in degrees.
    let normal = text("ctrl.max_tilt_deg", 0.0, 0.0).replace(
        "lo = 0.0\nhi = 0.0\n",
        "distribution = \"normal\"\nmean = 35.0\nsd = 30.0\n",
    );
    let p = plan_of(&normal);
    assert_eq!((p.factors[0].lo, p.factors[0].hi), (Some(1.0), Some(80.0)));
}
