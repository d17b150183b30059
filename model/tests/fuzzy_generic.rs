//! The generic exact Mamdani path against closed-form centroids and a brute-force aggregate
//! (rule by rule, no level merging) integrated on a fine grid.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quadform_model::fuzzy::generic::{
    AndMethod, FuzzyVariable, ImplicationMethod, InputCountError, Mamdani, MfShape, MfTerm, Rule,
};

fn term(name: &str, shape: MfShape) -> MfTerm {
    MfTerm {
        name: name.to_string(),
        shape,
    }
}

fn var(name: &str, range: [f64; 2], terms: Vec<MfTerm>) -> FuzzyVariable {
    FuzzyVariable {
        name: name.to_string(),
        range,
        terms,
    }
}

/// One input `x` on [0, 1] with a single term fully on, one output with the given term.
fn single(out: MfShape, implication: ImplicationMethod, weight: f64) -> Mamdani {
    Mamdani {
        name: "single".into(),
        and: AndMethod::Min,
        implication,
        inputs: vec![var(
            "x",
            [0.0, 1.0],
            vec![term("on", MfShape::Trapezoid([0.0, 0.0, 1.0, 1.0]))],
        )],
        outputs: vec![var("y", [-10.0, 10.0], vec![term("t", out)])],
        rules: vec![Rule {
            antecedents: vec![Some(0)],
            consequents: vec![Some(0)],
            weight,
        }],
    }
}

#[test]
fn closed_form_centroids_of_single_shapes() {
    // A triangle's centroid is (a + b + c)/3, scaled or not.
    for imp in [ImplicationMethod::Min, ImplicationMethod::Prod] {
        let y = single(MfShape::Triangle([-1.0, 0.5, 4.0]), imp, 1.0)
            .eval(&[0.5])
            .expect("one input")[0];
        assert!((y - 3.5 / 3.0).abs() < 1e-14, "{y}");
    }
    // Scaling keeps the shape, so the centroid too, at any weight.
    let y = single(
        MfShape::Triangle([-1.0, 0.5, 4.0]),
        ImplicationMethod::Prod,
        0.3,
    )
    .eval(&[0.2])
    .unwrap()[0];
    assert!((y - 3.5 / 3.0).abs() < 1e-14, "{y}");
    // Clipping [0, 0, 4] (right triangle, vertical left edge) at h: the clipped trapezoid
    // [0, 0, 4(1 − h), 4] has area 4(1 − h)h + 2h² and moment 8(1−h)²h + ∫ over the slope.
    let h: f64 = 0.25;
    let y = single(
        MfShape::Triangle([0.0, 0.0, 4.0]),
        ImplicationMethod::Min,
        h,
    )
    .eval(&[0.5])
    .unwrap()[0];
    let top = 4.0 * (1.0 - h);
    let area = top * h + 0.5 * (4.0 - top) * h;
    let moment = h * top * top / 2.0 + 0.5 * (4.0 - top) * h * (top + (4.0 - top) / 3.0);
    assert!(
        (y - moment / area).abs() < 1e-14,
        "{y} vs {}",
        moment / area
    );
    // Trapezoid [a, b, c, d] fully on: centroid by the standard formula.
    let (a, b, c, d) = (-2.0, 1.0, 2.0, 6.0);
    let y = single(
        MfShape::Trapezoid([a, b, c, d]),
        ImplicationMethod::Min,
        1.0,
    )
    .eval(&[0.5])
    .unwrap()[0];
    let want = (c * c + c * d + d * d - a * a - a * b - b * b) / (3.0 * (c + d - a - b));
    assert!((y - want).abs() < 1e-14, "{y} vs {want}");
    // Only the part inside the output range counts: [5, 8, 11] on [−10, 10] is cut at 10.
    let y = single(
        MfShape::Triangle([5.0, 8.0, 11.0]),
        ImplicationMethod::Min,
        1.0,
    )
    .eval(&[0.5])
    .unwrap()[0];
    let (a1, m1) = (1.5, 1.5 * (5.0 + 2.0 * 8.0) / 3.0); // rising part [5, 8]
    let (a2, m2) = (2.0 * (1.0 + 1.0 / 3.0) / 2.0, 0.0); // falling part [8, 10], heights 1 → 1/3
    let m2 = m2 + (2.0 / 6.0) * (1.0 * (2.0 * 8.0 + 10.0) + (1.0 / 3.0) * (8.0 + 20.0));
    assert!((y - (m1 + m2) / (a1 + a2)).abs() < 1e-13, "{y}");
}

#[test]
fn empty_aggregate_gives_the_midpoint_and_counts_are_checked() {
    let mut m = single(
        MfShape::Triangle([0.0, 1.0, 2.0]),
        ImplicationMethod::Min,
        1.0,
    );
    m.outputs[0].range = [-1.0, 5.0];
    m.inputs[0].terms[0].shape = MfShape::Triangle([0.5, 0.75, 1.0]);
    assert_eq!(m.eval(&[0.1]).unwrap(), vec![2.0]);
    assert_eq!(
        m.eval(&[0.1, 0.2]),
        Err(InputCountError {
            expected: 1,
            found: 2
        })
    );
    assert!(m.eval(&[f64::NAN]).unwrap()[0].is_nan());
}

#[test]
fn validation_reports_the_offending_path() {
    let good = single(
        MfShape::Triangle([0.0, 1.0, 2.0]),
        ImplicationMethod::Min,
        1.0,
    );
    assert_eq!(good.validate(), Ok(()));
    let field = |f: &dyn Fn(&mut Mamdani)| {
        let mut m = good.clone();
        f(&mut m);
        m.validate().expect_err("invalid").field
    };
    assert_eq!(field(&|m| m.name = "9lives".into()), "name");
    assert_eq!(
        field(&|m| m.outputs[0].name = "x".into()),
        "outputs[0].name"
    );
    assert_eq!(
        field(&|m| m.inputs[0].range = [1.0, 1.0]),
        "inputs[0].range"
    );
    assert_eq!(
        field(&|m| m.outputs[0].terms[0].shape = MfShape::Triangle([0.0, 2.0, 1.0])),
        "outputs[0].terms[0]"
    );
    assert_eq!(
        field(&|m| m.outputs[0].terms[0].name = "then".into()),
        "outputs[0].terms[0]"
    );
    assert_eq!(field(&|m| m.rules[0].weight = 1.5), "rules[0]");
    assert_eq!(
        field(&|m| m.rules[0].consequents = vec![Some(1)]),
        "rules[0]"
    );
    assert_eq!(field(&|m| m.rules[0].antecedents = vec![None]), "rules[0]");
    assert_eq!(field(&|m| m.inputs.clear()), "inputs");
}

/// A random system: 2 inputs, 2 outputs, trimf/trapmf terms (vertical edges possible, terms
/// poking out of the range), random rules with don't-cares and weights.
fn arb_system() -> impl Strategy<Value = Mamdani> {
    let shape = (prop::array::uniform4(-1.2f64..1.2), any::<bool>()).prop_map(|(mut p, tri)| {
        p.sort_by(f64::total_cmp);
        if tri {
            MfShape::Triangle([p[0], p[1], p[3]])
        } else {
            MfShape::Trapezoid(p)
        }
    });
    let terms = prop::collection::vec(shape, 1..5);
    let rule = (
        prop::array::uniform2(0usize..6),
        prop::array::uniform2(0usize..6),
        prop::sample::select(vec![1.0, 0.5, 0.8, 0.0]),
    );
    (
        prop::array::uniform4(terms),
        prop::collection::vec(rule, 1..20),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(vars, rules, prod_and, prod_imp)| {
            let names = ["a", "b", "u", "v"];
            let vars: Vec<FuzzyVariable> = vars
                .into_iter()
                .zip(names)
                .map(|(ts, n)| {
                    let terms = ts
                        .into_iter()
                        .enumerate()
                        .map(|(k, s)| term(&format!("t{k}"), s))
                        .collect();
                    var(n, [-1.0, 1.0], terms)
                })
                .collect();
            let pick = |k: usize, v: &FuzzyVariable| {
                if k == 0 {
                    None
                } else {
                    Some((k - 1) % v.terms.len())
                }
            };
            let rules = rules
                .into_iter()
                .map(|(a, c, w)| {
                    let mut antecedents = vec![pick(a[0], &vars[0]), pick(a[1], &vars[1])];
                    if antecedents.iter().all(Option::is_none) {
                        antecedents[0] = Some(0);
                    }
                    let mut consequents = vec![pick(c[0], &vars[2]), pick(c[1], &vars[3])];
                    if consequents.iter().all(Option::is_none) {
                        consequents[1] = Some(0);
                    }
                    Rule {
                        antecedents,
                        consequents,
                        weight: w,
                    }
                })
                .collect();
            let mut it = vars.into_iter();
            let inputs = vec![it.next().unwrap(), it.next().unwrap()];
            let outputs = it.collect();
            Mamdani {
                name: "random".into(),
                and: if prod_and {
                    AndMethod::Prod
                } else {
                    AndMethod::Min
                },
                implication: if prod_imp {
                    ImplicationMethod::Prod
                } else {
                    ImplicationMethod::Min
                },
                inputs,
                outputs,
                rules,
            }
        })
}

/// Brute force, independent of the exact path's level merging: every rule's implied set
/// evaluated pointwise, max over rules, trapezoid rule on `n` + 1 samples. Returns the centroid
/// and the area of each output's aggregate.
fn brute_force(m: &Mamdani, x: &[f64], n: usize) -> Vec<(f64, f64)> {
    let x: Vec<f64> = x
        .iter()
        .zip(&m.inputs)
        .map(|(&v, var)| v.clamp(var.range[0], var.range[1]))
        .collect();
    let strength: Vec<f64> = m
        .rules
        .iter()
        .map(|r| {
            let mus: Vec<f64> = r
                .antecedents
                .iter()
                .zip(&m.inputs)
                .zip(&x)
                .filter_map(|((a, v), &xi)| a.map(|k| v.terms[k].shape.trapezoid().membership(xi)))
                .collect();
            let and = match m.and {
                AndMethod::Min => mus.iter().copied().fold(1.0, f64::min),
                AndMethod::Prod => mus.iter().product(),
            };
            r.weight * and
        })
        .collect();
    m.outputs
        .iter()
        .enumerate()
        .map(|(o, out)| {
            let [lo, hi] = out.range;
            let (mut area, mut moment) = (0.0, 0.0);
            for i in 0..=n {
                let y = lo + (hi - lo) * i as f64 / n as f64;
                let mut mu = 0.0f64;
                for (r, &s) in m.rules.iter().zip(&strength) {
                    if let Some(k) = r.consequents[o] {
                        let t = out.terms[k].shape.trapezoid().membership(y);
                        let v = match m.implication {
                            ImplicationMethod::Min => s.min(t),
                            ImplicationMethod::Prod => s * t,
                        };
                        mu = mu.max(v);
                    }
                }
                let w = if i == 0 || i == n { 0.5 } else { 1.0 };
                area += w * mu;
                moment += w * mu * y;
            }
            let step = (hi - lo) / n as f64;
            let y = if area > 0.0 {
                moment / area
            } else {
                0.5 * (lo + hi)
            };
            (y, area * step)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 150, rng_seed: RngSeed::Fixed(7), ..ProptestConfig::default() })]

    /// Exact vs brute force on 200 001 samples (step h = 1e-5). Vertical edges make the sampled
    /// integral first-order accurate: each jump (≤ 1, at most 8 per output) costs ≤ h/2 in area
    /// and in moment (|y| ≤ 1), so the centroid error is ≤ 2·8·(h/2)/A = 8e-5/A; the tolerance
    /// is 1e-4/A, A the aggregate's area.
    #[test]
    fn exact_path_matches_brute_force(m in arb_system(), x in prop::array::uniform2(-1.3f64..1.3)) {
        prop_assert_eq!(m.validate(), Ok(()));
        let exact = m.eval(&x).expect("two inputs");
        let brute = brute_force(&m, &x, 200_000);
        for (e, &(b, area)) in exact.iter().zip(&brute) {
            prop_assert!(e.is_finite() && (-1.0..=1.0).contains(e), "{e}");
            let tol = if area > 0.0 { 1e-4 / area } else { 0.0 };
            prop_assert!((e - b).abs() <= tol, "exact {e} vs brute force {b} (area {area})");
        }
    }
}

#[test]
fn exact_path_matches_brute_force_tightly_without_vertical_edges() {
    // Continuous terms only: the sampled integral is second order (kink error ≤ Δslope·step²/8),
    // so agreement to 1e-8 is expected.
    let tri = |a: f64, b: f64, c: f64| MfShape::Triangle([a, b, c]);
    let m = Mamdani {
        name: "smooth".into(),
        and: AndMethod::Prod,
        implication: ImplicationMethod::Min,
        inputs: vec![
            var(
                "p",
                [-1.0, 1.0],
                vec![
                    term("lo", tri(-2.0, -1.0, 0.5)),
                    term("hi", tri(-0.5, 1.0, 2.0)),
                ],
            ),
            var(
                "q",
                [0.0, 3.0],
                vec![
                    term("lo", tri(-1.0, 0.0, 2.0)),
                    term("hi", tri(1.0, 3.0, 4.0)),
                ],
            ),
        ],
        outputs: vec![var(
            "r",
            [-2.0, 2.0],
            vec![
                term("n", MfShape::Trapezoid([-2.5, -1.5, -1.0, 0.2])),
                term("z", tri(-0.7, 0.1, 0.6)),
                term("p", MfShape::Trapezoid([0.0, 0.9, 1.2, 2.6])),
            ],
        )],
        rules: vec![
            Rule {
                antecedents: vec![Some(0), Some(0)],
                consequents: vec![Some(0)],
                weight: 1.0,
            },
            Rule {
                antecedents: vec![Some(0), Some(1)],
                consequents: vec![Some(1)],
                weight: 0.7,
            },
            Rule {
                antecedents: vec![Some(1), None],
                consequents: vec![Some(2)],
                weight: 1.0,
            },
            Rule {
                antecedents: vec![None, Some(1)],
                consequents: vec![Some(1)],
                weight: 0.9,
            },
        ],
    };
    for (i, x) in [
        [-0.9, 0.2],
        [0.0, 1.5],
        [0.3, 2.9],
        [0.95, 0.1],
        [-0.2, 1.1],
    ]
    .iter()
    .enumerate()
    {
        let exact = m.eval(x).unwrap()[0];
        let brute = brute_force(&m, x, 400_000)[0].0;
        assert!((exact - brute).abs() < 1e-8, "case {i}: {exact} vs {brute}");
    }
}
