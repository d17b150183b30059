//! The tuning job's file (design §18): errors that name the field, the value and what is
//! allowed; the free set per controller and Ki law; the TOML round trip; and the serialisation
//! behind the job hash, held to its released digests.

use quadform_model::control::ControllerKind;
use quadform_model::Named;
use quadform_tune::job::{Aggregation, Job, Metric};
use quadform_tune::space::{CenterMode, Group, Param};
use quadform_tune::{job_hash, search_base};
use sha2::{Digest, Sha256};

#[test]
fn bad_job_files_name_the_field() {
    let cases: &[(&str, &str)] = &[
        ("max_evals = \"many\"", "max_evals"),
        ("max_evals = 3", "max_evals"),
        ("controller = \"lqr\"", "controller"),
        ("backend = \"gpu\"", "backend"),
        ("colour = \"red\"", "colour"),
        ("[solver]\nparticles = 1", "solver.particles"),
        ("[solver]\nbogus = 1", "solver.bogus"),
        ("[solver]\npso_fraction = 1.5", "solver.pso_fraction"),
        ("[cost]\nmetric = \"mae\"", "cost.metric"),
        ("[cost]\naggregate = \"median\"", "cost.aggregate"),
        ("[training]\nseeds = []", "training.seeds"),
        ("[training]\nseeds = [1, -2]", "training.seeds[1]"),
        (
            "[training]\nscenarios = [\"noise\", \"storm\"]",
            "training.scenarios[1]",
        ),
        ("[training]\nduration = 0", "training.duration"),
        ("[validation]\nseeds = \"2001\"", "validation.seeds"),
        ("[base]\nseed = 3", "base.seed"),
        (
            "[base.disturbance]\nkind = \"wind\"",
            "base.disturbance.kind",
        ),
        ("[base.fuzzy.x]\nkp_min = -1.0", "base.fuzzy.x.kp_min"),
        ("[params.xy]\nkp_min = [2.0, 1.0]", "params.xy.kp_min"),
        ("[params.xy]\nkp_min = [0.6, 1.0]", "params.xy.kp_min"),
        ("[params.xy]\nkp_min = [0.6]", "params.xy.kp_min"),
        ("[params.xy]\nkp = [0.1, 2.0]", "params.xy.kp"),
        (
            "[params.xy]\nalpha_max_frac = [0.0, 1.5]",
            "params.xy.alpha_max_frac",
        ),
        ("[params.xy]\nkp_span = [-1.0, 1.0]", "params.xy.kp_span"),
        ("[params.xy]\ne_centers = \"wavy\"", "params.xy.e_centers"),
        (
            "[params.z]\ncenter_extent = [0.5, 3.0]\ne_centers = \"symmetric\"",
            "params.z.center_extent",
        ),
        (
            "[params.z]\ncenter_extent = [1.0, 1.5]\ne_centers = \"symmetric\"",
            "params.z.center_extent",
        ),
        ("[params.wing]\nkp_min = [0.2, 2.0]", "params.wing"),
        ("[params.xy]", "params"),
        (
            "controller = \"pid\"\n[params.z]\nkp_min = [0.2, 2.0]",
            "params.z.kp_min",
        ),
    ];
    for (text, field) in cases {
        match Job::from_toml_str(text) {
            Err(e) => {
                assert_eq!(&e.field, field, "job {text:?}: {e}");
                assert!(e.to_string().contains(field), "{e}");
                assert!(
                    !e.to_string().contains("--"),
                    "a library names no flag: {e}"
                );
            }
            Ok(_) => panic!("job {text:?} was accepted"),
        }
    }
}

#[test]
fn values_serde_rejects_are_named_by_path_and_shown_as_written() {
    // (job, field, value as written, part of what is allowed)
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "max_evals = \"many\"",
            "max_evals",
            "\"many\"",
            "integer in [1, 10000000]",
        ),
        (
            "max_evals = 3.0",
            "max_evals",
            "3.0",
            "integer in [1, 10000000]",
        ),
        (
            "seed = -1",
            "seed",
            "-1",
            "integer in [0, 9223372036854775807]",
        ),
        (
            "time_limit = \"x\"",
            "time_limit",
            "\"x\"",
            "number in [0, 1000000000]",
        ),
        ("training = 3", "training", "3", "must be a table"),
        ("[params]\nxy = 3", "params.xy", "3", "must be a table"),
        (
            "[training]\nseeds = [1, -2]",
            "training.seeds[1]",
            "-2",
            "integer >= 0",
        ),
        (
            "[validation]\nseeds = \"2001\"",
            "validation.seeds",
            "\"2001\"",
            "list of integers",
        ),
        (
            "[training]\nscenarios = [\"noise\", \"storm\"]",
            "training.scenarios[1]",
            "\"storm\"",
            "\"wind-strong\"",
        ),
        (
            "[cost]\nmetric = \"mae\"",
            "cost.metric",
            "\"mae\"",
            "\"itae\"",
        ),
        (
            "controller = \"lqr\"",
            "controller",
            "\"lqr\"",
            "\"pid\" or \"fuzzy\"",
        ),
        ("backend = \"fmu:\"", "backend", "\"fmu:\"", "fmu:PATH"),
        // A bound's element of the wrong type names the bound, shown whole.
        (
            "[params.z]\nkp_min = [0.1, \"a\"]",
            "params.z.kp_min",
            "[0.1, \"a\"]",
            "two numbers",
        ),
        (
            "[params.xy]\nkp_min = [0.6]",
            "params.xy.kp_min",
            "[0.6]",
            "two numbers",
        ),
        (
            "[params.xy]\ne_centers = 3",
            "params.xy.e_centers",
            "3",
            "\"symmetric\"",
        ),
        // Unknown keys list what the table allows (a group: for its controller).
        (
            "colour = \"red\"",
            "colour",
            "\"red\"",
            "allowed: controller, seed,",
        ),
        (
            "[solver]\nbogus = 1",
            "solver.bogus",
            "1",
            "allowed: particles,",
        ),
        (
            "[params.z]\nbogus = [1.0, 2.0]",
            "params.z.bogus",
            "[1.0, 2.0]",
            "allowed: kp_min,",
        ),
        (
            "controller = \"pid\"\n[params.z]\nbogus = [1.0, 2.0]",
            "params.z.bogus",
            "[1.0, 2.0]",
            "allowed: kp, ki, kd",
        ),
        // Checks after parsing name the field the same way.
        (
            "[training]\nscenarios = [\"noise\", \"noise\"]",
            "training.scenarios[1]",
            "\"noise\"",
            "twice",
        ),
        (
            "[training]\nduration = nan",
            "training.duration",
            "NaN",
            "[0.001, 3600]",
        ),
        (
            "[solver]\nbounds_weight = -1",
            "solver.bounds_weight",
            "-1",
            "[0, 1000000000000]",
        ),
        (
            "[validation]\nscenarios = []",
            "validation.scenarios",
            "[]",
            "at least one case",
        ),
        (
            "[base]\ncontroller = \"pid\"",
            "base.controller",
            "\"pid\"",
            "set per run",
        ),
    ];
    for (text, field, value, allowed) in cases {
        match Job::from_toml_str(text) {
            Err(e) => {
                assert_eq!(
                    (e.field.as_str(), e.value.as_str()),
                    (*field, *value),
                    "job {text:?}: {e}"
                );
                assert!(e.allowed.contains(allowed), "job {text:?}: {e}");
            }
            Ok(_) => panic!("job {text:?} was accepted"),
        }
    }
}

/// Every channel's integral gain under the zti law needs α_min > 0.
const ZTI_BASE: &str = "[base]\nki_law = \"zti\"\n[base.fuzzy.x]\nalpha_min = 0.01\n\
    [base.fuzzy.y]\nalpha_min = 0.01\n[base.fuzzy.z]\nalpha_min = 0.01\n\
    [base.fuzzy.roll]\nalpha_min = 0.01\n[base.fuzzy.pitch]\nalpha_min = 0.01\n\
    [base.fuzzy.yaw]\nalpha_min = 0.01\n";

#[test]
fn the_free_set_follows_the_controller_and_the_ki_law() {
    // pid: its own default free set replaces the fuzzy one.
    let pid = Job::from_toml_str("controller = \"pid\"").unwrap();
    let base = search_base(&pid).unwrap();
    let space = pid.space(&base).unwrap();
    assert!(space
        .dims()
        .iter()
        .all(|d| d.name.ends_with(".kp") || d.name.ends_with(".ki") || d.name.ends_with(".kd")));
    // zti: α_min and its span instead of the fractions of the bound.
    let zti = format!("{ZTI_BASE}[params.z]\nalpha_min = [0.001, 1.0]\nalpha_span = [0.0, 1.0]\n");
    let job = Job::from_toml_str(&zti).unwrap();
    let names: Vec<String> = job
        .space(&search_base(&job).unwrap())
        .unwrap()
        .dims()
        .iter()
        .map(|d| d.name.clone())
        .collect();
    assert_eq!(names, ["z.alpha_min", "z.alpha_span"]);
    let e = Job::from_toml_str(&format!(
        "{ZTI_BASE}[params.z]\nalpha_max_frac = [0.0, 0.9]\n"
    ))
    .unwrap_err();
    assert_eq!(e.field, "params.z.alpha_max_frac", "{e}");
    assert!(e.allowed.contains("alpha_min, alpha_span"), "{e}");
}

/// Jobs that use every part of the file: defaults, the golden job, pid, zti, every group and
/// center mode, an FMU backend with every cost and run-set setting.
fn sample_jobs() -> Vec<(&'static str, String)> {
    vec![
        ("default", String::new()),
        ("golden", GOLDEN_JOB.to_string()),

        ("pid", "controller = \"pid\"".into()),
        (
            "zti",
            format!("{ZTI_BASE}[params.z]\nalpha_min = [0.001, 1.0]\nalpha_span = [0.0, 1.0]\ne_centers = \"symmetric\"\n"),
        ),
        (
            "every group",
            "time_limit = 5\n[base.fuzzy.x]\nkp_min = 0.5\n[params.xy]\nkp_min = [0.2, 2.0]\n\
             kp_span = [0.0, 2.0]\nkd_min = [0.4, 3.0]\nkd_span = [0.0, 2.0]\n\
             alpha_max_frac = [0.0, 0.95]\nalpha_min_frac = [0.0, 1.0]\ne_max = [0.25, 4.0]\n\
             de_max = [0.5, 12.0]\ne_centers = \"symmetric\"\nde_centers = \"free\"\n\
             center_extent = [0.3, 2.0]\ncenter_split = [0.05, 0.95]\n[params.attitude]\n\
             kp_min = [2.0, 12.0]\n[params.z]\nkp_min = [0.3, 4.0]\n"
                .into(),
        ),
        (
            "fmu",
            "backend = \"fmu:/no/such.fmu\"\nseed = 9\nmax_evals = 77\n[cost]\nmetric = \"itae\"\n\
             aggregate = \"max\"\npenalty = 50\n[training]\nscenarios = [\"wind-strong\"]\n\
             seeds = [3]\nduration = 2\n"
                .into(),
        ),
        (
            "constraints",
            "[[constraints]]\nfigure = \"aggregate.step.z.overshoot_pct\"\nmax = 10\n\
             [[constraints]]\nfigure = \"formation.min_distance\"\nmin = 0.5\naggregate = \"mean\"\n\
             scenarios = [\"noise\"]\n"
                .into(),
        ),
        (
            "robust",
            "preset = \"tuned\"\n[uncertainty]\nsamples = 3\naggregate = \"cvar\"\nlevel = 0.5\n\
             [uncertainty.parameters]\n\"plant.m\" = { relative = 0.1 }\n\
             \"plant.k\" = { sd_relative = 0.05 }\n\"plant.ixx\" = { range = [0.004, 0.006] }\n"
                .into(),
        ),
        (
            "whole fuzzy system",
            "[params.z]\nkp_min = [0.3, 4.0]\nout_centers = \"free\"\nout_extent = [0.5, 3.0]\n\
             out_split = [0.1, 0.9]\nrules = [\"alpha\", \"kp\"]\n"
                .into(),
        ),
    ]
}

const GOLDEN_JOB: &str = include_str!("../../../tests/golden/tune-job.toml");

#[test]
fn every_job_round_trips_through_its_toml_form() {
    for (name, text) in sample_jobs() {
        let job = Job::from_toml_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(Job::from_toml_str(&job.to_toml()).unwrap(), job, "{name}");
        assert_eq!(Job::from_table(job.to_table()).unwrap(), job, "{name}");
    }
    // Switching the controller and back gives the job again.
    let d = Job::default_job();
    let pid = d
        .clone()
        .with_controller(ControllerKind::Pid, false)
        .unwrap();
    assert_eq!(pid, Job::from_toml_str("controller = \"pid\"").unwrap());
    assert_eq!(
        pid.with_controller(ControllerKind::Fuzzy, false).unwrap(),
        d
    );
}

fn sha256(text: &str) -> String {
    format!("{:x}", Sha256::digest(text.as_bytes()))
}

/// The job's serialisation feeds the job hash, which names checkpoints and heads every report:
/// these are its digests as released (a change here is a change of every job's hash).
#[test]
fn the_serialisation_behind_the_job_hash_is_unchanged() {
    let pinned = [
        (
            "default",
            "220d4f1e1a1f0347176b52395e3320f304d1cbab50a475513bd1f398e5d5c7ac",
        ),
        (
            "golden",
            "d4302ba67ebd3424fc138b5c2fa98d77204533d8cd060b4615f7e3ad45ba94fc",
        ),
        (
            // The built-in PID box, widened so that the tuned PID presses against no bound.
            "pid",
            "b8b3edf400418e8c2688d3e811a5b1c7838d9859845fa23f660a0917dcb558af",
        ),
        (
            "zti",
            "c0fa1960c246af385d04d2c08296307591b9aded75ee2b4cf5b820075a99525b",
        ),
        (
            "every group",
            "cc13833381438e9736d295be96732e3d80d6a0fffa126b07f9aa163ccd96961b",
        ),
        (
            "fmu",
            "2323a291e4e76f3075b072ba145a2ba06b29b12bf416e311bb551f9ba82d0c42",
        ),
    ];
    for ((name, text), (pinned_name, digest)) in sample_jobs().into_iter().zip(pinned) {
        assert_eq!(name, pinned_name);
        let job = Job::from_toml_str(&text).unwrap();
        let json = serde_json::to_value(&job).unwrap().to_string();
        assert_eq!(sha256(&json), digest, "{name}: {json}");
    }
}

/// The golden tune report holds the golden job's hash and TOML form.
#[test]
fn the_golden_job_has_the_hash_and_toml_of_the_golden_report() {
    let report: serde_json::Value =
        serde_json::from_str(include_str!("../../../tests/golden/data/tune/report.json")).unwrap();
    let job = Job::from_toml_str(GOLDEN_JOB).unwrap();
    let base = search_base(&job).unwrap();
    assert_eq!(job_hash(&job, &base), report["job_hash"].as_str().unwrap());
    assert_eq!(job.to_toml(), report["job"].as_str().unwrap());
}

/// The names in messages and job files are the serde spellings (which the hash sees).
#[test]
fn named_choices_are_their_serde_spellings() {
    fn check<T: Named + serde::Serialize + std::fmt::Debug>() {
        for c in T::CHOICES {
            assert_eq!(
                serde_json::to_value(c.value).unwrap(),
                c.name,
                "{}",
                T::WHAT
            );
            assert_eq!(T::from_name(c.name), Some(c.value));
        }
    }
    check::<Metric>();
    check::<Aggregation>();
    check::<Group>();
    check::<Param>();
    check::<CenterMode>();
}

const OVERSHOOT: &str = "[[constraints]]\nfigure = \"aggregate.step.z.overshoot_pct\"\n";

/// Every key of a `[[constraints]]` entry refused with its field, the value as written and
/// what is allowed.
#[test]
fn bad_constraints_name_the_field_value_and_allowed_range() {
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            "[[constraints]]\nfigure = \"aggregate.step.z.overshoot\"\nmax = 10".into(),
            "constraints[0].figure",
            "\"aggregate.step.z.overshoot\"",
            "no `overshoot`",
        ),
        (
            "[[constraints]]\nfigure = \"aggregate.step.z\"\nmax = 10".into(),
            "constraints[0].figure",
            "\"aggregate.step.z\"",
            "name one",
        ),
        (
            "[[constraints]]\nfigure = \"uavs[3].rmse.x\"\nmax = 1".into(),
            "constraints[0].figure",
            "\"uavs[3].rmse.x\"",
            "has 3 entries",
        ),
        (
            format!("{OVERSHOOT}max = 10\nmin = 0"),
            "constraints[0]",
            "",
            "exactly one of `max` and `min`",
        ),
        (
            format!("{OVERSHOOT}aggregate = \"max\""),
            "constraints[0]",
            "",
            "exactly one of `max` and `min`",
        ),
        (
            format!("{OVERSHOOT}max = nan"),
            "constraints[0].max",
            "NaN",
            "finite",
        ),
        (
            format!("{OVERSHOOT}min = -inf"),
            "constraints[0].min",
            "-inf",
            "finite",
        ),
        (
            format!("{OVERSHOOT}max = \"ten\""),
            "constraints[0].max",
            "\"ten\"",
            "must be a number",
        ),
        (
            format!("{OVERSHOOT}max = 10\naggregate = \"median\""),
            "constraints[0].aggregate",
            "\"median\"",
            "\"mean\" or \"max\"",
        ),
        (
            format!("{OVERSHOOT}max = 10\nscenarios = [\"storm\"]"),
            "constraints[0].scenarios[0]",
            "\"storm\"",
            "\"nominal\"",
        ),
        (
            format!("[training]\nscenarios = [\"nominal\"]\n{OVERSHOOT}max = 10\nscenarios = [\"wind\"]"),
            "constraints[0].scenarios[0]",
            "\"wind\"",
            "training cases",
        ),
        (
            format!("{OVERSHOOT}max = 10\nscenarios = [\"noise\", \"noise\"]"),
            "constraints[0].scenarios[1]",
            "\"noise\"",
            "twice",
        ),
        (
            format!("{OVERSHOOT}max = 10\nbound = 3"),
            "constraints[0].bound",
            "3",
            "allowed: figure, max, min, aggregate, scenarios",
        ),
        (
            format!("backend = \"fmu:/x.fmu\"\n{OVERSHOOT}max = 10"),
            "constraints",
            "(1 entries)",
            "backend = \"native\"",
        ),
        (
            "[constraints]\nfigure = \"effort.energy\"".into(),
            "constraints",
            "",
            "list of tables",
        ),
    ];
    for (text, field, value, allowed) in &cases {
        match Job::from_toml_str(text) {
            Err(e) => {
                assert_eq!(&e.field, field, "job {text:?}: {e}");
                if !value.is_empty() {
                    assert_eq!(&e.value, value, "job {text:?}: {e}");
                }
                assert!(e.allowed.contains(allowed), "job {text:?}: {e}");
            }
            Ok(_) => panic!("job {text:?} was accepted"),
        }
    }
}

/// A job without constraints hashes as before constraints existed (the golden job's hash is
/// held above); one with constraints is another job.
#[test]
fn constraints_are_part_of_the_job_identity() {
    let plain = Job::from_toml_str("").unwrap();
    let constrained = Job::from_toml_str(&format!("{OVERSHOOT}max = 10")).unwrap();
    let (a, b) = (
        search_base(&plain).unwrap(),
        search_base(&constrained).unwrap(),
    );
    assert_ne!(job_hash(&plain, &a), job_hash(&constrained, &b));
    assert!(!plain.to_toml().contains("constraints"));
}

/// The leader–follower link is a scenario key like any other: a job's `[base]` sets it for every
/// run, bad values are refused under `base.` with the link's own range, and it is part of the
/// job's identity.
#[test]
fn the_link_is_a_base_key_of_a_tuning_job() {
    let job = Job::from_toml_str("[base.formation.link]\ndelay = 0.1\nloss = 0.2\n").unwrap();
    let base = search_base(&job).unwrap();
    assert_eq!(base.formation.link.delay, 0.1);
    assert_eq!(base.formation.link.loss, 0.2);
    let plain = Job::default_job();
    assert_ne!(
        job_hash(&job, &base),
        job_hash(&plain, &search_base(&plain).unwrap())
    );
    let e = Job::from_toml_str("[base.formation.link]\nloss = 1.5\n").unwrap_err();
    assert_eq!(e.field, "base.formation.link.loss", "{e}");
}

/// The committed jobs behind the `tuned` preset (model/presets/jobs/) are the built-in jobs at a
/// 600-evaluation budget, the fuzzy one and the PID one: a regression test, so the preset's
/// stated commands, `quadform tune --max-evals 600` and `quadform tune --controller pid
/// --max-evals 600` stay the same jobs (same hash, hence the same result).
#[test]
fn the_preset_jobs_are_the_built_in_jobs_at_600_evaluations() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../model/presets/jobs");
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let hash = |j: &Job| job_hash(j, &search_base(j).unwrap());
    let fuzzy = Job::from_toml_str(&read("fuzzy.toml")).unwrap();
    let pid = Job::from_toml_str(&read("pid.toml")).unwrap();
    assert_eq!(fuzzy.max_evals, 600);
    assert_eq!(pid.controller, ControllerKind::Pid);
    assert_eq!(
        hash(&fuzzy),
        hash(&Job::from_toml_str("max_evals = 600").unwrap())
    );
    assert_eq!(
        hash(&pid),
        hash(&Job::from_toml_str("controller = \"pid\"\nmax_evals = 600").unwrap())
    );
}

/// A degree-named old key reads in a job's `[base]` and `[uncertainty.parameters]` as its rad
/// key (oracle: deg · π/180, the literal computed outside Rust): the job, its TOML form (the
/// rad key only) and its hash are those of the job written with the rad key.
#[test]
fn old_degree_keys_read_in_a_job_as_their_rad_keys() {
    let old = Job::from_toml_str("[base.disturbance.wind]\ndirection_from_deg = 30\n").unwrap();
    let new = Job::from_toml_str("[base.disturbance.wind]\ndirection_from = 0.5235987755982988\n")
        .unwrap();
    assert_eq!(old, new);
    assert!(
        !old.to_toml().contains("direction_from_deg"),
        "{}",
        old.to_toml()
    );
    let hash = |j: &Job| job_hash(j, &search_base(j).unwrap());
    assert_eq!(hash(&old), hash(&new));
    let e = Job::from_toml_str(
        "[base.disturbance.wind]\ndirection_from_deg = 30\ndirection_from = 0.5\n",
    )
    .unwrap_err();
    assert_eq!(e.field, "base.disturbance.wind.direction_from_deg", "{e}");
    assert!(e.allowed.contains("disturbance.wind.direction_from"), "{e}");
    // Uncertain under its old name: sampled in degrees, checked in degrees.
    let u = "[uncertainty]\nsamples = 4\n[uncertainty.parameters]\n\"ctrl.max_tilt_deg\" = ";
    Job::from_toml_str(&format!("{u}{{ range = [20.0, 40.0] }}\n")).unwrap();
    let e = Job::from_toml_str(&format!("{u}{{ range = [85.0, 90.0] }}\n")).unwrap_err();
    assert!(
        e.allowed.contains("ctrl.max_tilt_deg") && e.allowed.contains("[1, 80] deg"),
        "{e}"
    );
}
