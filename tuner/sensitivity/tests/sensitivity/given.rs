//! The given-data method δ: on a finished Sobol design's A and B rows and on a design of its
//! own, its first-order index against Ishigami's closed form, δ of an inert factor at zero
//! and of the only active one near one, and the refusals of designs without a random sample.

use quadform_sensitivity::{
    analyze, analyze_with, evaluate, plan, Analysis, Job, Method, SensitivityError,
};

use crate::fixtures::{bits2, builtin, job, morris_job, plan_of, sobol_job};

fn delta_of(a: Analysis) -> quadform_sensitivity::DeltaIndices {
    match a {
        Analysis::Delta(mut v) => v.remove(0),
        other => panic!("a delta analysis, got {:?}", other.method()),
    }
}

#[test]
fn delta_on_a_sobol_design_gives_a_second_opinion() {
    let plan = plan_of(&sobol_job("ishigami", 2048, 3).replacen(
        "[target]",
        "bootstrap = 100\n[target]",
        1,
    ));
    let y = evaluate(&plan, builtin(&plan)).expect("evaluate");
    let r = delta_of(analyze_with(&plan, &y, Some(Method::Delta)).expect("delta"));
    // The A and B rows: 2N points, with the plan's row count as evaluations.
    assert_eq!((r.samples, r.evaluations), (4096, 2048 * 5));
    // Equal-frequency classes give the first-order index (closed form 0.3139, 0.4424, 0).
    for (i, want) in [0.3139, 0.4424, 0.0].into_iter().enumerate() {
        assert!(
            (r.s1[i] - want).abs() < 0.03 && r.s1_conf[i] > 0.0,
            "S1[{i}] = {} ± {}",
            r.s1[i],
            r.s1_conf[i]
        );
    }
    // x3 has no first-order effect but moves the output's distribution through x1: δ sees it.
    for i in 0..3 {
        assert!(r.delta[i] > 0.05 && r.delta[i] < 1.0, "delta {:?}", r.delta);
        assert!(r.delta_conf[i] > 0.0 && r.delta_conf[i] < 0.1);
        // The bias reduction lowers the plug-in estimate (its bias is upward).
        assert!(r.delta[i] < r.delta_hat[i]);
    }
    // Its own method's analysis of the plan is unchanged.
    assert_eq!(
        analyze_with(&plan, &y, None).expect("sobol"),
        analyze(&plan, &y).expect("sobol")
    );
}

#[test]
fn delta_of_an_inert_factor_is_zero_and_of_the_only_active_one_large() {
    // y = x1: conditioning on x1 fixes y (δ1 → 1 as the classes narrow), x2 and x3 are inert.
    let text = "method = \"delta\"\nsamples = 4096\nseed = 4\nbootstrap = 100\n[target]\nfunction = \"ishigami\"\n";
    let plan = plan_of(text);
    let y = evaluate(&plan, |x: &[f64]| vec![x[0]]).expect("evaluate");
    let r = delta_of(analyze(&plan, &y).expect("delta"));
    assert!(r.delta[0] > 0.8, "delta {:?}", r.delta);
    assert!((r.s1[0] - 1.0).abs() < 0.01, "S1 {:?}", r.s1);
    for i in 1..3 {
        assert!(
            r.delta[i].abs() <= r.delta_conf[i],
            "inert x{}: {} ± {}",
            i + 1,
            r.delta[i],
            r.delta_conf[i]
        );
        assert!(r.s1[i].abs() < 0.02, "S1 {:?}", r.s1);
    }
}

#[test]
fn a_delta_design_is_the_a_matrix_of_the_sobol_design_of_its_seed() {
    let delta =
        plan_of("method = \"delta\"\nsamples = 64\nseed = 9\n[target]\nfunction = \"ishigami\"\n");
    let sobol = plan_of(&sobol_job("ishigami", 64, 9));
    let a: Vec<Vec<f64>> = sobol.rows.chunks(5).map(|b| b[0].clone()).collect();
    assert_eq!(bits2(&delta.rows), bits2(&a));
}

#[test]
fn designs_without_a_random_sample_are_refused() {
    let morris = plan_of(&morris_job("ishigami", 10, 4, 1));
    let y = evaluate(&morris, builtin(&morris)).expect("evaluate");
    let err = analyze_with(&morris, &y, Some(Method::Delta)).expect_err("morris");
    let msg = err.to_string();
    assert!(
        matches!(&err, SensitivityError::Config(c) if c.field == "method")
            && msg.contains("cannot analyse this morris plan")
            && msg.contains("grid"),
        "{msg}"
    );
    let oat = plan(&job(
        "method = \"oat\"\n[target]\nfunction = \"ishigami\"\n",
    ))
    .expect("oat");
    let y = evaluate(&oat, builtin(&oat)).expect("evaluate");
    let err = analyze_with(&oat, &y, Some(Method::Delta)).expect_err("oat");
    assert!(
        err.to_string().contains("cannot analyse this oat plan"),
        "{err}"
    );
    // A method that needs its own design cannot take another's rows.
    let sobol = plan_of(&sobol_job("ishigami", 16, 1));
    let y = evaluate(&sobol, builtin(&sobol)).expect("evaluate");
    let err = analyze_with(&sobol, &y, Some(Method::Morris)).expect_err("morris of sobol");
    assert!(
        err.to_string().contains("needs a design of its own"),
        "{err}"
    );
    // delta takes no Morris keys.
    let err = Job::from_toml("method = \"delta\"\nlevels = 4\n[target]\nfunction = \"ishigami\"\n")
        .expect_err("levels");
    assert!(
        err.to_string()
            .contains("does not apply to method = \"delta\""),
        "{err}"
    );
}
