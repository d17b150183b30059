//! Shared pieces of the `.fis` and `.fll` formats: the parse error and number formatting.

use thiserror::Error;

/// A malformed `.fis` or `.fll` text: the 1-based line, what was expected there and what was
/// found. Problems only visible at the end of the text use the line after the last one.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("line {line}: expected {expected}, found {found}")]
pub struct ParseError {
    /// 1-based line number.
    pub line: usize,
    /// What the parser expected.
    pub expected: String,
    /// What it found (quoted text, or a description such as `end of file`).
    pub found: String,
}

impl ParseError {
    pub(crate) fn new(line: usize, expected: impl Into<String>, found: impl Into<String>) -> Self {
        ParseError {
            line,
            expected: expected.into(),
            found: found.into(),
        }
    }

    /// An error whose `found` part is the offending text, quoted.
    pub(crate) fn at(line: usize, expected: impl Into<String>, text: &str) -> Self {
        const MAX: usize = 60;
        let shown: String = text.chars().take(MAX).collect();
        let ellipsis = if text.chars().count() > MAX {
            "…"
        } else {
            ""
        };
        ParseError::new(line, expected, format!("`{shown}{ellipsis}`"))
    }
}

/// `x` in shortest round-trip form: plain decimal for 1e-5 ≤ |x| < 1e16 (and 0), otherwise
/// scientific (`1e-7`, `2.5e20`). Both read back bit-exactly with `str::parse::<f64>`.
pub(crate) fn fmt_num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) || !a.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Parses a finite number.
pub(crate) fn parse_num(s: &str, line: usize, what: &str) -> Result<f64, ParseError> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ParseError::at(line, format!("{what} (a finite number)"), s)),
    }
}
