//! MATLAB Fuzzy Logic Toolbox `.fis` text files, for the subset [`Mamdani`] covers.
//!
//! Supported: `Type='mamdani'`; `AndMethod` `min` | `prod`; `ImpMethod` `min` | `prod`;
//! `AggMethod='max'`; `DefuzzMethod='centroid'`; `OrMethod` `max` | `probor` (accepted and
//! ignored: OR rules are not supported); terms `trimf` and `trapmf`; rules with AND connection
//! (`: 1`), antecedent index 0 = "does not take part", consequent index 0 = "no effect", no
//! negated (negative) indices. Missing method keys take MATLAB's defaults (min, max, min, max,
//! centroid). Numbers are written in shortest round-trip form, so export → import is lossless.

use std::fmt::Write as _;

use super::generic::{
    check_range_pair, check_rule, check_term, name_problem, AndMethod, FuzzyVariable,
    ImplicationMethod, Mamdani, MfShape, MfTerm, Rule,
};
use super::text::{fmt_num, parse_num, ParseError};

/// The system as `.fis` text (MATLAB format version 2.0). Expects a validated system.
pub fn to_string(m: &Mamdani) -> String {
    let mut s = String::new();
    let and = match m.and {
        AndMethod::Min => "min",
        AndMethod::Prod => "prod",
    };
    let imp = match m.implication {
        ImplicationMethod::Min => "min",
        ImplicationMethod::Prod => "prod",
    };
    let _ = write!(
        s,
        "[System]\nName='{}'\nType='mamdani'\nVersion=2.0\nNumInputs={}\nNumOutputs={}\nNumRules={}\n\
         AndMethod='{and}'\nOrMethod='max'\nImpMethod='{imp}'\nAggMethod='max'\nDefuzzMethod='centroid'\n",
        m.name,
        m.inputs.len(),
        m.outputs.len(),
        m.rules.len()
    );
    for (kind, vars) in [("Input", &m.inputs), ("Output", &m.outputs)] {
        for (i, v) in vars.iter().enumerate() {
            let _ = write!(
                s,
                "\n[{kind}{}]\nName='{}'\nRange=[{} {}]\nNumMFs={}\n",
                i + 1,
                v.name,
                fmt_num(v.range[0]),
                fmt_num(v.range[1]),
                v.terms.len()
            );
            for (k, t) in v.terms.iter().enumerate() {
                let kind = match t.shape {
                    MfShape::Triangle(_) => "trimf",
                    MfShape::Trapezoid(_) => "trapmf",
                };
                let params: Vec<String> = t.shape.params().iter().map(|&p| fmt_num(p)).collect();
                let _ = writeln!(
                    s,
                    "MF{}='{}':'{kind}',[{}]",
                    k + 1,
                    t.name,
                    params.join(" ")
                );
            }
        }
    }
    s.push_str("\n[Rules]\n");
    for r in &m.rules {
        let idx = |o: &Option<usize>| o.map_or(0, |k| k + 1).to_string();
        let ante: Vec<String> = r.antecedents.iter().map(idx).collect();
        let cons: Vec<String> = r.consequents.iter().map(idx).collect();
        let _ = writeln!(
            s,
            "{}, {} ({}) : 1",
            ante.join(" "),
            cons.join(" "),
            fmt_num(r.weight)
        );
    }
    s
}

#[derive(Default)]
struct VarDraft {
    header_line: usize,
    name: Option<String>,
    range: Option<[f64; 2]>,
    num_mfs: Option<(usize, usize)>,
    terms: Vec<MfTerm>,
    seen: Vec<String>,
}

#[derive(Default)]
struct System {
    name: Option<String>,
    has_type: bool,
    num_inputs: Option<usize>,
    num_outputs: Option<usize>,
    num_rules: Option<(usize, usize)>,
    and: Option<AndMethod>,
    implication: Option<ImplicationMethod>,
    seen: Vec<String>,
}

#[derive(PartialEq)]
enum Section {
    Start,
    System,
    Input,
    Output,
    Rules,
}

/// Parses `.fis` text. Every malformed or unsupported construct gives a [`ParseError`] with its
/// line; the result is validated.
pub fn parse(text: &str) -> Result<Mamdani, ParseError> {
    let mut section = Section::Start;
    let mut sys = System::default();
    let mut sys_line = 0;
    let mut inputs: Vec<FuzzyVariable> = Vec::new();
    let mut outputs: Vec<FuzzyVariable> = Vec::new();
    let mut draft: Option<VarDraft> = None;
    let mut rules: Vec<Rule> = Vec::new();
    let mut last_line = 0;

    for (n, raw) in text.lines().enumerate() {
        let line_no = n + 1;
        last_line = line_no;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('%') || line.starts_with('#') {
            continue;
        }
        if line.starts_with('[') {
            let Some(head) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) else {
                return Err(ParseError::at(
                    line_no,
                    "a section header such as [Input1]",
                    line,
                ));
            };
            let head = head.trim();
            // Close the open section.
            if section == Section::System {
                finish_system(&sys, sys_line)?;
            }
            if let Some(d) = draft.take() {
                let v = finish_var(d)?;
                if section == Section::Input {
                    inputs.push(v);
                } else {
                    outputs.push(v);
                }
            }
            let n_in = sys.num_inputs.unwrap_or(0);
            let n_out = sys.num_outputs.unwrap_or(0);
            let expected = if section == Section::Start {
                "[System]".to_string()
            } else if inputs.len() < n_in {
                format!("[Input{}]", inputs.len() + 1)
            } else if outputs.len() < n_out {
                format!("[Output{}]", outputs.len() + 1)
            } else if section != Section::Rules {
                "[Rules]".to_string()
            } else {
                "no further section".to_string()
            };
            if format!("[{head}]") != expected {
                return Err(ParseError::at(line_no, expected, line));
            }
            section = match head.as_bytes().first() {
                Some(b'S') => {
                    sys_line = line_no;
                    Section::System
                }
                Some(b'I') => Section::Input,
                Some(b'O') => Section::Output,
                _ => Section::Rules,
            };
            if matches!(section, Section::Input | Section::Output) {
                draft = Some(VarDraft {
                    header_line: line_no,
                    ..VarDraft::default()
                });
            }
            continue;
        }
        match section {
            Section::Start => return Err(ParseError::at(line_no, "[System]", line)),
            Section::System => system_line(&mut sys, line, line_no)?,
            Section::Input | Section::Output => {
                if let Some(d) = draft.as_mut() {
                    var_line(d, line, line_no)?;
                }
            }
            Section::Rules => {
                let n_in = sys.num_inputs.unwrap_or(0);
                let n_out = sys.num_outputs.unwrap_or(0);
                let rule = rule_line(line, line_no, n_in, n_out)?;
                check_rule(&rule, &inputs, &outputs)
                    .map_err(|p| ParseError::at(line_no, p, line))?;
                rules.push(rule);
            }
        }
    }

    let eof = last_line + 1;
    if section == Section::System {
        finish_system(&sys, sys_line)?;
    }
    if let Some(d) = draft.take() {
        let v = finish_var(d)?;
        if section == Section::Input {
            inputs.push(v);
        } else {
            outputs.push(v);
        }
    }
    let n_in = sys.num_inputs.unwrap_or(0);
    let n_out = sys.num_outputs.unwrap_or(0);
    if section == Section::Start {
        return Err(ParseError::new(eof, "[System]", "end of file"));
    }
    if inputs.len() < n_in {
        return Err(ParseError::new(
            eof,
            format!("[Input{}]", inputs.len() + 1),
            "end of file",
        ));
    }
    if outputs.len() < n_out {
        return Err(ParseError::new(
            eof,
            format!("[Output{}]", outputs.len() + 1),
            "end of file",
        ));
    }
    if section != Section::Rules {
        return Err(ParseError::new(eof, "[Rules]", "end of file"));
    }
    if let Some((count, line)) = sys.num_rules {
        if count != rules.len() {
            return Err(ParseError::new(
                line,
                format!("NumRules={} to match the rule lines", rules.len()),
                format!("NumRules={count}"),
            ));
        }
    }
    let m = Mamdani {
        name: sys.name.unwrap_or_default(),
        and: sys.and.unwrap_or(AndMethod::Min),
        implication: sys.implication.unwrap_or(ImplicationMethod::Min),
        inputs,
        outputs,
        rules,
    };
    m.validate()
        .map_err(|e| ParseError::new(eof, "a valid system", e.to_string()))?;
    Ok(m)
}

/// Splits `key=value`.
fn key_value(line: &str, line_no: usize) -> Result<(&str, &str), ParseError> {
    match line.split_once('=') {
        Some((k, v)) => Ok((k.trim(), v.trim())),
        None => Err(ParseError::at(line_no, "key=value", line)),
    }
}

/// A `'quoted'` string.
fn quoted(v: &str, line_no: usize, what: &str) -> Result<String, ParseError> {
    match v.strip_prefix('\'').and_then(|s| s.strip_suffix('\'')) {
        Some(inner) if !inner.contains('\'') => Ok(inner.to_string()),
        _ => Err(ParseError::at(
            line_no,
            format!("{what} in single quotes"),
            v,
        )),
    }
}

fn name_value(v: &str, line_no: usize) -> Result<String, ParseError> {
    let name = quoted(v, line_no, "a name")?;
    if let Some(p) = name_problem(&name) {
        return Err(ParseError::at(line_no, p, v));
    }
    Ok(name)
}

fn count(v: &str, line_no: usize, what: &str) -> Result<usize, ParseError> {
    v.parse::<usize>()
        .map_err(|_| ParseError::at(line_no, format!("{what} (a whole number)"), v))
}

/// `[a b c]` (spaces or commas between the numbers).
fn vector(v: &str, line_no: usize, what: &str) -> Result<Vec<f64>, ParseError> {
    let Some(inner) = v.strip_prefix('[').and_then(|s| s.strip_suffix(']')) else {
        return Err(ParseError::at(line_no, format!("{what} as [numbers]"), v));
    };
    inner
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| parse_num(s, line_no, what))
        .collect()
}

fn once(seen: &mut Vec<String>, key: &str, line_no: usize, line: &str) -> Result<(), ParseError> {
    if seen.iter().any(|s| s == key) {
        return Err(ParseError::at(
            line_no,
            format!("{key} only once in the section"),
            line,
        ));
    }
    seen.push(key.to_string());
    Ok(())
}

fn system_line(sys: &mut System, line: &str, line_no: usize) -> Result<(), ParseError> {
    let (key, v) = key_value(line, line_no)?;
    once(&mut sys.seen, key, line_no, line)?;
    let method = |v: &str, allowed: &[&str], what: &str| -> Result<usize, ParseError> {
        let s = quoted(v, line_no, what)?;
        allowed.iter().position(|a| *a == s).ok_or_else(|| {
            let list: Vec<String> = allowed.iter().map(|a| format!("'{a}'")).collect();
            ParseError::at(line_no, format!("{what} {}", list.join(" or ")), v)
        })
    };
    match key {
        "Name" => sys.name = Some(name_value(v, line_no)?),
        "Type" => {
            method(v, &["mamdani"], "Type")?;
            sys.has_type = true;
        }
        "Version" => {
            parse_num(v, line_no, "Version")?;
        }
        "NumInputs" => sys.num_inputs = Some(count(v, line_no, "NumInputs")?),
        "NumOutputs" => sys.num_outputs = Some(count(v, line_no, "NumOutputs")?),
        "NumRules" => sys.num_rules = Some((count(v, line_no, "NumRules")?, line_no)),
        "AndMethod" => {
            sys.and = Some([AndMethod::Min, AndMethod::Prod][method(v, &["min", "prod"], "AndMethod")?])
        }
        "OrMethod" => {
            method(v, &["max", "probor"], "OrMethod")?;
        }
        "ImpMethod" => {
            sys.implication = Some(
                [ImplicationMethod::Min, ImplicationMethod::Prod][method(v, &["min", "prod"], "ImpMethod")?],
            )
        }
        "AggMethod" => {
            method(v, &["max"], "AggMethod")?;
        }
        "DefuzzMethod" => {
            method(v, &["centroid"], "DefuzzMethod")?;
        }
        _ => {
            return Err(ParseError::at(
                line_no,
                "a [System] key (Name, Type, Version, NumInputs, NumOutputs, NumRules, AndMethod, OrMethod, \
                 ImpMethod, AggMethod, DefuzzMethod)",
                key,
            ))
        }
    }
    Ok(())
}

fn finish_system(sys: &System, line: usize) -> Result<(), ParseError> {
    let missing = if sys.name.is_none() {
        Some("Name")
    } else if !sys.has_type {
        Some("Type")
    } else if sys.num_inputs.is_none() {
        Some("NumInputs")
    } else if sys.num_outputs.is_none() {
        Some("NumOutputs")
    } else if sys.num_rules.is_none() {
        Some("NumRules")
    } else {
        None
    };
    if let Some(key) = missing {
        return Err(ParseError::new(
            line,
            format!("a {key}= line in [System]"),
            "none",
        ));
    }
    Ok(())
}

fn var_line(d: &mut VarDraft, line: &str, line_no: usize) -> Result<(), ParseError> {
    let (key, v) = key_value(line, line_no)?;
    once(&mut d.seen, key, line_no, line)?;
    match key {
        "Name" => d.name = Some(name_value(v, line_no)?),
        "Range" => {
            let r = vector(v, line_no, "Range")?;
            let pair = match r[..] {
                [lo, hi] => [lo, hi],
                _ => return Err(ParseError::at(line_no, "Range=[lo hi]", v)),
            };
            check_range_pair(pair).map_err(|p| ParseError::at(line_no, p, v))?;
            d.range = Some(pair);
        }
        "NumMFs" => {
            let n = count(v, line_no, "NumMFs")?;
            if n == 0 || n < d.terms.len() {
                return Err(ParseError::at(
                    line_no,
                    format!("NumMFs >= {}", d.terms.len().max(1)),
                    v,
                ));
            }
            d.num_mfs = Some((n, line_no));
        }
        _ => {
            let Some(index) = key.strip_prefix("MF").and_then(|k| k.parse::<usize>().ok()) else {
                return Err(ParseError::at(
                    line_no,
                    "a variable key (Name, Range, NumMFs, MF<k>)",
                    key,
                ));
            };
            if index != d.terms.len() + 1 {
                return Err(ParseError::at(
                    line_no,
                    format!("MF{}", d.terms.len() + 1),
                    key,
                ));
            }
            if let Some((n, _)) = d.num_mfs {
                if index > n {
                    return Err(ParseError::at(
                        line_no,
                        format!("at most NumMFs={n} terms"),
                        key,
                    ));
                }
            }
            let term = mf_value(v, line_no)?;
            if d.terms.iter().any(|t| t.name == term.name) {
                return Err(ParseError::at(
                    line_no,
                    "a term name not used before in this variable",
                    v,
                ));
            }
            d.terms.push(term);
        }
    }
    Ok(())
}

/// `'name':'trimf',[a b c]`.
fn mf_value(v: &str, line_no: usize) -> Result<MfTerm, ParseError> {
    let expected = "'name':'trimf',[a b c] or 'name':'trapmf',[a b c d]";
    let Some((name, rest)) = v.split_once(':') else {
        return Err(ParseError::at(line_no, expected, v));
    };
    let Some((kind, params)) = rest.split_once(',') else {
        return Err(ParseError::at(line_no, expected, v));
    };
    let name = name_value(name.trim(), line_no)?;
    let kind = quoted(kind.trim(), line_no, "the MF type")?;
    let p = vector(params.trim(), line_no, "MF parameters")?;
    let shape = match (kind.as_str(), &p[..]) {
        ("trimf", &[a, b, c]) => MfShape::Triangle([a, b, c]),
        ("trapmf", &[a, b, c, d]) => MfShape::Trapezoid([a, b, c, d]),
        ("trimf", _) => return Err(ParseError::at(line_no, "3 trimf parameters", params.trim())),
        ("trapmf", _) => {
            return Err(ParseError::at(
                line_no,
                "4 trapmf parameters",
                params.trim(),
            ))
        }
        _ => {
            return Err(ParseError::at(
                line_no,
                "MF type 'trimf' or 'trapmf'",
                &kind,
            ))
        }
    };
    let term = MfTerm { name, shape };
    check_term(&term).map_err(|p| ParseError::at(line_no, p, v))?;
    Ok(term)
}

fn finish_var(d: VarDraft) -> Result<FuzzyVariable, ParseError> {
    let line = d.header_line;
    let Some(name) = d.name else {
        return Err(ParseError::new(line, "a Name= line in the section", "none"));
    };
    let Some(range) = d.range else {
        return Err(ParseError::new(
            line,
            "a Range= line in the section",
            "none",
        ));
    };
    let Some((n, n_line)) = d.num_mfs else {
        return Err(ParseError::new(
            line,
            "a NumMFs= line in the section",
            "none",
        ));
    };
    if n != d.terms.len() {
        return Err(ParseError::new(
            n_line,
            format!("NumMFs={} to match the MF lines", d.terms.len()),
            format!("NumMFs={n}"),
        ));
    }
    Ok(FuzzyVariable {
        name,
        range,
        terms: d.terms,
    })
}

/// `a1 … an, c1 … cm (w) : 1`.
fn rule_line(line: &str, line_no: usize, n_in: usize, n_out: usize) -> Result<Rule, ParseError> {
    let expected =
        || format!("a rule `<{n_in} input indices>, <{n_out} output indices> (weight) : 1`");
    let Some((ante, rest)) = line.split_once(',') else {
        return Err(ParseError::at(line_no, expected(), line));
    };
    let Some((cons, rest)) = rest.split_once('(') else {
        return Err(ParseError::at(line_no, expected(), line));
    };
    let Some((weight, rest)) = rest.split_once(')') else {
        return Err(ParseError::at(line_no, expected(), line));
    };
    let Some(conn) = rest.trim().strip_prefix(':') else {
        return Err(ParseError::at(line_no, expected(), line));
    };
    match conn.trim() {
        "1" => {}
        "2" => {
            return Err(ParseError::at(
                line_no,
                "connection 1 (AND; OR rules are not supported)",
                conn.trim(),
            ))
        }
        other => return Err(ParseError::at(line_no, "connection 1 (AND)", other)),
    }
    let indices = |s: &str, n: usize, what: &str| -> Result<Vec<Option<usize>>, ParseError> {
        let items: Vec<&str> = s.split_whitespace().collect();
        if items.len() != n {
            return Err(ParseError::at(
                line_no,
                format!("{n} {what} indices"),
                s.trim(),
            ));
        }
        items
            .iter()
            .map(|t| match t.parse::<usize>() {
                Ok(0) => Ok(None),
                Ok(k) => Ok(Some(k - 1)),
                Err(_) => Err(ParseError::at(
                    line_no,
                    format!("a {what} index >= 0 (negated terms are not supported)"),
                    t,
                )),
            })
            .collect()
    };
    let antecedents = indices(ante, n_in, "input")?;
    let consequents = indices(cons, n_out, "output")?;
    let weight = parse_num(weight.trim(), line_no, "the rule weight")?;
    Ok(Rule {
        antecedents,
        consequents,
        weight,
    })
}
