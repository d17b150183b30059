//! The closed-form fast path against the generic exact path, hand-computed cases, a sampled
//! centroid, and the membership-function construction of design §3.1.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quadform_model::fuzzy::terms::output_shape;
use quadform_model::fuzzy::{
    output_centroid, FuzzySystem, InputMf, Mamdani, RuleSet, RuleTable, Term, Trapezoid,
    PAPER_RULES,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn generic(m: &Mamdani, e: f64, de: f64) -> [f64; 3] {
    let y = m.eval(&[e, de]).expect("two inputs");
    [y[0], y[1], y[2]]
}

/// Closed form vs generic on the 401×401 grid over [−2, 2]² (step 0.01) plus 10 000 random
/// points over [−2.5, 2.5]² (clamping included); returns the largest difference.
fn max_diff_dense(sys: &FuzzySystem, seed: u64) -> f64 {
    let m = sys.to_mamdani();
    let mut worst = 0.0f64;
    let mut check = |e: f64, de: f64| {
        let fast = sys.eval(e, de);
        let slow = generic(&m, e, de);
        for k in 0..3 {
            let d = (fast[k] - slow[k]).abs();
            assert!(
                d <= 1e-12,
                "({e}, {de}) output {k}: closed form {} vs generic {}",
                fast[k],
                slow[k]
            );
            worst = worst.max(d);
        }
    };
    for i in 0..=400 {
        for j in 0..=400 {
            check(-2.0 + 0.01 * i as f64, -2.0 + 0.01 * j as f64);
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..10_000 {
        check(rng.random_range(-2.5..2.5), rng.random_range(-2.5..2.5));
    }
    worst
}

fn mf(centers: [f64; 5], width: f64, overlap: f64, shift: f64) -> InputMf {
    InputMf {
        centers,
        width,
        overlap,
        shift,
    }
}

/// A table unlike the paper's: rows reversed and columns rotated by `rot`.
fn other_table(t: &RuleTable, rot: usize) -> RuleTable {
    let mut out = *t;
    for (j, row) in out.iter_mut().enumerate() {
        for (i, cell) in row.iter_mut().enumerate() {
            *cell = t[4 - j][(i + rot) % 5];
        }
    }
    out
}

#[test]
fn closed_form_equals_generic_for_the_paper_system() {
    let worst = max_diff_dense(&FuzzySystem::paper(), 1);
    assert!(worst <= 1e-12);
}

#[test]
fn closed_form_equals_generic_for_non_default_membership_functions() {
    let uneven = [-2.0, -1.3, -0.2, 0.9, 1.8];
    let configs = [
        (
            mf([-2.0, -1.0, 0.0, 1.0, 2.0], 0.5, 1.0, 0.0),
            mf([-2.0, -1.0, 0.0, 1.0, 2.0], 1.7, 0.4, 0.0),
        ),
        (
            mf(uneven, 1.0, 1.0, 0.7),
            mf([-1.5, -0.5, 0.0, 0.5, 1.5], 1.2, 0.8, -1.0),
        ),
        (mf(uneven, 3.0, 0.05, -0.4), mf(uneven, 0.25, 1.0, 1.0)),
        (
            mf([-1.9, -1.0, 0.3, 0.4, 2.0], 0.6, 0.3, 0.25),
            mf([-2.0, -1.99, 0.0, 1.99, 2.0], 2.2, 0.7, 0.5),
        ),
    ];
    for (n, (e, de)) in configs.iter().enumerate() {
        let sys = FuzzySystem::new(e, de, &RuleSet::default()).expect("valid configuration");
        max_diff_dense(&sys, 10 + n as u64);
    }
}

#[test]
fn closed_form_equals_generic_with_separate_tables() {
    let rules = RuleSet {
        kp: PAPER_RULES,
        kd: other_table(&PAPER_RULES, 0),
        alpha: other_table(&PAPER_RULES, 2),
    };
    assert!(!rules.shared());
    let sys = FuzzySystem::new(
        &mf([-2.0, -1.2, 0.1, 0.8, 2.0], 1.3, 0.6, 0.2),
        &InputMf::default(),
        &rules,
    )
    .expect("valid");
    max_diff_dense(&sys, 20);
    // The outputs differ from each other, so the per-table path is really taken.
    let differ = (0..=40)
        .flat_map(|i| (0..=40).map(move |j| (-2.0 + 0.1 * i as f64, -2.0 + 0.1 * j as f64)))
        .filter(|&(e, de)| {
            let y = sys.eval(e, de);
            (y[0] - y[1]).abs() > 1e-3 && (y[1] - y[2]).abs() > 1e-3 && (y[0] - y[2]).abs() > 1e-3
        })
        .count();
    assert!(
        differ > 100,
        "only {differ} points with three different outputs"
    );
}

#[test]
fn hand_checked_cases() {
    let sys = FuzzySystem::paper();
    // (PL, PL) alone, fully fired: a lone PL triangle [1, 2, 3] has its centroid at 2.
    assert!((sys.eval(2.0, 2.0)[0] - 2.0).abs() < 1e-15);
    assert!((sys.eval(-2.0, -2.0)[0] + 2.0).abs() < 1e-15);
    // Clamping: beyond the universe is the edge.
    assert_eq!(sys.eval(7.0, 3.0), sys.eval(2.0, 2.0));
    // (Z, Z) alone: the Z triangle, centroid 0.
    assert_eq!(sys.eval(0.0, 0.0), [0.0; 3]);
    // e = 1.5 (PS 0.5, PL 0.5), ė = 0 (Z 1): Z and PS clipped at 0.5. By hand the aggregate is
    // y+1 on [−1, −½], ½ on [−½, 3/2], 2−y on [3/2, 2]: area 5/4, moment 5/8, centroid ½.
    assert!((sys.eval(1.5, 0.0)[0] - 0.5).abs() < 1e-15);
    // e = 1.25 (PS ¾, PL ¼), ė = 0: Z clipped at ¾, PS at ¼. Pieces by hand: area 19/16,
    // moment 11/32, centroid 11/38.
    assert!((sys.eval(1.25, 0.0)[1] - 11.0 / 38.0).abs() < 1e-15);
    // NaN in, NaN out (never a silent 0).
    assert!(sys.eval(f64::NAN, 0.0).iter().all(|y| y.is_nan()));
}

/// The centroid by brute force: the aggregate sampled at 600 001 points, trapezoid rule.
fn sampled_centroid(h: &[f64; 5]) -> f64 {
    let n = 600_000;
    let (mut area, mut moment) = (0.0, 0.0);
    for i in 0..=n {
        let y = -3.0 + 6.0 * i as f64 / n as f64;
        let mu = Term::ALL
            .iter()
            .map(|&t| h[t.index()].min(output_shape(t).membership(y)))
            .fold(0.0, f64::max);
        let w = if i == 0 || i == n { 0.5 } else { 1.0 };
        area += w * mu;
        moment += w * mu * y;
    }
    moment / area
}

#[test]
fn output_centroid_matches_a_sampled_integral() {
    // Step 1e-5: the trapezoid rule is exact on linear pieces, each kink costs at most
    // Δslope·step²/8 = 2.5e-11 of area; with ~20 kinks and area ≥ 0.1 the centroid is good to 1e-8.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..40 {
        let mut h = [0.0; 5];
        for v in &mut h {
            *v = if rng.random_bool(0.3) {
                0.0
            } else {
                rng.random_range(0.05..1.0)
            };
        }
        if h.iter().all(|&v| v == 0.0) {
            h[2] = 0.5;
        }
        let exact = output_centroid(&h);
        let sampled = sampled_centroid(&h);
        assert!(
            (exact - sampled).abs() < 1e-8,
            "{h:?}: {exact} vs {sampled}"
        );
    }
    assert_eq!(output_centroid(&[0.0; 5]), 0.0);
    assert_eq!(output_centroid(&[0.0, 0.0, 0.0, 0.0, 1.0]), 2.0);
}

#[test]
fn antisymmetry_holds_exactly_where_the_table_is_antisymmetric() {
    let anti = |j: usize, i: usize| PAPER_RULES[4 - j][4 - i] == PAPER_RULES[j][i].negated();
    let cells = (0..25).filter(|c| anti(c / 5, c % 5)).count();
    assert_eq!(cells, 17, "Table 1 is antisymmetric in 17 of 25 cells");
    // It is symmetric under swapping e and ė: t[i][j] = t[j][i].
    assert!((0..25).all(|c| PAPER_RULES[c / 5][c % 5] == PAPER_RULES[c % 5][c / 5]));
    // The default partition is symmetric, so y(−e, −ė) = −y(e, ė) wherever every fired cell is
    // an antisymmetric one; elsewhere it must fail somewhere.
    let sys = FuzzySystem::paper();
    let shapes = InputMf::default().shapes();
    let (mut held, mut broken) = (0, 0);
    for i in 0..=80 {
        for j in 0..=80 {
            let (e, de) = (-2.0 + 0.05 * i as f64, -2.0 + 0.05 * j as f64);
            let fired_all_anti = (0..5).all(|r| {
                (0..5).all(|c| {
                    shapes[r].membership(de).min(shapes[c].membership(e)) == 0.0 || anti(r, c)
                })
            });
            let (y, ym) = (sys.eval(e, de)[0], sys.eval(-e, -de)[0]);
            if fired_all_anti {
                assert!((y + ym).abs() < 1e-12, "({e}, {de}): {y} vs {ym}");
                held += 1;
            } else if (y + ym).abs() > 1e-3 {
                broken += 1;
            }
        }
    }
    assert!(held > 1000 && broken > 100, "held {held}, broken {broken}");
    // A named witness: at (0.5, −1.5) the fired cells give NS, Z, PS at ½ → 0, while the mirror
    // (−0.5, 1.5) fires PS, Z, PL → positive.
    assert!(sys.eval(0.5, -1.5)[0].abs() < 1e-15);
    assert!(sys.eval(-0.5, 1.5)[0] > 0.3);
}

#[test]
fn default_partition_is_the_papers_triangles() {
    let s = InputMf::default().shapes();
    assert_eq!(s[0], Trapezoid::new(-2.0, -2.0, -2.0, -1.0));
    assert_eq!(s[2], Trapezoid::triangle(-1.0, 0.0, 1.0));
    assert_eq!(s[4], Trapezoid::new(1.0, 2.0, 2.0, 2.0));
    // Ruspini partition: the memberships sum to 1 everywhere on [−2, 2].
    for i in 0..=4000 {
        let x = -2.0 + 0.001 * i as f64;
        let sum: f64 = s.iter().map(|t| t.membership(x)).sum();
        assert!((sum - 1.0).abs() < 1e-12, "x = {x}: {sum}");
    }
}

#[test]
fn width_overlap_and_shift_by_hand() {
    // Default centers, w = 0.5, o = 0.6: NS = [−1.5, −1.2, −0.8, −0.5].
    let s = mf([-2.0, -1.0, 0.0, 1.0, 2.0], 0.5, 0.6, 0.0).shapes();
    let ns = s[1].vertices();
    for (got, want) in ns.iter().zip([-1.5, -1.2, -0.8, -0.5]) {
        assert!((got - want).abs() < 1e-15, "{ns:?}");
    }
    assert_eq!(s[0].vertices()[..2], [-2.0, -2.0]);
    assert!((s[0].c - (-1.8)).abs() < 1e-15 && (s[0].d - (-1.5)).abs() < 1e-15);
    // Uneven gaps: each side uses its own gap (w = 2, o = 1): Z at 0.1 between −1 and 0.5.
    let z = mf([-2.0, -1.0, 0.1, 0.5, 2.0], 2.0, 1.0, 0.0).shapes()[2].vertices();
    assert!(
        (z[0] - (0.1 - 2.2)).abs() < 1e-15
            && z[1] == 0.1
            && z[2] == 0.1
            && (z[3] - 0.9).abs() < 1e-15
    );
    // Shift s = 1 with g_min = 1 moves the inner centers by ½.
    assert_eq!(
        mf([-2.0, -1.0, 0.0, 1.0, 2.0], 1.0, 1.0, 1.0).shifted_centers(),
        [-2.0, -0.5, 0.5, 1.5, 2.0]
    );
    // g_min = 0.4 (between 0.6 and 1.0), s = −0.5: Δ = −0.1.
    let c = mf([-2.0, -1.0, 0.6, 1.0, 2.0], 1.0, 1.0, -0.5).shifted_centers();
    for (got, want) in c.iter().zip([-2.0, -1.1, 0.5, 0.9, 2.0]) {
        assert!((got - want).abs() < 1e-15, "{c:?}");
    }
    // The repair when validation is bypassed: s = 5 saturates at g_4 − g_min/2 = ½.
    assert_eq!(
        mf([-2.0, -1.0, 0.0, 1.0, 2.0], 1.0, 1.0, 5.0).shifted_centers(),
        [-2.0, -0.5, 0.5, 1.5, 2.0]
    );
}

#[test]
fn validation_names_field_value_and_range() {
    let bad = |m: InputMf| m.validate().expect_err("must be rejected");
    let d = InputMf::default();
    let e = bad(InputMf {
        centers: [-2.0, -1.0, 0.0, 0.0, 2.0],
        ..d
    });
    assert_eq!(e.field, "centers");
    assert!(e.allowed.contains("strictly increasing"));
    assert_eq!(
        bad(InputMf {
            centers: [-2.5, -1.0, 0.0, 1.0, 2.0],
            ..d
        })
        .field,
        "centers"
    );
    assert_eq!(
        bad(InputMf {
            centers: [-2.0, -1.0, f64::NAN, 1.0, 2.0],
            ..d
        })
        .field,
        "centers"
    );
    let e = bad(InputMf { width: 0.2, ..d });
    assert_eq!((e.field.as_str(), e.value.as_str()), ("width", "0.2"));
    assert!(e.allowed.contains("[0.25, 3]"));
    assert_eq!(bad(InputMf { overlap: 0.0, ..d }).field, "overlap");
    assert_eq!(bad(InputMf { overlap: 1.5, ..d }).field, "overlap");
    // The flat top (1 − o)/2 = 0.3 would exceed the half-base 0.25.
    let e = bad(InputMf {
        width: 0.25,
        overlap: 0.4,
        ..d
    });
    assert_eq!(e.field, "overlap");
    assert!(e.allowed.contains("narrower"));
    assert_eq!(bad(InputMf { shift: -1.01, ..d }).field, "shift");
    let e = FuzzySystem::new(&d, &InputMf { width: 9.0, ..d }, &RuleSet::default())
        .expect_err("bad de");
    assert_eq!(e.field, "de.width");
    let e =
        FuzzySystem::new(&InputMf { shift: 2.0, ..d }, &d, &RuleSet::default()).expect_err("bad e");
    assert_eq!(e.field, "e.shift");
}

#[test]
fn serde_forms() {
    assert_eq!(
        serde_json::to_string(&Term::PL).expect("serialise"),
        "\"PL\""
    );
    let rules: RuleSet = toml::from_str("").expect("defaults");
    assert_eq!(rules, RuleSet::default());
    assert!(rules.shared());
    assert_eq!(rules.kp, PAPER_RULES);
    let m: InputMf = toml::from_str("width = 0.5").expect("partial");
    assert_eq!(
        m,
        InputMf {
            width: 0.5,
            ..InputMf::default()
        }
    );
    assert!(toml::from_str::<InputMf>("widht = 0.5").is_err());
    let kd = "kd = [['NL','NL','NL','NL','NL'],['Z','Z','Z','Z','Z'],['Z','Z','Z','Z','Z'],\
              ['Z','Z','Z','Z','Z'],['PL','PL','PL','PL','PL']]";
    let r: RuleSet = toml::from_str(kd).expect("one table");
    assert_eq!(
        (r.kp, r.kd[0][3], r.kd[4][0]),
        (PAPER_RULES, Term::NL, Term::PL)
    );
    assert!(!r.shared());
}

/// A valid InputMf from arbitrary positive gaps scaled into [−2, 2].
fn arb_mf() -> impl Strategy<Value = InputMf> {
    (
        prop::array::uniform4(0.05f64..1.0),
        0.0f64..0.3,
        0.0f64..0.3,
        0.25f64..3.0,
        0.01f64..=1.0,
        -1.0f64..=1.0,
    )
        .prop_map(|(g, lo_pad, hi_pad, width, overlap, shift)| {
            let span = 4.0 - lo_pad - hi_pad;
            let total: f64 = g.iter().sum();
            let mut c = [-2.0 + lo_pad; 5];
            for k in 0..4 {
                c[k + 1] = c[k] + span * g[k] / total;
            }
            c[4] = c[4].min(2.0);
            // Keep the flat top narrower than the base.
            let overlap = overlap.max(1.0 - 2.0 * width + 1e-6).min(1.0);
            InputMf {
                centers: c,
                width,
                overlap,
                shift,
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, rng_seed: RngSeed::Fixed(5), ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_valid_mfs_agree_and_stay_in_bounds(
        e in arb_mf(), de in arb_mf(), pts in prop::collection::vec((-2.3f64..2.3, -2.3f64..2.3), 20)
    ) {
        prop_assert!(e.validate().is_ok(), "{:?}", e.validate());
        let sys = FuzzySystem::new(&e, &de, &RuleSet::default()).expect("valid");
        let m = sys.to_mamdani();
        for t in e.shapes().iter().chain(de.shapes().iter()) {
            prop_assert!(t.is_valid(), "{t:?}");
        }
        let c = e.shifted_centers();
        prop_assert!(c.windows(2).all(|w| w[0] < w[1]) && c[0] >= -2.0 && c[4] <= 2.0);
        for (x, v) in pts {
            let fast = sys.eval(x, v);
            let slow = generic(&m, x, v);
            for k in 0..3 {
                prop_assert!((fast[k] - slow[k]).abs() <= 1e-12, "({x}, {v}): {fast:?} vs {slow:?}");
                // K' = (y + 2)/4 spans [0, 1]: the centroid never leaves [−2, 2].
                prop_assert!(fast[k].abs() <= 2.0 + 1e-12);
            }
        }
    }

    #[test]
    fn repair_keeps_order_for_any_shift(e in arb_mf(), s in -50.0f64..50.0) {
        let m = InputMf { shift: s, ..e };
        let c = m.shifted_centers();
        prop_assert!(c.windows(2).all(|w| w[0] < w[1]), "{c:?}");
        prop_assert!(c[0] == e.centers[0] && c[4] == e.centers[4]);
        if s.abs() <= 1.0 {
            let g_min = e.centers.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
            for (got, c0) in c.iter().zip(e.centers).take(4).skip(1) {
                prop_assert!((got - (c0 + s * g_min / 2.0)).abs() < 1e-15);
            }
        }
    }
}
