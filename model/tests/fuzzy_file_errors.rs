//! Malformed `.fis` and `.fll` files (design §3.1): errors that name the line, and mutated or
//! random text that gives errors, never panics.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quadform_model::fuzzy::generic::Mamdani;
use quadform_model::fuzzy::{fis, fll, ParseError};

mod common {
    pub mod mamdani;
}
use common::mamdani::{paper, same_bits};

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
