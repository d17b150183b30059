//! The fuzzy system's structure as search space (design §11): output MF centers and rule
//! consequents as free dimensions, their job keys refused with field, value and allowed range,
//! and the report's list of winners pressed against their search box.

use quadform_model::fuzzy::{Term, PAPER_RULES};
use quadform_model::Channel;
use quadform_tune::job::Job;
use quadform_tune::search_base;
use quadform_tune::structure::term_of;

fn whole_job() -> Job {
    Job::from_toml_str(
        r#"
[params.z]
kp_min = [0.3, 4.0]
out_centers = "symmetric"
out_extent = [1.0, 3.0]
out_split = [0.2, 0.8]
rules = ["kd", "kp"]
"#,
    )
    .unwrap()
}

/// Every new key refused with its dotted field, the value as written and what is allowed.
#[test]
fn bad_structure_keys_name_field_value_and_range() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "out_extent = [0.0, 2.0]",
            "params.z.out_extent",
            "[0.0, 2.0]",
            "(0, 3]",
        ),
        (
            "out_extent = [1.0, 3.5]",
            "params.z.out_extent",
            "[1.0, 3.5]",
            "(0, 3]",
        ),
        (
            "out_extent = [2.0, 1.0]",
            "params.z.out_extent",
            "[2.0, 1.0]",
            "lower < upper",
        ),
        (
            "out_split = [0.01, 0.5]",
            "params.z.out_split",
            "[0.01, 0.5]",
            "[0.05, 0.95]",
        ),
        (
            "out_split = [0.2]",
            "params.z.out_split",
            "[0.2]",
            "[lower, upper]",
        ),
        (
            "out_centers = \"spiral\"",
            "params.z.out_centers",
            "spiral",
            "symmetric",
        ),
        (
            "rules = [\"kq\"]",
            "params.z.rules[0]",
            "kq",
            "\"kp\", \"kd\", \"alpha\"",
        ),
        (
            "rules = [\"kp\", \"kp\"]",
            "params.z.rules[1]",
            "kp",
            "listed twice",
        ),
        ("rules = \"kp\"", "params.z.rules", "kp", "list of outputs"),
        // The base extent 2 of the default output centers lies outside [2.5, 3].
        (
            "out_centers = \"symmetric\"\nout_extent = [2.5, 3.0]",
            "params.z.out_extent",
            "[2.5, 3]",
            "starting (base) value 2",
        ),
    ];
    for (line, field, value, allowed) in cases {
        let text = format!("[params.z]\nkp_min = [0.3, 4.0]\n{line}\n");
        let e = Job::from_toml_str(&text).expect_err(line);
        assert_eq!(&e.field, field, "{line}: {e}");
        assert!(e.value.contains(value), "{line}: value {:?}", e.value);
        assert!(
            e.allowed.contains(allowed),
            "{line}: allowed {:?}",
            e.allowed
        );
    }
    // Keys of the fuzzy system only: the PID has neither output terms nor rules.
    let e = Job::from_toml_str(
        "controller = \"pid\"\n[params.z]\nkp = [0.3, 10.0]\nrules = [\"kp\"]\n",
    )
    .expect_err("pid with rules");
    assert_eq!(e.field, "params.z.rules");
    assert!(e.allowed.contains("unknown key"), "{e}");
}

/// Oracle: the rounding rule written out (nearest integer, clamped to 0..4).
#[test]
fn a_relaxed_cell_rounds_to_the_nearest_term() {
    let cases = [
        (-0.5, Term::NL),
        (0.49, Term::NL),
        (0.5, Term::NS),
        (1.9, Term::Z),
        (3.5, Term::PL),
        (4.5, Term::PL),
        (-3.0, Term::NL),
        (9.0, Term::PL),
    ];
    for (x, t) in cases {
        assert_eq!(term_of(x), t, "{x}");
    }
}

/// Oracle: the start point is the base (identity), and points chosen by hand give the centers
/// [−s, −f s, 0, f s, s] and rule terms worked out from the dimension layout: kp_min, then
/// per output (kp, kd, alpha) extent and split, then 25 cells of kp and 25 of kd row-major
/// (canonical output order, whatever the job's order).
#[test]
fn the_space_writes_output_centers_and_rules() {
    let job = whole_job();
    let base = search_base(&job).unwrap();
    let space = job.space(&base).unwrap();
    assert_eq!(space.dim(), 1 + 3 * 2 + 2 * 25);
    let names: Vec<&str> = space.dims().iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names[1], "z.out_centers.kp.extent");
    assert_eq!(names[6], "z.out_centers.alpha.split");
    assert_eq!(names[7], "z.rules.kp.NL.NL");
    assert_eq!(names[8], "z.rules.kp.NL.NS");
    assert_eq!(names[32], "z.rules.kd.NL.NL");
    let start = space.apply(&base, &space.start());
    assert_eq!(start, base, "the start point is the base scenario");

    let mut u = space.start();
    // kd extent 1 + 0.5·2 = 2 → keep; kd split 0.2 + 1.0·0.6 = 0.8.
    u[3] = 0.5;
    u[4] = 1.0;
    // alpha extent at its upper bound 3, split at its lower bound 0.2.
    u[5] = 1.0;
    u[6] = 0.0;
    // kp cell (NL, NL) → u = 1 → x = 4.5 → PL; kd cell (PL, PL) → u = 0 → x = −0.5 → NL.
    u[7] = 1.0;
    u[32 + 24] = 0.0;
    let s = space.apply(&base, &u);
    s.validate().unwrap();
    let z = s.fuzzy.get(Channel::Z);
    assert_eq!(z.out_mf.kp, [-2.0, -1.0, 0.0, 1.0, 2.0]);
    let kd = z.out_mf.kd;
    for (a, b) in kd.iter().zip([-2.0, -1.6, 0.0, 1.6, 2.0]) {
        assert!((a - b).abs() < 1e-12, "{kd:?}");
    }
    let al = z.out_mf.alpha;
    for (a, b) in al.iter().zip([-3.0, -0.6, 0.0, 0.6, 3.0]) {
        assert!((a - b).abs() < 1e-12, "{al:?}");
    }
    let mut expect_kp = PAPER_RULES;
    expect_kp[0][0] = Term::PL;
    assert_eq!(z.rules.kp, expect_kp);
    let mut expect_kd = PAPER_RULES;
    expect_kd[4][4] = Term::NL;
    assert_eq!(z.rules.kd, expect_kd);
    assert_eq!(z.rules.alpha, PAPER_RULES, "alpha's table is not searched");
    assert_eq!(
        s.fuzzy.get(Channel::X),
        base.fuzzy.get(Channel::X),
        "x is in another group"
    );
    let keys = space.scenario_keys();
    for k in [
        "fuzzy.z.out_mf.kp",
        "fuzzy.z.out_mf.alpha",
        "fuzzy.z.rules.kd",
        "fuzzy.z.rules.kp",
    ] {
        assert!(keys.iter().any(|x| x == k), "{k} in {keys:?}");
    }
    assert!(!keys.iter().any(|x| x == "fuzzy.z.rules.alpha"));
}

/// Oracle: every point of the box (and beyond it: clamped) gives centers the model accepts —
/// strictly increasing within [−3, 3] — checked by the model's own validation on a grid of
/// corner and random points.
#[test]
fn every_point_of_the_free_output_box_is_valid() {
    let job = Job::from_toml_str(
        "[params.xy]\nkp_min = [0.2, 2.0]\nout_centers = \"free\"\nout_extent = [0.01, 3.0]\n\
         out_split = [0.05, 0.95]\nrules = [\"alpha\"]\n",
    )
    .unwrap();
    let base = search_base(&job).unwrap();
    let space = job.space(&base).unwrap();
    assert_eq!(space.dim(), 1 + 3 * 5 + 25);
    let n = space.dim();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for k in 0..200 {
        let u: Vec<f64> = (0..n)
            .map(|i| {
                if k < 2 {
                    (k as f64) * 1.2 - 0.1 + 0.0 * i as f64
                } else {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state >> 11) as f64 / (1u64 << 53) as f64 * 1.4 - 0.2
                }
            })
            .collect();
        let s = space.apply(&base, &u);
        s.validate().unwrap_or_else(|e| panic!("{u:?}: {e}"));
    }
}

/// Oracle: distances to the bounds worked out by hand (1 % of the box's width).
#[test]
fn near_bounds_lists_winners_pressed_against_their_box() {
    let job = whole_job();
    let base = search_base(&job).unwrap();
    let space = job.space(&base).unwrap();
    let mut u = space.start();
    u[0] = 0.995; // kp_min = 0.3 + 0.995·3.7, 0.0185 below 4.0 < 0.037: upper.
    u[1] = 0.011; // kp extent 1.022: 0.022 above 1 > 0.02: not listed.
    u[2] = 0.009; // kp split 0.2054: 0.0054 above 0.2 < 0.006: lower.
    u[7] = 0.0; // a rule cell at NL: a label, not a box.
    let near = space.near_bounds(&u);
    let got: Vec<(&str, &str)> = near.iter().map(|n| (n.name.as_str(), n.side)).collect();
    assert_eq!(
        got,
        [("z.kp_min", "upper"), ("z.out_centers.kp.split", "lower")]
    );
    assert!((near[0].value - (0.3 + 0.995 * 3.7)).abs() < 1e-12);
    assert_eq!((near[0].lower, near[0].upper), (0.3, 4.0));
}

/// The committed fair-comparison jobs parse and differ only in the controller and its free
/// set: the same budget, search seed, solver, cost, training and held-out validation runs.
#[test]
fn the_fair_comparison_jobs_share_everything_but_the_controller() {
    let fuzzy = Job::from_toml_str(include_str!("../../../docs/tune/fuzzy-whole.toml")).unwrap();
    let pid = Job::from_toml_str(include_str!("../../../docs/tune/pid.toml")).unwrap();
    assert_eq!(fuzzy.controller.to_string(), "fuzzy");
    assert_eq!(pid.controller.to_string(), "pid");
    assert_eq!(fuzzy.max_evals, pid.max_evals);
    assert_eq!(fuzzy.seed, pid.seed);
    assert_eq!(fuzzy.solver, pid.solver);
    assert_eq!(fuzzy.cost, pid.cost);
    assert_eq!(fuzzy.training, pid.training);
    assert_eq!(fuzzy.validation, pid.validation);
    assert!(fuzzy
        .validation
        .seeds
        .iter()
        .all(|s| !fuzzy.training.seeds.contains(s)));
    assert_eq!(fuzzy.base, pid.base);
    let base = search_base(&fuzzy).unwrap();
    let whole = fuzzy.space(&base).unwrap();
    // Per group: 8 gain quantities, 2 + 2 input center dimensions, 3 × 2 output center
    // dimensions and 75 rule cells.
    assert_eq!(whole.dim(), 2 * (8 + 4 + 6 + 75));
}

/// A whole run over output centers and a rule table: the report's `near_bounds` are exactly
/// the continuous dimensions of `best.search` within 1 % of their box's width from a bound
/// (re-derived here from the reported numbers), `report.md` names the same ones, and
/// `tuned.toml` (a patch over `paper`) reproduces the reported output centers and rule table.
#[test]
fn a_whole_structure_run_reports_its_pressed_dimensions_and_writes_its_structure() {
    use quadform_tune::{tune, RunOptions, TuneRequest};
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("structure_run");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let job = Job::from_toml_str(
        r#"
max_evals = 8
[training]
scenarios = ["nominal"]
seeds = [5]
duration = 1.0
[validation]
seeds = [7]
duration = 1.0
[solver]
particles = 4
[params.z]
kp_min = [0.3, 1.0]
out_centers = "symmetric"
rules = ["kd"]
"#,
    )
    .unwrap();
    let request = TuneRequest {
        options: RunOptions {
            dir: dir.clone(),
            ..RunOptions::default()
        },
        write_fmu: None,
        command: "test".into(),
        threads: 1,
        began: std::time::Instant::now(),
        notify: |_| {},
        pick: quadform_tune::front::Pick::Knee,
    };
    tune(&job, &request).unwrap();
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    let search = report["best"]["search"].as_object().unwrap();
    assert_eq!(search.len(), 1 + 6 + 25);
    let mut expect: Vec<&str> = search
        .iter()
        .filter(|(name, _)| !name.contains(".rules."))
        .filter(|(_, d)| {
            let (v, lo, hi) = (
                d["best"].as_f64().unwrap(),
                d["lower"].as_f64().unwrap(),
                d["upper"].as_f64().unwrap(),
            );
            v - lo <= 0.01 * (hi - lo) || hi - v <= 0.01 * (hi - lo)
        })
        .map(|(name, _)| name.as_str())
        .collect();
    expect.sort_unstable();
    let near = report["best"]["near_bounds"].as_array().unwrap();
    let mut got: Vec<&str> = near.iter().map(|n| n["name"].as_str().unwrap()).collect();
    got.sort_unstable();
    assert_eq!(got, expect);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains(&format!("## Within 1 % of a bound ({} of 32", near.len())),
        "{md}"
    );
    for n in &got {
        assert!(md.contains(&format!("- `{n}` = ")), "{n}");
    }
    let tuned = std::fs::read_to_string(dir.join("tuned.toml")).unwrap();
    let paper = quadform_model::preset::Preset::Paper.scenario().unwrap();
    let patch: toml::Table = toml::from_str(&tuned).unwrap();
    let s = quadform_model::Scenario::from_table_over(&paper, patch).unwrap();
    let best = &report["best"]["params"];
    let z = s.fuzzy.get(Channel::Z);
    let kd_centers: Vec<f64> = best["fuzzy.z.out_mf.kd"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(kd_centers, z.out_mf.kd);
    let table: Vec<Vec<String>> = serde_json::from_value(best["fuzzy.z.rules.kd"].clone()).unwrap();
    let written: Vec<Vec<String>> = z
        .rules
        .kd
        .iter()
        .map(|row| row.iter().map(|t| t.name().to_string()).collect())
        .collect();
    assert_eq!(table, written);
}
