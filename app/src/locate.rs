//! Turns a validation [`Diagnostic`] into a place a person (or an editor) can jump to: a line and
//! column in the pattern file or the mission file when the diagnostic concerns a pattern line,
//! otherwise the mission file and the field's path.

use std::ops::Range;

use mason_planner::mission::line_column;
use mason_planner::validate::Diagnostic;
use serde::Deserialize;

/// Where a diagnostic points.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A 1-based line and column in a file.
    Line {
        file: String,
        line: usize,
        column: usize,
    },
    /// A field of the mission file, by its path (`uav_pile.rows`), where the file does not
    /// write it (a default, or a mission not read from a file).
    Field { file: String, field: String },
    /// A field of the mission file and the 1-based line and column of its value.
    FieldAt {
        file: String,
        field: String,
        line: usize,
        column: usize,
    },
    /// A whole file, when nothing narrower applies (a line missing from a pattern file).
    File { file: String },
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Location::Line { file, line, column } => write!(f, "{file}:{line}:{column}"),
            Location::Field { file, field } => write!(f, "{file}: field {field}"),
            Location::FieldAt {
                file,
                field,
                line,
                column,
            } => write!(f, "{file}:{line}:{column}: field {field}"),
            Location::File { file } => f.write_str(file),
        }
    }
}

/// Locates the diagnostics of one mission, knowing where its pattern came from.
#[derive(Debug, Clone)]
pub struct Locator {
    mission_name: String,
    /// The pattern file's name when `--pattern` replaced the mission's pattern.
    pattern_file: Option<String>,
    /// 1-based (line, column) of each pattern line, by index into `mission.pattern.lines`, in
    /// the file the pattern came from.
    pattern_positions: Vec<(usize, usize)>,
    /// The mission file's text, to find the line of any other field in.
    mission_text: String,
}

impl Locator {
    /// For a mission whose pattern is the one written in the mission file itself.
    pub fn for_mission(mission_name: &str, mission_text: &str) -> Locator {
        let pattern_positions = pattern_string_spans(mission_text)
            .into_iter()
            .map(|span| line_column(mission_text, content_start(mission_text, span)))
            .collect();
        Locator {
            mission_name: mission_name.to_string(),
            pattern_file: None,
            pattern_positions,
            mission_text: mission_text.to_string(),
        }
    }

    /// For a mission (`mission_text`) whose pattern was replaced by a pattern file (`--pattern`).
    pub fn for_pattern_file(
        mission_name: &str,
        mission_text: &str,
        pattern_name: &str,
        pattern_text: &str,
    ) -> Locator {
        Locator {
            mission_name: mission_name.to_string(),
            pattern_file: Some(pattern_name.to_string()),
            pattern_positions: non_blank_lines(pattern_text).map(|line| (line, 1)).collect(),
            mission_text: mission_text.to_string(),
        }
    }

    pub fn locate(&self, diagnostic: &Diagnostic) -> Location {
        let position = diagnostic
            .pattern_line
            .and_then(|index| self.pattern_positions.get(index));
        match (position, &self.pattern_file) {
            (Some(&(line, column)), Some(file)) => Location::Line {
                file: file.clone(),
                line,
                column,
            },
            (Some(&(line, column)), None) => Location::Line {
                file: self.mission_name.clone(),
                line,
                column,
            },
            // The mission's `pattern` field was replaced, so a finding about the pattern as a
            // whole (a missing line) belongs to the pattern file, not to the mission.
            (None, Some(file)) if is_pattern_field(&diagnostic.field) => {
                Location::File { file: file.clone() }
            }
            (None, _) => match field_span(&self.mission_text, &diagnostic.field) {
                Some(span) => {
                    let (line, column) = line_column(&self.mission_text, span.start);
                    Location::FieldAt {
                        file: self.mission_name.clone(),
                        field: diagnostic.field.clone(),
                        line,
                        column,
                    }
                }
                None => Location::Field {
                    file: self.mission_name.clone(),
                    field: diagnostic.field.clone(),
                },
            },
        }
    }
}

/// One step of a field's path: a table's key, or an array's index.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

/// The steps of a diagnostic's field path (`presets.iris.cameras[0].hfov_deg`); none for a
/// path that is not one.
fn steps(field: &str) -> Option<Vec<Step<'_>>> {
    let mut out = Vec::new();
    for part in field.split('.') {
        let (key, mut rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if key.is_empty() {
            return None;
        }
        out.push(Step::Key(key));
        while !rest.is_empty() {
            let (index, after) = rest.split_once(']')?;
            out.push(Step::Index(index.parse().ok()?));
            rest = after.strip_prefix('[').unwrap_or(after);
        }
    }
    Some(out)
}

/// The byte span of the value a field path names in a TOML text, where the text writes it.
fn field_span(text: &str, field: &str) -> Option<Range<usize>> {
    use toml::de::{DeTable, DeValue};
    let document = DeTable::parse(text).ok()?;
    let span = document.span();
    let mut value = toml::Spanned::new(span, DeValue::Table(document.into_inner()));
    for step in steps(field)? {
        value = match (value.into_inner(), step) {
            (DeValue::Table(table), Step::Key(key)) => table
                .into_iter()
                .find(|(k, _)| k.get_ref() == key)
                .map(|(_, v)| v)?,
            (DeValue::Array(array), Step::Index(i)) => array.into_iter().nth(i)?,
            _ => return None,
        };
    }
    Some(value.span())
}

fn is_pattern_field(field: &str) -> bool {
    field == "pattern" || field.starts_with("pattern[")
}

/// 1-based numbers of the lines `Pattern::parse` reads (it skips blank ones), in order.
fn non_blank_lines(text: &str) -> impl Iterator<Item = usize> + '_ {
    text.lines()
        .enumerate()
        .filter(|(_, raw)| !raw.trim().is_empty())
        .map(|(index, _)| index + 1)
}

/// Byte spans of the strings of the mission's top-level `pattern` array, quotes included.
///
/// Taken from the TOML parser rather than by searching for each line's text, so that a line
/// written with other spacing, a line given twice, or the same text in a comment above the
/// array still point at the right string.
fn pattern_string_spans(mission_text: &str) -> Vec<Range<usize>> {
    #[derive(Deserialize)]
    struct PatternOnly {
        #[serde(default)]
        pattern: Vec<toml::Spanned<String>>,
    }
    // The mission has already parsed; should this somehow fail, diagnostics fall back to
    // naming the field, which is still correct, only less precise.
    toml::from_str::<PatternOnly>(mission_text)
        .map(|p| p.pattern.into_iter().map(|s| s.span()).collect())
        .unwrap_or_default()
}

/// Offset of the first character inside a string literal, so that column 1 of a pattern line
/// maps to the same place as in the planner's parse errors.
fn content_start(text: &str, span: Range<usize>) -> usize {
    let literal = text.get(span.clone()).unwrap_or_default();
    if literal.starts_with("\"\"\"") || literal.starts_with("'''") {
        // A multi-line string drops a newline right after its opening delimiter.
        let after = &literal[3..];
        let newline = if after.starts_with("\r\n") {
            2
        } else {
            usize::from(after.starts_with('\n'))
        };
        span.start + 3 + newline
    } else if literal.starts_with('"') || literal.starts_with('\'') {
        span.start + 1
    } else {
        span.start
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::Mission;
    use mason_planner::mission::{DEFAULT_MISSION_NAME, DEFAULT_MISSION_TOML};
    use mason_planner::validate::Severity;

    fn diagnostic(field: &str, pattern_line: Option<usize>) -> Diagnostic {
        Diagnostic {
            code: "layer-colours",
            severity: Severity::Error,
            field: field.into(),
            pattern_line,
            message: "m".into(),
        }
    }

    fn line(file: &str, line: usize, column: usize) -> Location {
        Location::Line {
            file: file.into(),
            line,
            column,
        }
    }

    #[test]
    fn pattern_file_lines_skip_blank_lines() {
        let text = "\nChannel 1, Layer 1: RED\n   \nChannel 2, Layer 1: RED\r\nChannel 3, Layer 1: RED\n";
        let locator = Locator::for_pattern_file("m.toml", "", "pattern.txt", text);
        assert_eq!(
            locator.locate(&diagnostic("pattern[0]", Some(0))),
            line("pattern.txt", 2, 1)
        );
        assert_eq!(
            locator.locate(&diagnostic("pattern[1]", Some(1))),
            line("pattern.txt", 4, 1)
        );
        assert_eq!(
            locator.locate(&diagnostic("pattern[2]", Some(2))),
            line("pattern.txt", 5, 1)
        );
    }

    #[test]
    fn mission_pattern_lines_point_inside_their_quotes() {
        let locator = Locator::for_mission(DEFAULT_MISSION_NAME, DEFAULT_MISSION_TOML);
        let mission = Mission::embedded_default().unwrap();
        for (index, pattern_line) in mission.pattern.lines.iter().enumerate() {
            let Location::Line { file, line, column } = locator.locate(&diagnostic("p", Some(index))) else {
                panic!("pattern line {index} is not located to a line");
            };
            assert_eq!(file, DEFAULT_MISSION_NAME);
            let text_line = DEFAULT_MISSION_TOML.lines().nth(line - 1).unwrap();
            let quoted = format!("\"{pattern_line}\"");
            assert_eq!(text_line.find(&quoted), Some(column - 2), "{text_line}");
        }
    }

    #[test]
    fn mission_lines_are_found_by_position_not_by_text() {
        // The first line's text also appears in a comment, the second is spaced unusually, and
        // the third repeats the first: searching for the quoted text would get all three wrong.
        let text = "format_version = 1\n\
                    # was \"Channel 1, Layer 1: RED\"\n\
                    pattern = [\"Channel 1, Layer 1: RED\",\n\
                    \x20 'Channel 2,Layer 1:  RED',\n\
                    \x20 \"Channel 1, Layer 1: RED\"]\n";
        let mission = Mission::from_toml(text, "m.toml").unwrap();
        assert_eq!(mission.pattern.lines.len(), 3);
        let locator = Locator::for_mission("m.toml", text);
        assert_eq!(
            locator.locate(&diagnostic("pattern[0]", Some(0))),
            line("m.toml", 3, 13)
        );
        assert_eq!(
            locator.locate(&diagnostic("pattern[1]", Some(1))),
            line("m.toml", 4, 4)
        );
        assert_eq!(
            locator.locate(&diagnostic("pattern[2]", Some(2))),
            line("m.toml", 5, 4)
        );
    }

    #[test]
    fn multi_line_strings_point_at_their_first_character() {
        let text = "format_version = 1\npattern = [\"\"\"\nChannel 1, Layer 1: RED\"\"\"]\n";
        let locator = Locator::for_mission("m.toml", text);
        assert_eq!(
            locator.locate(&diagnostic("pattern[0]", Some(0))),
            line("m.toml", 3, 1)
        );
    }

    #[test]
    fn other_fields_name_the_mission_file() {
        let locator = Locator::for_pattern_file("m.toml", "", "pattern.txt", "Channel 1, Layer 1: RED\n");
        let location = locator.locate(&diagnostic("uav_pile.rows", None));
        assert_eq!(location.to_string(), "m.toml: field uav_pile.rows");
        let locator = Locator::for_mission("m.toml", "format_version = 1\n");
        assert_eq!(
            locator.locate(&diagnostic("pattern", None)).to_string(),
            "m.toml: field pattern"
        );
    }

    #[test]
    fn a_field_the_file_writes_is_located_at_its_value() {
        let text = "[rules]\ntime_limit_secs = -5.0\n\n[[uav_pile.rows]]\ncolour = \"red\"\ncount = 1000\n\n\
                    [presets.iris]\ncameras = [{ hfov_deg = 80.0 }, { hfov_deg = 200.0 }]\n";
        let locator = Locator::for_mission("m.toml", text);
        let at = |field: &str| locator.locate(&diagnostic(field, None)).to_string();
        assert_eq!(
            at("rules.time_limit_secs"),
            "m.toml:2:19: field rules.time_limit_secs"
        );
        assert_eq!(
            at("uav_pile.rows[0].count"),
            "m.toml:6:9: field uav_pile.rows[0].count"
        );
        assert_eq!(
            at("presets.iris.cameras[1].hfov_deg"),
            "m.toml:9:46: field presets.iris.cameras[1].hfov_deg"
        );
        // Not written in the file (a default), or not a path: the field's name alone.
        assert_eq!(at("rules.min_gap_m"), "m.toml: field rules.min_gap_m");
        assert_eq!(
            at("uav_pile.rows[7].count"),
            "m.toml: field uav_pile.rows[7].count"
        );
        assert_eq!(at("rules..x"), "m.toml: field rules..x");
    }

    #[test]
    fn whole_pattern_findings_name_the_pattern_file_it_came_from() {
        let locator = Locator::for_pattern_file("m.toml", "", "pattern.txt", "Channel 1, Layer 1: RED\n");
        assert_eq!(
            locator.locate(&diagnostic("pattern", None)).to_string(),
            "pattern.txt"
        );
    }

    #[test]
    fn an_index_past_the_end_falls_back_to_the_field() {
        let locator = Locator::for_mission("m.toml", "format_version = 1\n");
        assert_eq!(
            locator.locate(&diagnostic("pattern[4]", Some(4))).to_string(),
            "m.toml: field pattern[4]"
        );
    }
}
