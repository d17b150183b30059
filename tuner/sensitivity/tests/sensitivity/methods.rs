//! The estimators against closed forms: Sobol indices of Ishigami and the G-function with
//! bootstrap half-widths matching the spread of independent replicates, Morris μ* of the
//! G-function and of a linear function, one-at-a-time sweeps of Ishigami.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use quadform_sensitivity::{analyze, evaluate, functions, Analysis, Plan, TestFunction};

use crate::fixtures::{morris_job, plan_of, run_builtin, sobol_job};

// ---------------------------------------------------------------- Sobol

#[test]
fn ishigami_sobol_indices_match_analytic_values() {
    let plan = plan_of(&sobol_job("ishigami", 1 << 14, 2024));
    assert_eq!(
        plan.rows.len(),
        (1 << 14) * (3 + 2),
        "N (D + 2) evaluations"
    );
    let Analysis::Sobol(r) = run_builtin(&plan) else {
        panic!("sobol analysis")
    };
    let r = &r[0];
    // Published analytic values for a = 7, b = 0.1.
    let s1 = [0.3139, 0.4424, 0.0];
    let st = [0.5576, 0.4424, 0.2437];
    for i in 0..3 {
        assert!(
            (r.s1[i] - s1[i]).abs() < 0.01,
            "S1[{i}] = {} vs {}",
            r.s1[i],
            s1[i]
        );
        assert!(
            (r.st[i] - st[i]).abs() < 0.01,
            "ST[{i}] = {} vs {}",
            r.st[i],
            st[i]
        );
        // Half-widths: positive, and small at this N (SALib gives ~0.01-0.03 here).
        assert!(
            r.s1_conf[i] > 0.0 && r.s1_conf[i] < 0.05,
            "S1_conf[{i}] = {}",
            r.s1_conf[i]
        );
        assert!(
            r.st_conf[i] > 0.0 && r.st_conf[i] < 0.05,
            "ST_conf[{i}] = {}",
            r.st_conf[i]
        );
    }
    assert_eq!(r.evaluations, plan.rows.len());
}

#[test]
fn g_function_sobol_indices_match_analytic_values() {
    let plan = plan_of(&sobol_job("sobol_g", 1 << 13, 5));
    let Analysis::Sobol(r) = run_builtin(&plan) else {
        panic!("sobol analysis")
    };
    let (s1, st) = (
        TestFunction::SobolG.first_order(),
        TestFunction::SobolG.total(),
    );
    for i in 0..8 {
        assert!(
            (r[0].s1[i] - s1[i]).abs() < 0.02,
            "S1[{i}] = {} vs {}",
            r[0].s1[i],
            s1[i]
        );
        assert!(
            (r[0].st[i] - st[i]).abs() < 0.02,
            "ST[{i}] = {} vs {}",
            r[0].st[i],
            st[i]
        );
    }
}

/// A Saltelli plan like `template` but with A and B drawn i.i.d. uniform (ChaCha8, `seed`).
fn iid_saltelli(template: &Plan, samples: usize, seed: u64) -> Plan {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = template.factors.len();
    let mut rows = Vec::with_capacity(samples * (d + 2));
    for _ in 0..samples {
        let a: Vec<f64> = template
            .factors
            .iter()
            .map(|f| f.value(rng.random::<f64>()))
            .collect();
        let b: Vec<f64> = template
            .factors
            .iter()
            .map(|f| f.value(rng.random::<f64>()))
            .collect();
        rows.push(a.clone());
        for i in 0..d {
            let mut ab = a.clone();
            ab[i] = b[i];
            rows.push(ab);
        }
        rows.push(b);
    }
    Plan {
        rows,
        ..template.clone()
    }
}

/// Mean and z·std over replicates of index `i` of S1, and the mean bootstrap half-width.
fn replicate_spread(plans: &[Plan], i: usize) -> (f64, f64) {
    let runs: Vec<(f64, f64)> = plans
        .iter()
        .map(|p| match run_builtin(p) {
            Analysis::Sobol(r) => (r[0].s1[i], r[0].s1_conf[i]),
            _ => unreachable!(),
        })
        .collect();
    let n = runs.len() as f64;
    let mean = runs.iter().map(|r| r.0).sum::<f64>() / n;
    let sd = (runs.iter().map(|r| (r.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (
        1.959963984540054 * sd,
        runs.iter().map(|r| r.1).sum::<f64>() / n,
    )
}

#[test]
fn bootstrap_half_width_matches_the_spread_of_independent_replicates() {
    // With i.i.d. designs the bootstrap models the sampling exactly: its half-width should match
    // z × the standard deviation of S1 over 40 independent replicates.
    let template = plan_of(&sobol_job("ishigami", 512, 1));
    let iid: Vec<Plan> = (0..40)
        .map(|seed| iid_saltelli(&template, 512, 500 + seed))
        .collect();
    for i in 0..3 {
        let (spread, boot) = replicate_spread(&iid, i);
        let ratio = boot / spread;
        assert!(
            (0.7..1.4).contains(&ratio),
            "S1[{i}]: bootstrap {boot} vs replicate spread {spread}"
        );
    }
    // The scrambled Sobol design is more accurate than i.i.d. sampling, so there the same
    // half-width is conservative (never an underestimate).
    let qmc: Vec<Plan> = (0..20)
        .map(|seed| plan_of(&sobol_job("ishigami", 512, 900 + seed)))
        .collect();
    for i in 0..3 {
        let (spread, boot) = replicate_spread(&qmc, i);
        assert!(
            boot > spread,
            "S1[{i}]: QMC bootstrap {boot} below replicate spread {spread}"
        );
    }
}

// ---------------------------------------------------------------- Morris

/// Expected μ* of the G-function under the Morris design, by enumerating the grid: each factor's
/// value at the time of another factor's step is uniform on the p levels and independent, and
/// every jump pair (l, l + p/2) is equally likely.
fn g_expected_mu_star(levels: usize) -> Vec<f64> {
    let a = functions::SOBOL_G_A;
    let u = |l: usize| l as f64 / (levels - 1) as f64;
    let g = |x: f64, ai: f64| ((4.0 * x - 2.0).abs() + ai) / (1.0 + ai);
    let half = levels / 2;
    let delta = levels as f64 / (2.0 * (levels - 1) as f64);
    let mean_g: Vec<f64> = a
        .iter()
        .map(|&ai| (0..levels).map(|l| g(u(l), ai)).sum::<f64>() / levels as f64)
        .collect();
    (0..a.len())
        .map(|i| {
            let jump = (0..half)
                .map(|l| (g(u(l + half), a[i]) - g(u(l), a[i])).abs())
                .sum::<f64>()
                / half as f64
                / delta;
            jump * (0..a.len())
                .filter(|&j| j != i)
                .map(|j| mean_g[j])
                .product::<f64>()
        })
        .collect()
}

#[test]
fn morris_ranks_the_g_function_factors() {
    let plan = plan_of(&morris_job("sobol_g", 200, 4, 11));
    assert_eq!(plan.rows.len(), 200 * 9);
    let Analysis::Morris(r) = run_builtin(&plan) else {
        panic!("morris analysis")
    };
    let m = &r[0];
    // Documented ranking: x1 > x2 > x3 > x4 > {x5..x8}.
    for i in 0..4 {
        let rest = m.mu_star[i + 1..]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(m.mu_star[i] > rest, "mu* = {:?}", m.mu_star);
    }
    // And the values agree with the closed-form expectation (sampling error of 200 trajectories).
    let expected = g_expected_mu_star(4);
    for i in 0..8 {
        let rel = (m.mu_star[i] - expected[i]).abs() / expected[i];
        assert!(
            rel < 0.1,
            "mu*[{i}] = {} vs expected {}",
            m.mu_star[i],
            expected[i]
        );
        assert!(
            m.mu_star_conf[i] > 0.0 && m.mu_star_conf[i] < 0.2 * m.mu_star[i],
            "conf {:?}",
            m.mu_star_conf
        );
        assert!(m.mu[i].abs() <= m.mu_star[i] && m.sigma[i] > 0.0);
    }
}

#[test]
fn morris_elementary_effects_of_a_linear_function_are_exact() {
    // y = Σ c_i x_i: every elementary effect of factor i is c_i (hi_i − lo_i) per unit of the
    // normalised range; μ = c_i (hi − lo), μ* = |μ|, σ = 0.
    let toml = r#"
method = "morris"
trajectories = 8
levels = 6
seed = 3
[target]
function = "ishigami"
[[factors]]
name = "a"
lo = -1.0
hi = 3.0
[[factors]]
name = "b"
lo = 10.0
hi = 10.5
[[factors]]
name = "c"
lo = 0.0
hi = 2.0
"#;
    let plan = plan_of(toml);
    let c = [2.0, -4.0, 0.0];
    let y = evaluate(&plan, |x: &[f64]| {
        vec![c[0] * x[0] + c[1] * x[1] + c[2] * x[2]]
    })
    .expect("evaluate");
    let Analysis::Morris(r) = analyze(&plan, &y).expect("analyze") else {
        unreachable!()
    };
    let want = [2.0 * 4.0, -4.0 * 0.5, 0.0];
    for i in 0..3 {
        assert!(
            (r[0].mu[i] - want[i]).abs() < 1e-9,
            "mu[{i}] = {}",
            r[0].mu[i]
        );
        assert!((r[0].mu_star[i] - want[i].abs()).abs() < 1e-9);
        assert!(r[0].sigma[i] < 1e-9);
    }
    // Every row is on the 6-level grid of its factor.
    for row in &plan.rows {
        for (x, f) in row.iter().zip(&plan.factors) {
            let (lo, hi) = f.support();
            let level = (x - lo) / (hi - lo) * 5.0;
            assert!(
                (level - level.round()).abs() < 1e-9,
                "{x} is off the grid of {}",
                f.name
            );
        }
    }
}

// ---------------------------------------------------------------- one-at-a-time

#[test]
fn oat_sweeps_follow_the_function() {
    let toml = "method = \"oat\"\nlevels = 7\nnominal = [0.5, 1.0, 0.0]\n[target]\nfunction = \"ishigami\"\n";
    let plan = plan_of(toml);
    assert_eq!(plan.rows.len(), 3 * 7);
    let Analysis::Oat(r) = run_builtin(&plan) else {
        unreachable!()
    };
    let pi = std::f64::consts::PI;
    for i in 0..3 {
        for l in 0..7 {
            let v = -pi + l as f64 / 6.0 * 2.0 * pi;
            assert!((r[0].levels[i][l] - v).abs() < 1e-12);
            let mut x = [0.5, 1.0, 0.0];
            x[i] = v;
            assert_eq!(r[0].values[i][l], functions::ishigami(x[0], x[1], x[2]));
        }
    }
    // x2 alone: 7 sin² x2 over the sweep (levels include ±π/3·k): swing = 7·max sin² − 0.
    let s2: Vec<f64> = r[0].levels[1]
        .iter()
        .map(|&v| 7.0 * v.sin().powi(2))
        .collect();
    let want =
        s2.iter().copied().fold(f64::MIN, f64::max) - s2.iter().copied().fold(f64::MAX, f64::min);
    assert!((r[0].swing[1] - want).abs() < 1e-12);
}

// ---------------------------------------------------------------- Sobol second order

/// The Ishigami function's variances in closed form (a = 7, b = 0.1; x uniform on [−π, π]³):
/// V = a²/8 + b π⁴/5 + b² π⁸/18 + 1/2 and V13 = 8 b² π⁸/225.
fn ishigami_s13() -> f64 {
    let (a, b, pi) = (7.0f64, 0.1f64, std::f64::consts::PI);
    let v = a * a / 8.0 + b * pi.powi(4) / 5.0 + b * b * pi.powi(8) / 18.0 + 0.5;
    8.0 * b * b * pi.powi(8) / 225.0 / v
}

#[test]
fn ishigami_second_order_indices_match_the_closed_form() {
    let text = sobol_job("ishigami", 1 << 14, 2024).replacen(
        "[target]",
        "second_order = true\n[target]",
        1,
    );
    let plan = plan_of(&text);
    assert_eq!(plan.rows.len(), (1 << 14) * (2 * 3 + 2), "N (2D + 2) rows");
    let Analysis::Sobol(r) = run_builtin(&plan) else {
        panic!("sobol")
    };
    let r = &r[0];
    let (s2, conf) = (
        r.s2.as_ref().expect("S2"),
        r.s2_conf.as_ref().expect("S2_conf"),
    );
    let want = [[f64::NAN, 0.0, ishigami_s13()], [f64::NAN, f64::NAN, 0.0]];
    assert!((ishigami_s13() - 0.2437).abs() < 5e-5);
    for (i, k) in [(0, 1), (0, 2), (1, 2)] {
        let (got, half) = (s2[i][k], conf[i][k]);
        assert!(
            (got - want[i][k]).abs() <= half && half > 0.0 && half < 0.1,
            "S2[{i}][{k}] = {got} ± {half}, closed form {}",
            want[i][k]
        );
    }
    // Only the upper triangle is defined; S1 and ST still match their closed forms.
    assert!(s2[1][0].is_nan() && s2[0][0].is_nan() && conf[2][1].is_nan());
    for (i, (s1, st)) in [(0.3139, 0.5576), (0.4424, 0.4424), (0.0, 0.2437)]
        .into_iter()
        .enumerate()
    {
        assert!(
            (r.s1[i] - s1).abs() < 0.01 && (r.st[i] - st).abs() < 0.01,
            "{r:?}"
        );
    }
    // The JSON has S2 with nulls off the upper triangle; a first-order job has no S2 at all.
    let json = Analysis::Sobol(vec![r.clone()]).to_json();
    assert!(json["S2"][0][0].is_null() && json["S2"][0][2].is_number());
    let plain = run_builtin(&plan_of(&sobol_job("ishigami", 64, 1))).to_json();
    assert!(plain.get("S2").is_none() && plain.get("convergence").is_none());
}

#[test]
fn g_function_indices_match_the_closed_forms_to_second_order() {
    // G = ∏ g_i with g_i = (|4x − 2| + a_i)/(1 + a_i): V_i = 1/(3 (1 + a_i)²), V = ∏(1 + V_i) − 1,
    // S1_i = V_i/V, ST_i = V_i ∏_{k≠i}(1 + V_k)/V, and the second-order V_ik = V_i V_k.
    let a = functions::SOBOL_G_A;
    let vi: Vec<f64> = a.iter().map(|x| 1.0 / (3.0 * (1.0 + x).powi(2))).collect();
    let v = vi.iter().map(|x| 1.0 + x).product::<f64>() - 1.0;
    let text =
        sobol_job("sobol_g", 1 << 14, 17).replacen("[target]", "second_order = true\n[target]", 1);
    let plan = plan_of(&text);
    let Analysis::Sobol(r) = run_builtin(&plan) else {
        panic!("sobol")
    };
    let r = &r[0];
    for i in 0..8 {
        let st = vi[i]
            * (0..8)
                .filter(|&k| k != i)
                .map(|k| 1.0 + vi[k])
                .product::<f64>()
            / v;
        assert!((r.s1[i] - vi[i] / v).abs() < 0.02, "S1[{i}] = {}", r.s1[i]);
        assert!((r.st[i] - st).abs() < 0.02, "ST[{i}] = {}", r.st[i]);
    }
    // S12 = V1 V2 / V = (1/3)(1/12)/V ≈ 0.0598, the largest pair.
    let (s2, conf) = (
        r.s2.as_ref().expect("S2"),
        r.s2_conf.as_ref().expect("conf"),
    );
    let s12 = vi[0] * vi[1] / v;
    assert!((s12 - 0.0598).abs() < 5e-4, "{s12}");
    assert!(
        (s2[0][1] - s12).abs() <= conf[0][1],
        "S2[0][1] = {} ± {} vs {s12}",
        s2[0][1],
        conf[0][1]
    );
    // And an inert pair is zero within its half-width.
    assert!(
        s2[5][6].abs() <= conf[5][6],
        "S2[5][6] = {} ± {}",
        s2[5][6],
        conf[5][6]
    );
}

#[test]
fn convergence_reports_the_same_design_at_a_quarter_and_a_half() {
    let text =
        sobol_job("ishigami", 4096, 12).replacen("[target]", "convergence = true\n[target]", 1);
    let plan = plan_of(&text);
    assert!(plan.convergence);
    // convergence is an analysis setting: the rows and the job hash are those without it.
    let plain = plan_of(&sobol_job("ishigami", 4096, 12));
    assert_eq!((&plan.rows, &plan.job_hash), (&plain.rows, &plain.job_hash));
    let Analysis::Sobol(r) = run_builtin(&plan) else {
        panic!("sobol")
    };
    let c = r[0].convergence.as_ref().expect("convergence");
    assert_eq!(c.samples, [1024, 2048, 4096]);
    // Each column is what a plan of that size and seed gives (the same first points).
    for (s, n) in c.samples.iter().enumerate() {
        let Analysis::Sobol(small) = run_builtin(&plan_of(&sobol_job("ishigami", *n, 12))) else {
            panic!("sobol")
        };
        assert_eq!(
            crate::fixtures::bits(&c.s1[s]),
            crate::fixtures::bits(&small[0].s1),
            "N = {n}"
        );
        assert_eq!(
            crate::fixtures::bits(&c.st[s]),
            crate::fixtures::bits(&small[0].st)
        );
    }
    // A model whose second half of points behaves differently is flagged as unsettled: the
    // outputs of blocks 2048.. are x2-driven, of the first half x1-driven.
    let block = 5;
    let y: Vec<Vec<f64>> = plan
        .rows
        .iter()
        .enumerate()
        .map(|(row, x)| vec![if row / block < 2048 { x[0] } else { x[1] }])
        .collect();
    let Analysis::Sobol(moved) = analyze(&plan, &y).expect("analyze") else {
        panic!("sobol")
    };
    let c = moved[0].convergence.as_ref().expect("convergence");
    for what in ["S1[x1]", "S1[x2]", "ST[x1]", "ST[x2]"] {
        assert!(
            c.unsettled.contains(&what.to_string()),
            "{what}: {:?}",
            c.unsettled
        );
    }
    let md = Analysis::Sobol(moved.clone()).to_markdown();
    assert!(
        md.contains("Convergence of `y`") && md.contains("**no**"),
        "{md}"
    );
    // The settled Ishigami run flags fewer of its six indices.
    assert!(r[0].convergence.as_ref().expect("c").unsettled.len() < 4);
}
