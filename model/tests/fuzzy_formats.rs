//! MATLAB `.fis` and FuzzyLite `.fll`: export of the paper system checked line by line against
//! Table 1, lossless round trips, files written by hand in each tool's style, malformed input
//! (line numbers) and random/mutated text (errors, never panics).

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quadform_model::fuzzy::generic::{
    AndMethod, FuzzyVariable, ImplicationMethod, Mamdani, MfShape, MfTerm, Rule,
};
use quadform_model::fuzzy::{
    fis, fll, FuzzySystem, InputMf, ParseError, RuleSet, Term, PAPER_RULES,
};

fn paper() -> Mamdani {
    FuzzySystem::paper().to_mamdani()
}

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

/// Bitwise equality of two systems (PartialEq would accept 0.0 == −0.0).
fn same_bits(a: &Mamdani, b: &Mamdani) -> bool {
    let bits = |m: &Mamdani| -> Vec<u64> {
        let mut v = Vec::new();
        for var in m.inputs.iter().chain(&m.outputs) {
            v.extend(var.range.iter().map(|x| x.to_bits()));
            for t in &var.terms {
                v.extend(t.shape.params().iter().map(|x| x.to_bits()));
            }
        }
        v.extend(m.rules.iter().map(|r| r.weight.to_bits()));
        v
    };
    a == b && bits(a) == bits(b)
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

/// Replaces the first occurrence of `from` in `text` (which must be there).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` not in the text");
    text.replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle present")
        + 1
}

#[test]
fn malformed_fis_errors_name_the_line() {
    let good = fis::to_string(&paper());
    let n_lines = good.lines().count();
    let mf2 = line_of(&good, "MF2='NS'");
    let out1 = line_of(&good, "[Output1]");
    let cases: Vec<(String, usize, &str)> = vec![
        (
            edit(&good, "Type='mamdani'", "Type='sugeno'"),
            line_of(&good, "Type="),
            "'mamdani'",
        ),
        (
            edit(&good, "AggMethod='max'", "AggMethod='sum'"),
            line_of(&good, "AggMethod"),
            "'max'",
        ),
        (
            edit(&good, "DefuzzMethod='centroid'", "DefuzzMethod='bisector'"),
            line_of(&good, "Defuzz"),
            "'centroid'",
        ),
        (
            edit(&good, "NumRules=25", "NumRules=24"),
            line_of(&good, "NumRules"),
            "NumRules=25",
        ),
        (
            edit(&good, "NumRules=25", "NumRules=x"),
            line_of(&good, "NumRules"),
            "whole number",
        ),
        (
            edit(&good, "Range=[-2 2]", "Range=[2 -2]"),
            line_of(&good, "Range="),
            "lo < hi",
        ),
        (
            edit(&good, "Range=[-2 2]", "Range=[-2 2 3]"),
            line_of(&good, "Range="),
            "[lo hi]",
        ),
        (
            edit(
                &good,
                "MF2='NS':'trimf',[-2 -1 0]",
                "MF2='NS':'trimf',[-2 0 -1]",
            ),
            mf2,
            "non-decreasing",
        ),
        (
            edit(
                &good,
                "MF2='NS':'trimf',[-2 -1 0]",
                "MF2='NS':'gaussmf',[1 0]",
            ),
            mf2,
            "'trimf' or 'trapmf'",
        ),
        (
            edit(
                &good,
                "MF2='NS':'trimf',[-2 -1 0]",
                "MF2='NS':'trimf',[-2 -1]",
            ),
            mf2,
            "3 trimf",
        ),
        (
            edit(
                &good,
                "MF2='NS':'trimf',[-2 -1 0]",
                "MF3='NS':'trimf',[-2 -1 0]",
            ),
            mf2,
            "MF2",
        ),
        (
            edit(
                &good,
                "MF2='NS':'trimf',[-2 -1 0]",
                "MF2='NS':'trimf',[-2 -1 inf]",
            ),
            mf2,
            "finite",
        ),
        (edit(&good, "MF2='NS'", "MF2='NL'"), mf2, "not used before"),
        (
            edit(&good, "NumMFs=5", "NumMFs=6"),
            line_of(&good, "NumMFs"),
            "NumMFs=5",
        ),
        (
            edit(&good, "Name='e'", "Name='e x'"),
            line_of(&good, "Name='e'"),
            "letters, digits",
        ),
        (
            edit(&good, "[Input2]", "[Output1]"),
            line_of(&good, "[Input2]"),
            "[Input2]",
        ),
        (edit(&good, "[System]", "[Sys]"), 1, "[System]"),
        (
            edit(&good, "Name='fuzzy_pid'", "Colour='red'"),
            2,
            "[System] key",
        ),
        (
            edit(&good, "1 1, 1 1 1 (1) : 1", "1 1, 1 1 1 (1) : 2"),
            line_of(&good, "1 1, 1 1 1"),
            "OR rules",
        ),
        (
            edit(&good, "1 1, 1 1 1 (1) : 1", "1 -1, 1 1 1 (1) : 1"),
            line_of(&good, "1 1, 1 1 1"),
            "negated",
        ),
        (
            edit(&good, "1 1, 1 1 1 (1) : 1", "1 6, 1 1 1 (1) : 1"),
            line_of(&good, "1 1, 1 1 1"),
            "term index",
        ),
        (
            edit(&good, "1 1, 1 1 1 (1) : 1", "1 1, 1 1 (1) : 1"),
            line_of(&good, "1 1, 1 1 1"),
            "3 output",
        ),
        (
            edit(&good, "1 1, 1 1 1 (1) : 1", "1 1, 1 1 1 (2) : 1"),
            line_of(&good, "1 1, 1 1 1"),
            "weight",
        ),
        (
            edit(&good, "1 1, 1 1 1 (1) : 1", "1 1 1 1 1 (1) : 1"),
            line_of(&good, "1 1, 1 1 1"),
            "a rule",
        ),
        (
            good.lines().take(out1 - 2).collect::<Vec<_>>().join("\n"),
            out1 - 1,
            "[Output1]",
        ),
        (
            good.lines().take(out1 + 3).collect::<Vec<_>>().join("\n"),
            out1 + 3,
            "NumMFs=0",
        ),
        (
            good.clone() + "[Extra]\n",
            n_lines + 1,
            "no further section",
        ),
        (String::new(), 1, "[System]"),
    ];
    for (text, line, expected) in cases {
        let err: ParseError = fis::parse(&text).expect_err(expected);
        assert_eq!(err.line, line, "{err}");
        assert!(
            err.expected.contains(expected),
            "`{expected}` not in `{err}`"
        );
    }
}

#[test]
fn malformed_fll_errors_name_the_line() {
    let good = fll::to_string(&paper());
    let first_rule = "rule: if e is NL and de is NL then kp is NL and kd is NL and alpha is NL";
    let rl = line_of(&good, first_rule);
    let cases: Vec<(String, usize, &str)> = vec![
        (
            edit(&good, "Engine: fuzzy_pid", "Engine fuzzy_pid"),
            1,
            "key: value",
        ),
        (
            edit(&good, "Engine: fuzzy_pid", "InputVariable: q"),
            1,
            "Engine",
        ),
        (
            edit(&good, "  range: -2 2", "  range: -2"),
            4,
            "range: <lo> <hi>",
        ),
        (edit(&good, "  range: -2 2", "  range: 2 -2"), 4, "lo < hi"),
        (
            edit(&good, "term: NS Triangle -2 -1 0", "term: NS Bell -2 -1 0"),
            7,
            "Triangle or Trapezoid",
        ),
        (
            edit(
                &good,
                "term: NS Triangle -2 -1 0",
                "term: NS Triangle -2 -1",
            ),
            7,
            "3 Triangle",
        ),
        (
            edit(
                &good,
                "term: NS Triangle -2 -1 0",
                "term: NS Triangle 0 -1 -2",
            ),
            7,
            "non-decreasing",
        ),
        (
            edit(
                &good,
                "term: NS Triangle -2 -1 0",
                "term: NS Triangle -2 -1 nan",
            ),
            7,
            "finite",
        ),
        (
            edit(&good, "  enabled: true", "  enabled: false"),
            3,
            "enabled: true",
        ),
        (
            edit(&good, "aggregation: Maximum", "aggregation: Sum"),
            line_of(&good, "aggregation"),
            "Maximum",
        ),
        (
            edit(&good, "defuzzifier: Centroid", "defuzzifier: Bisector"),
            line_of(&good, "defuzzifier"),
            "Centroid",
        ),
        (
            edit(&good, "default: 0", "default: 1"),
            line_of(&good, "default:"),
            "midpoint",
        ),
        (
            edit(&good, "lock-previous: false", "lock-previous: true"),
            line_of(&good, "lock-previous"),
            "false",
        ),
        (
            edit(&good, "conjunction: Minimum", "conjunction: Einstein"),
            line_of(&good, "conjunction"),
            "Minimum",
        ),
        (
            edit(&good, "activation: General", "activation: Highest 2"),
            line_of(&good, "activation"),
            "General",
        ),
        (
            edit(
                &good,
                "  enabled: true\n  conjunction",
                "  colour: red\n  conjunction",
            ),
            rl - 5,
            "RuleBlock property",
        ),
        (
            edit(&good, "InputVariable: de", "InputVariable: e"),
            line_of(&good, "InputVariable: de"),
            "not used",
        ),
        (
            edit(
                &good,
                first_rule,
                "rule: if e is NL or de is NL then kp is NL",
            ),
            rl,
            "OR rules",
        ),
        (
            edit(&good, first_rule, "rule: if e is very NL then kp is NL"),
            rl,
            "hedges",
        ),
        (
            edit(&good, first_rule, "rule: if x is NL then kp is NL"),
            rl,
            "input variable",
        ),
        (
            edit(&good, first_rule, "rule: if e is XL then kp is NL"),
            rl,
            "term of `e`",
        ),
        (
            edit(
                &good,
                first_rule,
                "rule: if e is NL and e is NS then kp is NL",
            ),
            rl,
            "at most once",
        ),
        (
            edit(&good, first_rule, "rule: e is NL then kp is NL"),
            rl,
            "`if`",
        ),
        (
            edit(&good, first_rule, "rule: if e is NL then kp is NL with 2"),
            rl,
            "[0, 1]",
        ),
        (
            edit(
                &good,
                first_rule,
                "rule: if e is NL then kp is NL with 0.5 extra",
            ),
            rl,
            "end of rule",
        ),
        (
            edit(&good, first_rule, "rule: if e is NL then kp is NL and"),
            rl,
            "output variable",
        ),
        (edit(&good, first_rule, "rule: if e is NL"), rl, "`then`"),
        (
            good.clone() + "RuleBlock: again\n",
            good.lines().count() + 1,
            "single RuleBlock",
        ),
        (String::from("# nothing\n"), 2, "Engine"),
    ];
    for (text, line, expected) in cases {
        let err: ParseError = fll::parse(&text).expect_err(expected);
        assert_eq!(err.line, line, "{err}");
        assert!(
            err.expected.contains(expected),
            "`{expected}` not in `{err}`"
        );
    }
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

/// A structural edit of valid text.
#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    ReplaceChar(usize, char),
    InsertText(usize, String),
    Truncate(usize),
}

fn arb_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        (
            any::<usize>(),
            prop::sample::select(" =:,'[]()#0123456789.-eE\nxéé∞".chars().collect::<Vec<_>>())
        )
            .prop_map(|(p, c)| Mutation::ReplaceChar(p, c)),
        (any::<usize>(), "[ -~\n]{0,12}").prop_map(|(p, s)| Mutation::InsertText(p, s)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn mutate(text: &str, muts: &[Mutation]) -> String {
    let mut s = text.to_string();
    for m in muts {
        let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
        let n = lines.len().max(1);
        let chars: Vec<char> = s.chars().collect();
        let c = chars.len().max(1);
        match m {
            Mutation::DeleteLine(i) => {
                if !lines.is_empty() {
                    lines.remove(i % n);
                }
                s = lines.join("\n");
            }
            Mutation::DuplicateLine(i) => {
                if !lines.is_empty() {
                    let l = lines[i % n].clone();
                    lines.insert(i % n, l);
                }
                s = lines.join("\n");
            }
            Mutation::SwapLines(a, b) => {
                if !lines.is_empty() {
                    lines.swap(a % n, b % n);
                }
                s = lines.join("\n");
            }
            Mutation::ReplaceChar(p, ch) => {
                let mut chars = chars;
                if !chars.is_empty() {
                    chars[p % c] = *ch;
                }
                s = chars.into_iter().collect();
            }
            Mutation::InsertText(p, t) => {
                let mut chars = chars;
                let at = p % (chars.len() + 1);
                chars.splice(at..at, t.chars());
                s = chars.into_iter().collect();
            }
            Mutation::Truncate(p) => s = chars[..p % c].iter().collect(),
        }
    }
    s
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

    #[test]
    fn mutated_files_give_errors_not_panics(muts in prop::collection::vec(arb_mutation(), 1..4)) {
        let m = paper();
        for (text, parse, write) in [
            (fis::to_string(&m), fis::parse as fn(&str) -> Result<Mamdani, ParseError>, fis::to_string as fn(&Mamdani) -> String),
            (fll::to_string(&m), fll::parse, fll::to_string),
        ] {
            let bad = mutate(&text, &muts);
            match parse(&bad) {
                // Whatever is accepted is a valid system that round-trips.
                Ok(sys) => {
                    prop_assert_eq!(sys.validate(), Ok(()));
                    prop_assert!(same_bits(&sys, &parse(&write(&sys)).expect("re-parse")));
                }
                Err(e) => prop_assert!(e.line >= 1 && e.line <= bad.lines().count() + 1, "{e}"),
            }
        }
    }

    #[test]
    fn random_text_gives_errors_not_panics(text in "(\\PC|\n){0,400}", head in 0usize..3) {
        let prefix = ["", "[System]\n", "Engine: x\nInputVariable: a\n"][head];
        let text = format!("{prefix}{text}");
        if let Err(e) = fis::parse(&text) {
            prop_assert!(e.line >= 1);
        }
        if let Err(e) = fll::parse(&text) {
            prop_assert!(e.line >= 1);
        }
    }
}
