//! FuzzyLite Language `.fll` text, for the subset [`Mamdani`] covers.
//!
//! Supported: `InputVariable`/`OutputVariable` with `enabled: true`, `range`, `lock-range`
//! (either value; inputs are always clamped to their range), `term: <name> Triangle a b c` and
//! `Trapezoid a b c d`; outputs with `aggregation: Maximum`, `defuzzifier: Centroid [resolution]`
//! (the resolution is ignored: the centroid is exact), `default: nan` or the range midpoint (an
//! empty aggregate always gives the midpoint), `lock-previous: false`; one `RuleBlock` with
//! `conjunction` `Minimum` | `AlgebraicProduct` (default Minimum), `implication` likewise,
//! `disjunction` (ignored: OR rules are not supported), `activation: General`, and rules
//! `if a is A and b is B then x is X and y is Y [with w]`. `#` starts a comment. Numbers are
//! written in shortest round-trip form, so export → import is lossless.

use std::fmt::Write as _;

use super::generic::{
    check_range_pair, check_term, name_problem, AndMethod, FuzzyVariable, ImplicationMethod,
    Mamdani, MfShape, MfTerm, Rule,
};
use super::text::{fmt_num, parse_num, ParseError};

/// The system as `.fll` text. Expects a validated system.
pub fn to_string(m: &Mamdani) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Engine: {}", m.name);
    let term_line = |s: &mut String, t: &MfTerm| {
        let kind = match t.shape {
            MfShape::Triangle(_) => "Triangle",
            MfShape::Trapezoid(_) => "Trapezoid",
        };
        let params: Vec<String> = t.shape.params().iter().map(|&p| fmt_num(p)).collect();
        let _ = writeln!(s, "  term: {} {kind} {}", t.name, params.join(" "));
    };
    for v in &m.inputs {
        let _ = write!(
            s,
            "InputVariable: {}\n  enabled: true\n  range: {} {}\n  lock-range: true\n",
            v.name,
            fmt_num(v.range[0]),
            fmt_num(v.range[1])
        );
        v.terms.iter().for_each(|t| term_line(&mut s, t));
    }
    for v in &m.outputs {
        let _ = write!(
            s,
            "OutputVariable: {}\n  enabled: true\n  range: {} {}\n  lock-range: false\n  aggregation: Maximum\n  \
             defuzzifier: Centroid\n  default: {}\n  lock-previous: false\n",
            v.name,
            fmt_num(v.range[0]),
            fmt_num(v.range[1]),
            fmt_num(0.5 * (v.range[0] + v.range[1]))
        );
        v.terms.iter().for_each(|t| term_line(&mut s, t));
    }
    let norm = |prod: bool| if prod { "AlgebraicProduct" } else { "Minimum" };
    let _ = write!(
        s,
        "RuleBlock: rules\n  enabled: true\n  conjunction: {}\n  disjunction: Maximum\n  implication: {}\n  \
         activation: General\n",
        norm(m.and == AndMethod::Prod),
        norm(m.implication == ImplicationMethod::Prod)
    );
    for r in &m.rules {
        let clause = |vars: &[FuzzyVariable], items: &[Option<usize>]| -> String {
            let parts: Vec<String> = vars
                .iter()
                .zip(items)
                .filter_map(|(v, k)| {
                    k.and_then(|k| v.terms.get(k))
                        .map(|t| format!("{} is {}", v.name, t.name))
                })
                .collect();
            parts.join(" and ")
        };
        let _ = write!(
            s,
            "  rule: if {} then {}",
            clause(&m.inputs, &r.antecedents),
            clause(&m.outputs, &r.consequents)
        );
        if r.weight != 1.0 {
            let _ = write!(s, " with {}", fmt_num(r.weight));
        }
        s.push('\n');
    }
    s
}

struct VarDraft {
    line: usize,
    output: bool,
    var: FuzzyVariable,
    range_seen: bool,
    default: Option<(f64, usize)>,
    seen: Vec<String>,
}

enum Section {
    Start,
    Engine,
    Variable,
    Rules,
}

/// Parses `.fll` text. Every malformed or unsupported construct gives a [`ParseError`] with its
/// line; the result is validated.
pub fn parse(text: &str) -> Result<Mamdani, ParseError> {
    let mut section = Section::Start;
    let mut name = String::new();
    let mut inputs: Vec<FuzzyVariable> = Vec::new();
    let mut outputs: Vec<FuzzyVariable> = Vec::new();
    let mut draft: Option<VarDraft> = None;
    let mut rules: Vec<Rule> = Vec::new();
    let mut and: Option<AndMethod> = None;
    let mut implication: Option<ImplicationMethod> = None;
    let mut rule_lines: Vec<(usize, String)> = Vec::new();
    let mut block_seen: Vec<String> = Vec::new();
    let mut last_line = 0;

    for (n, raw) in text.lines().enumerate() {
        let line_no = n + 1;
        last_line = line_no;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let Some((key, value)) = line.split_once(':') else {
            return Err(ParseError::at(line_no, "key: value", line));
        };
        let (key, value) = (key.trim(), value.trim());
        match key {
            "Engine" => {
                if !matches!(section, Section::Start) {
                    return Err(ParseError::at(
                        line_no,
                        "Engine: only as the first line",
                        line,
                    ));
                }
                if let Some(p) = name_problem(value) {
                    return Err(ParseError::at(
                        line_no,
                        format!("an engine name: {p}"),
                        value,
                    ));
                }
                name = value.to_string();
                section = Section::Engine;
            }
            "InputVariable" | "OutputVariable" => {
                match section {
                    Section::Start => {
                        return Err(ParseError::at(line_no, "Engine: <name> first", line))
                    }
                    Section::Rules => {
                        return Err(ParseError::at(
                            line_no,
                            "variables before the RuleBlock",
                            line,
                        ))
                    }
                    _ => {}
                }
                if let Some(d) = draft.take() {
                    finish_var(d, &mut inputs, &mut outputs)?;
                }
                if let Some(p) = name_problem(value) {
                    return Err(ParseError::at(
                        line_no,
                        format!("a variable name: {p}"),
                        value,
                    ));
                }
                if inputs.iter().chain(&outputs).any(|v| v.name == value) {
                    return Err(ParseError::at(
                        line_no,
                        "a variable name not used before",
                        value,
                    ));
                }
                draft = Some(VarDraft {
                    line: line_no,
                    output: key == "OutputVariable",
                    var: FuzzyVariable {
                        name: value.to_string(),
                        range: [0.0, 0.0],
                        terms: Vec::new(),
                    },
                    range_seen: false,
                    default: None,
                    seen: Vec::new(),
                });
                section = Section::Variable;
            }
            "RuleBlock" => {
                match section {
                    Section::Start => {
                        return Err(ParseError::at(line_no, "Engine: <name> first", line))
                    }
                    Section::Rules => {
                        return Err(ParseError::at(line_no, "a single RuleBlock", line))
                    }
                    _ => {}
                }
                if let Some(d) = draft.take() {
                    finish_var(d, &mut inputs, &mut outputs)?;
                }
                if !value.is_empty() {
                    if let Some(p) = name_problem(value) {
                        return Err(ParseError::at(
                            line_no,
                            format!("a rule block name: {p}"),
                            value,
                        ));
                    }
                }
                section = Section::Rules;
            }
            _ => match section {
                Section::Start => return Err(ParseError::at(line_no, "Engine: <name>", line)),
                Section::Engine => {
                    if key != "description" {
                        return Err(ParseError::at(line_no, "description: or a variable", key));
                    }
                }
                Section::Variable => {
                    if let Some(d) = draft.as_mut() {
                        var_property(d, key, value, line_no)?;
                    }
                }
                Section::Rules => {
                    if key == "rule" {
                        rule_lines.push((line_no, value.to_string()));
                        continue;
                    }
                    if key != "description" {
                        if block_seen.iter().any(|k| k == key) {
                            return Err(ParseError::at(line_no, format!("{key} only once"), line));
                        }
                        block_seen.push(key.to_string());
                    }
                    let norm = |what: &str| -> Result<bool, ParseError> {
                        match value {
                            "Minimum" => Ok(false),
                            "AlgebraicProduct" => Ok(true),
                            _ => Err(ParseError::at(
                                line_no,
                                format!("{what} Minimum or AlgebraicProduct"),
                                value,
                            )),
                        }
                    };
                    match key {
                        "description" => {}
                        "enabled" => expect(value, "true", line_no, "enabled: true")?,
                        "conjunction" => {
                            and = Some(if norm("conjunction")? { AndMethod::Prod } else { AndMethod::Min })
                        }
                        "implication" => {
                            implication = Some(if norm("implication")? {
                                ImplicationMethod::Prod
                            } else {
                                ImplicationMethod::Min
                            })
                        }
                        "disjunction" => {
                            if !["Maximum", "AlgebraicSum", "none", ""].contains(&value) {
                                return Err(ParseError::at(
                                    line_no,
                                    "disjunction Maximum, AlgebraicSum or none (unused)",
                                    value,
                                ));
                            }
                        }
                        "activation" => expect(value, "General", line_no, "activation: General")?,
                        _ => {
                            return Err(ParseError::at(
                                line_no,
                                "a RuleBlock property (enabled, conjunction, disjunction, implication, \
                                 activation, rule)",
                                key,
                            ))
                        }
                    }
                }
            },
        }
    }
    let eof = last_line + 1;
    if matches!(section, Section::Start) {
        return Err(ParseError::new(eof, "Engine: <name>", "end of file"));
    }
    if let Some(d) = draft.take() {
        finish_var(d, &mut inputs, &mut outputs)?;
    }
    for (line_no, text) in &rule_lines {
        rules.push(rule(text, *line_no, &inputs, &outputs)?);
    }
    let m = Mamdani {
        name,
        and: and.unwrap_or(AndMethod::Min),
        implication: implication.unwrap_or(ImplicationMethod::Min),
        inputs,
        outputs,
        rules,
    };
    m.validate()
        .map_err(|e| ParseError::new(eof, "a valid system", e.to_string()))?;
    Ok(m)
}

fn expect(value: &str, want: &str, line_no: usize, what: &str) -> Result<(), ParseError> {
    if value == want {
        Ok(())
    } else {
        Err(ParseError::at(line_no, what, value))
    }
}

fn var_property(
    d: &mut VarDraft,
    key: &str,
    value: &str,
    line_no: usize,
) -> Result<(), ParseError> {
    if key != "term" {
        if d.seen.iter().any(|k| k == key) {
            return Err(ParseError::at(
                line_no,
                format!("{key} only once per variable"),
                key,
            ));
        }
        d.seen.push(key.to_string());
    }
    match (key, d.output) {
        ("description", _) => {}
        ("enabled", _) => expect(value, "true", line_no, "enabled: true")?,
        ("lock-range", _) => {
            if value != "true" && value != "false" {
                return Err(ParseError::at(line_no, "lock-range: true or false", value));
            }
        }
        ("range", _) => {
            let parts: Vec<&str> = value.split_whitespace().collect();
            let [lo, hi] = parts[..] else {
                return Err(ParseError::at(line_no, "range: <lo> <hi>", value));
            };
            let range = [
                parse_num(lo, line_no, "range lo")?,
                parse_num(hi, line_no, "range hi")?,
            ];
            check_range_pair(range).map_err(|p| ParseError::at(line_no, p, value))?;
            d.var.range = range;
            d.range_seen = true;
        }
        ("term", _) => {
            let parts: Vec<&str> = value.split_whitespace().collect();
            let expected = "term: <name> Triangle a b c, or term: <name> Trapezoid a b c d";
            let (Some(name), Some(kind)) = (parts.first(), parts.get(1)) else {
                return Err(ParseError::at(line_no, expected, value));
            };
            let nums = parts[2..]
                .iter()
                .map(|p| parse_num(p, line_no, "a term parameter"))
                .collect::<Result<Vec<f64>, ParseError>>()?;
            let shape = match (*kind, &nums[..]) {
                ("Triangle", &[a, b, c]) => MfShape::Triangle([a, b, c]),
                ("Trapezoid", &[a, b, c, d]) => MfShape::Trapezoid([a, b, c, d]),
                ("Triangle", _) => {
                    return Err(ParseError::at(line_no, "3 Triangle parameters", value))
                }
                ("Trapezoid", _) => {
                    return Err(ParseError::at(line_no, "4 Trapezoid parameters", value))
                }
                _ => {
                    return Err(ParseError::at(
                        line_no,
                        "term type Triangle or Trapezoid",
                        kind,
                    ))
                }
            };
            let term = MfTerm {
                name: name.to_string(),
                shape,
            };
            check_term(&term).map_err(|p| ParseError::at(line_no, p, value))?;
            if d.var.terms.iter().any(|t| t.name == term.name) {
                return Err(ParseError::at(
                    line_no,
                    "a term name not used before in this variable",
                    name,
                ));
            }
            d.var.terms.push(term);
        }
        ("aggregation", true) => expect(value, "Maximum", line_no, "aggregation: Maximum")?,
        ("defuzzifier", true) => {
            let parts: Vec<&str> = value.split_whitespace().collect();
            let ok = match parts[..] {
                ["Centroid"] => true,
                ["Centroid", res] => res.parse::<u64>().is_ok(),
                _ => false,
            };
            if !ok {
                return Err(ParseError::at(
                    line_no,
                    "defuzzifier: Centroid [resolution]",
                    value,
                ));
            }
        }
        ("default", true) => {
            let v = if value.eq_ignore_ascii_case("nan") {
                f64::NAN
            } else {
                parse_num(value, line_no, "default: nan or the range midpoint")?
            };
            d.default = Some((v, line_no));
        }
        ("lock-previous", true) => expect(value, "false", line_no, "lock-previous: false")?,
        _ => {
            let props = if d.output {
                "an OutputVariable property (enabled, range, lock-range, aggregation, defuzzifier, default, \
                 lock-previous, term)"
            } else {
                "an InputVariable property (enabled, range, lock-range, term)"
            };
            return Err(ParseError::at(line_no, props, key));
        }
    }
    Ok(())
}

fn finish_var(
    d: VarDraft,
    inputs: &mut Vec<FuzzyVariable>,
    outputs: &mut Vec<FuzzyVariable>,
) -> Result<(), ParseError> {
    if !d.range_seen {
        return Err(ParseError::new(
            d.line,
            format!("a range: line for `{}`", d.var.name),
            "none",
        ));
    }
    if d.var.terms.is_empty() {
        return Err(ParseError::new(
            d.line,
            format!("at least one term: line for `{}`", d.var.name),
            "none",
        ));
    }
    if let Some((v, line)) = d.default {
        let mid = 0.5 * (d.var.range[0] + d.var.range[1]);
        if !(v.is_nan() || v == mid) {
            return Err(ParseError::new(
                line,
                format!(
                    "default: nan or {} (an empty aggregate gives the range midpoint)",
                    fmt_num(mid)
                ),
                fmt_num(v),
            ));
        }
    }
    if d.output {
        outputs.push(d.var);
    } else {
        inputs.push(d.var);
    }
    Ok(())
}

/// `if a is A and b is B then x is X and y is Y [with w]`.
fn rule(
    text: &str,
    line_no: usize,
    inputs: &[FuzzyVariable],
    outputs: &[FuzzyVariable],
) -> Result<Rule, ParseError> {
    let tokens: Vec<&str> = text.split_whitespace().collect();
    if tokens.first() != Some(&"if") {
        return Err(ParseError::at(line_no, "a rule starting with `if`", text));
    }
    let mut pos = 1;
    let mut antecedents = vec![None; inputs.len()];
    let (end, after) = clause(
        &tokens,
        &mut pos,
        inputs,
        &mut antecedents,
        "input",
        line_no,
        text,
    )?;
    if end != Some("then") {
        return Err(ParseError::at(line_no, "`and` or `then`", after));
    }
    let mut consequents = vec![None; outputs.len()];
    let (end, after) = clause(
        &tokens,
        &mut pos,
        outputs,
        &mut consequents,
        "output",
        line_no,
        text,
    )?;
    let weight = match end {
        None => 1.0,
        Some("with") => {
            let w = tokens.get(pos).copied().unwrap_or("end of rule");
            let weight = parse_num(w, line_no, "a rule weight")?;
            if !(0.0..=1.0).contains(&weight) {
                return Err(ParseError::at(line_no, "a rule weight in [0, 1]", w));
            }
            if let Some(extra) = tokens.get(pos + 1) {
                return Err(ParseError::at(
                    line_no,
                    "end of rule after the weight",
                    extra,
                ));
            }
            weight
        }
        Some(_) => {
            return Err(ParseError::at(
                line_no,
                "`and`, `with` or end of rule",
                after,
            ))
        }
    };
    Ok(Rule {
        antecedents,
        consequents,
        weight,
    })
}

/// Reads `v is T (and v is T)*` from `tokens[*pos..]` into `slots`; returns the token that ended
/// it (`None` at the end of the rule) and that token's text for messages.
fn clause<'a>(
    tokens: &[&'a str],
    pos: &mut usize,
    vars: &[FuzzyVariable],
    slots: &mut [Option<usize>],
    side: &str,
    line_no: usize,
    text: &str,
) -> Result<(Option<&'a str>, &'a str), ParseError> {
    let mut next = || {
        let t = tokens.get(*pos).copied();
        *pos += 1;
        t
    };
    loop {
        let var_name = next().unwrap_or("end of rule");
        let Some(vi) = vars.iter().position(|v| v.name == var_name) else {
            let names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
            return Err(ParseError::at(
                line_no,
                format!("an {side} variable ({})", names.join(", ")),
                var_name,
            ));
        };
        if slots[vi].is_some() {
            return Err(ParseError::at(
                line_no,
                format!("`{var_name}` at most once per side"),
                text,
            ));
        }
        let is = next().unwrap_or("end of rule");
        if is != "is" {
            return Err(ParseError::at(
                line_no,
                "`is` (hedges and `not` are not supported)",
                is,
            ));
        }
        let term_name = next().unwrap_or("end of rule");
        let var = &vars[vi];
        let Some(ti) = var.terms.iter().position(|t| t.name == term_name) else {
            let names: Vec<&str> = var.terms.iter().map(|t| t.name.as_str()).collect();
            return Err(ParseError::at(
                line_no,
                format!(
                    "a term of `{}` ({}; hedges are not supported)",
                    var.name,
                    names.join(", ")
                ),
                term_name,
            ));
        };
        slots[vi] = Some(ti);
        match next() {
            Some("and") => continue,
            Some("or") => {
                return Err(ParseError::at(
                    line_no,
                    "`and` (OR rules are not supported)",
                    "or",
                ))
            }
            None => return Ok((None, "end of rule")),
            Some(t) => return Ok((Some(t), t)),
        }
    }
}
