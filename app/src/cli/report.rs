//! Printing located diagnostics, as text lines or as JSON, and the counts that sum them up.

use mason_planner::validate::{Diagnostic, Severity};
use serde::Serialize;

use crate::locate::Locator;

/// How diagnostics are printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// One line each: `FILE:LINE:COL: error [code] message`, then a summary.
    Text,
    /// A JSON array of the diagnostics, each with a `location` string.
    Json,
}

/// A diagnostic as written in JSON: its own fields plus where it points.
#[derive(Debug, Serialize)]
struct Located<'a> {
    #[serde(flatten)]
    diagnostic: &'a Diagnostic,
    location: String,
}

/// The text line of one diagnostic.
pub fn text_line(locator: &Locator, diagnostic: &Diagnostic) -> String {
    format!(
        "{}: {} [{}] {}",
        locator.locate(diagnostic),
        diagnostic.severity,
        diagnostic.code,
        diagnostic.message
    )
}

/// The diagnostics as a pretty-printed JSON array.
pub fn json(locator: &Locator, diagnostics: &[Diagnostic]) -> anyhow::Result<String> {
    let located: Vec<Located<'_>> = diagnostics
        .iter()
        .map(|diagnostic| Located {
            diagnostic,
            location: locator.locate(diagnostic).to_string(),
        })
        .collect();
    Ok(serde_json::to_string_pretty(&located)?)
}

/// How many errors and warnings there are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    pub errors: usize,
    pub warnings: usize,
}

impl Counts {
    pub fn of(diagnostics: &[Diagnostic]) -> Counts {
        let errors = diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .count();
        Counts {
            errors,
            warnings: diagnostics.len() - errors,
        }
    }
}

impl std::fmt::Display for Counts {
    /// `2 errors, 1 warning`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let plural = |n: usize| if n == 1 { "" } else { "s" };
        write!(
            f,
            "{} error{}, {} warning{}",
            self.errors,
            plural(self.errors),
            self.warnings,
            plural(self.warnings)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_pluralised() {
        let counts = |errors, warnings| Counts { errors, warnings }.to_string();
        assert_eq!(counts(2, 1), "2 errors, 1 warning");
        assert_eq!(counts(1, 0), "1 error, 0 warnings");
    }

    #[test]
    fn json_keeps_every_field_and_adds_the_location() {
        let locator =
            Locator::for_pattern_file("m.toml", "", "pattern.txt", "\nChannel 1, Layer 1: ORANGE\n");
        let diagnostic = Diagnostic {
            code: "layer-colours",
            severity: Severity::Error,
            field: "pattern[0]".into(),
            pattern_line: Some(0),
            message: "wrong".into(),
        };
        let value: serde_json::Value = serde_json::from_str(&json(&locator, &[diagnostic]).unwrap()).unwrap();
        assert_eq!(
            value,
            serde_json::json!([{
                "code": "layer-colours",
                "severity": "error",
                "field": "pattern[0]",
                "pattern_line": 0,
                "message": "wrong",
                "location": "pattern.txt:2:1",
            }])
        );
    }
}
