//! MATLAB `.fis` and FuzzyLite `.fll` (design §3.1): export of the paper system checked line by
//! line against Table 1, lossless round trips of given and random systems, and files written
//! by hand in each tool's style. Malformed input is in fuzzy_file_errors.rs.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quadform_model::fuzzy::generic::{
    AndMethod, FuzzyVariable, ImplicationMethod, Mamdani, MfShape, MfTerm, Rule,
};
use quadform_model::fuzzy::{fis, fll, FuzzySystem, InputMf, RuleSet, Term, PAPER_RULES};

mod common {
    pub mod mamdani;
}
use common::mamdani::{paper, same_bits};

#[test]
fn paper_fis_has_the_expected_lines() {
    let text = fis::to_string(&paper());
    for line in [
        "[System]",
        "Name='fuzzy_pid'",
        "Type='mamdani'",
        "NumInputs=2",
        "NumOutputs=3",
        "NumRules=25",
        "AndMethod='min'",
        "ImpMethod='min'",
        "AggMethod='max'",
        "DefuzzMethod='centroid'",
        "[Input1]",
        "Name='e'",
        "Range=[-2 2]",
        "NumMFs=5",
        "MF1='NL':'trapmf',[-2 -2 -2 -1]",
        "MF2='NS':'trimf',[-2 -1 0]",
        "MF5='PL':'trapmf',[1 2 2 2]",
        "[Input2]",
        "Name='de'",
        "[Output3]",
        "Name='alpha'",
        "Range=[-3 3]",
        "MF1='NL':'trimf',[-3 -2 -1]",
        "MF5='PL':'trimf',[1 2 3]",
        "[Rules]",
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "missing `{line}` in\n{text}"
        );
    }
    // Rule lines `e de, kp kd alpha (1) : 1`, checked against Table 1 typed in again here:
    // row = ė label, column = e label.
    let table = [
        ["NL", "NL", "NS", "Z", "PS"],
        ["NL", "NS", "Z", "PS", "PL"],
        ["NS", "Z", "Z", "Z", "PS"],
        ["Z", "PS", "Z", "PS", "PL"],
        ["PS", "PL", "PS", "PL", "PL"],
    ];
    let names = ["NL", "NS", "Z", "PS", "PL"];
    let rules: Vec<&str> = text
        .lines()
        .skip_while(|l| *l != "[Rules]")
        .skip(1)
        .collect();
    assert_eq!(rules.len(), 25);
    for (j, row) in table.iter().enumerate() {
        for (i, out) in row.iter().enumerate() {
            let k = names.iter().position(|n| n == out).unwrap() + 1;
            let want = format!("{} {}, {k} {k} {k} (1) : 1", i + 1, j + 1);
            assert!(rules.contains(&want.as_str()), "missing rule `{want}`");
        }
    }
}

#[test]
fn paper_fll_has_the_expected_lines() {
    let text = fll::to_string(&paper());
    for line in [
        "Engine: fuzzy_pid",
        "InputVariable: e",
        "  range: -2 2",
        "  term: NL Trapezoid -2 -2 -2 -1",
        "  term: Z Triangle -1 0 1",
        "OutputVariable: kd",
        "  aggregation: Maximum",
        "  defuzzifier: Centroid",
        "  default: 0",
        "  term: PS Triangle 0 1 2",
        "  conjunction: Minimum",
        "  implication: Minimum",
        // (ė, e) = (PL, NL) → PS, (NS, PS) → PS, (Z, Z) → Z.
        "  rule: if e is NL and de is PL then kp is PS and kd is PS and alpha is PS",
        "  rule: if e is PS and de is NS then kp is PS and kd is PS and alpha is PS",
        "  rule: if e is Z and de is Z then kp is Z and kd is Z and alpha is Z",
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "missing `{line}` in\n{text}"
        );
    }
}

#[test]
fn non_default_system_round_trips_and_evaluates_the_same() {
    let e = InputMf {
        centers: [-2.0, -1.1, 0.1 + 0.2, 0.7, 1.9],
        width: 1.3,
        overlap: 0.55,
        shift: 0.3,
    };
    let de = InputMf {
        centers: [-1.5, -0.5, 0.0, 0.5, 2.0],
        width: 0.7,
        overlap: 1.0,
        shift: -0.9,
    };
    let mut kd = PAPER_RULES;
    kd[0][0] = Term::PL;
    let sys = FuzzySystem::new(
        &e,
        &de,
        &RuleSet {
            kp: PAPER_RULES,
            kd,
            alpha: PAPER_RULES,
        },
    )
    .unwrap();
    let m = sys.to_mamdani();
    let from_fis = fis::parse(&fis::to_string(&m)).expect("own .fis");
    let from_fll = fll::parse(&fll::to_string(&m)).expect("own .fll");
    assert!(same_bits(&m, &from_fis) && same_bits(&m, &from_fll));
    for k in 0..200 {
        let x = -2.2 + 0.022 * k as f64;
        let v = 2.1 - 0.021 * k as f64;
        let want = sys.eval(x, v);
        for got in [
            from_fis.eval(&[x, v]).unwrap(),
            from_fll.eval(&[x, v]).unwrap(),
        ] {
            for c in 0..3 {
                assert!((got[c] - want[c]).abs() <= 1e-12, "({x}, {v})");
            }
        }
    }
}

#[test]
fn reads_a_fis_in_matlab_style() {
    let text = "[System]\r\nName='tank'\r\nType='mamdani'\r\nVersion=2.0\r\nNumInputs=2\r\nNumOutputs=1\r\n\
                NumRules=3\r\nAndMethod='prod'\r\nOrMethod='probor'\r\nImpMethod='prod'\r\nAggMethod='max'\r\n\
                DefuzzMethod='centroid'\r\n\r\n[Input1]\r\nName='level'\r\nRange=[-1 1]\r\nNumMFs=2\r\n\
                MF1='low':'trapmf',[-2 -1 -0.5 0]\r\nMF2='high':'trimf',[-0.5 0.5 1.5]\r\n\r\n[Input2]\r\n\
                Name='rate'\r\nRange=[-0.1,0.1]\r\nNumMFs=1\r\nMF1='any':'trimf',[-1 0 1]\r\n\r\n[Output1]\r\n\
                Name='valve'\r\nRange=[-1 1]\r\nNumMFs=2\r\nMF1='close':'trimf',[-1 -0.5 0]\r\n\
                MF2='open':'trimf',[0 0.5 1]\r\n\r\n[Rules]\r\n1 0, 2 (1) : 1\r\n2  1,  1 (0.5) : 1\r\n\
                0 1, 0 (1) : 1\r\n";
    // The last rule affects no output but is legal in MATLAB; ours requires a consequent.
    let err = fis::parse(text).expect_err("rule without consequent");
    assert_eq!(err.line, 37, "{err}");
    let text = text.replace("0 1, 0 (1) : 1", "0 1, 1 (1) : 1");
    let m = fis::parse(&text).expect("valid");
    assert_eq!(
        (m.and, m.implication),
        (AndMethod::Prod, ImplicationMethod::Prod)
    );
    assert_eq!(m.inputs[1].range, [-0.1, 0.1]);
    assert_eq!(
        m.rules[0],
        Rule {
            antecedents: vec![Some(0), None],
            consequents: vec![Some(1)],
            weight: 1.0
        }
    );
    assert_eq!(m.rules[1].weight, 0.5);
    assert!(same_bits(&m, &fis::parse(&fis::to_string(&m)).unwrap()));
}

#[test]
fn reads_a_fll_in_fuzzylite_style() {
    let text = "# written by hand\nEngine: tank\ndescription: a tank\nInputVariable: level\n  enabled: true\n  \
                range: -1.000 1.000\n  lock-range: false\n  term: low Trapezoid -2 -1 -0.5 0\n  term: high Triangle \
                -0.5 0.5 1.5\nOutputVariable: valve\n  enabled: true\n  range: -1 1\n  lock-range: false\n  \
                aggregation: Maximum\n  defuzzifier: Centroid 100\n  default: nan\n  lock-previous: false\n  \
                term: close Triangle -1 -0.5 0\n  term: open Triangle 0 0.5 1\nRuleBlock: \n  enabled: true\n  \
                conjunction: AlgebraicProduct\n  disjunction: Maximum\n  implication: Minimum\n  activation: General\n  \
                rule: if level is low then valve is open   # comment\n  rule: if level is high then valve is close \
                with 0.25\n";
    let m = fll::parse(text).expect("valid");
    assert_eq!(
        (m.and, m.implication),
        (AndMethod::Prod, ImplicationMethod::Min)
    );
    assert_eq!(
        m.rules[1],
        Rule {
            antecedents: vec![Some(1)],
            consequents: vec![Some(0)],
            weight: 0.25
        }
    );
    assert!(same_bits(&m, &fll::parse(&fll::to_string(&m)).unwrap()));
    assert!(same_bits(&m, &fis::parse(&fis::to_string(&m)).unwrap()));
}

/// Arbitrary finite f64 (any exponent) in non-decreasing order.
fn sorted_params(n: usize) -> impl Strategy<Value = Vec<f64>> {
    let value = prop_oneof![
        any::<f64>().prop_filter("finite", |v| v.is_finite()),
        -3.0f64..3.0,
        Just(0.0),
        Just(-0.0),
        (-40i32..40).prop_map(|k| f64::from(k) / 10.0),
    ];
    prop::collection::vec(value, n).prop_map(|mut v| {
        v.sort_by(f64::total_cmp);
        v
    })
}

fn arb_name() -> impl Strategy<Value = String> {
    "[A-Za-z_][A-Za-z0-9_]{0,8}".prop_filter("not reserved", |s| {
        !["if", "is", "and", "or", "then", "with", "not"].contains(&s.as_str())
    })
}

fn arb_variable() -> impl Strategy<Value = FuzzyVariable> {
    let shape = prop_oneof![
        sorted_params(3).prop_map(|p| MfShape::Triangle([p[0], p[1], p[2]])),
        sorted_params(4).prop_map(|p| MfShape::Trapezoid([p[0], p[1], p[2], p[3]])),
    ];
    (
        arb_name(),
        sorted_params(2),
        prop::collection::vec(shape, 1..5),
    )
        .prop_filter_map("a proper range", |(name, r, shapes)| {
            (r[0] < r[1] && (r[1] - r[0]).is_finite()).then(|| FuzzyVariable {
                name,
                range: [r[0], r[1]],
                terms: shapes
                    .into_iter()
                    .enumerate()
                    .map(|(k, shape)| MfTerm {
                        name: format!("T{k}"),
                        shape,
                    })
                    .collect(),
            })
        })
}

fn arb_mamdani() -> impl Strategy<Value = Mamdani> {
    (
        arb_name(),
        prop::collection::vec(arb_variable(), 1..4),
        prop::collection::vec(arb_variable(), 1..3),
        prop::collection::vec(
            (
                prop::collection::vec(0usize..6, 4),
                prop::collection::vec(0usize..6, 3),
                0.0f64..=1.0,
            ),
            0..8,
        ),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_filter_map(
            "unique variable names",
            |(name, inputs, outputs, raw_rules, p_and, p_imp)| {
                let mut names: Vec<&str> = inputs
                    .iter()
                    .chain(&outputs)
                    .map(|v| v.name.as_str())
                    .collect();
                names.sort_unstable();
                names.dedup();
                if names.len() != inputs.len() + outputs.len() {
                    return None;
                }
                let pick = |k: usize, v: &FuzzyVariable| {
                    if k == 0 {
                        None
                    } else {
                        Some((k - 1) % v.terms.len())
                    }
                };
                let rules = raw_rules
                    .into_iter()
                    .map(|(a, c, weight)| {
                        let mut antecedents: Vec<Option<usize>> =
                            inputs.iter().zip(&a).map(|(v, &k)| pick(k, v)).collect();
                        if antecedents.iter().all(Option::is_none) {
                            antecedents[0] = Some(0);
                        }
                        let mut consequents: Vec<Option<usize>> =
                            outputs.iter().zip(&c).map(|(v, &k)| pick(k, v)).collect();
                        if consequents.iter().all(Option::is_none) {
                            consequents[0] = Some(0);
                        }
                        Rule {
                            antecedents,
                            consequents,
                            weight,
                        }
                    })
                    .collect();
                Some(Mamdani {
                    name,
                    and: if p_and {
                        AndMethod::Prod
                    } else {
                        AndMethod::Min
                    },
                    implication: if p_imp {
                        ImplicationMethod::Prod
                    } else {
                        ImplicationMethod::Min
                    },
                    inputs,
                    outputs,
                    rules,
                })
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, rng_seed: RngSeed::Fixed(11), ..ProptestConfig::default() })]

    #[test]
    fn fis_and_fll_round_trips_are_lossless(m in arb_mamdani()) {
        prop_assert_eq!(m.validate(), Ok(()));
        let fis_text = fis::to_string(&m);
        let back = fis::parse(&fis_text);
        prop_assert!(back.is_ok(), "{:?}\n{}", back, fis_text);
        prop_assert!(same_bits(&m, &back.unwrap()));
        let fll_text = fll::to_string(&m);
        let back = fll::parse(&fll_text);
        prop_assert!(back.is_ok(), "{:?}\n{}", back, fll_text);
        prop_assert!(same_bits(&m, &back.unwrap()));
    }
}
