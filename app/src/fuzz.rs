//! Fuzzing on stable Rust: the files Mason reads (a mission, an official pattern, a fault
//! schedule, the window's layout), mutated at random from a seed, through the same readers the
//! command line and the window use, and what each answered. The tests run it over the corpus,
//! bounded; `mason figures` tallies it. A reader must never panic, and a file it refuses must be
//! named in the refusal.

use std::panic::{AssertUnwindSafe, catch_unwind};

use mason_planner::mission::Mission;
use mason_planner::pattern::Pattern;
use mason_planner::validate::{Severity, validate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A kind of file Mason reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    Mission,
    Pattern,
    Faults,
    Layout,
}

impl Target {
    pub const ALL: [Target; 4] = [Target::Mission, Target::Pattern, Target::Faults, Target::Layout];

    /// The name the reader is given for the file, which a refusal must name.
    pub fn file_name(self) -> &'static str {
        match self {
            Target::Mission => "mission.toml",
            Target::Pattern => "pattern.txt",
            Target::Faults => "faults.toml",
            Target::Layout => "layout.toml",
        }
    }

    /// The files mutations start from: the project's own examples, and the corpus's files in
    /// `tests/corpus/` (odd but legal texts, and cases that once broke a reader).
    pub fn corpus(self) -> Vec<String> {
        match self {
            Target::Mission => vec![
                mason_planner::mission::DEFAULT_MISSION_TOML.to_string(),
                include_str!("../../tests/corpus/mission-turned.toml").to_string(),
            ],
            Target::Pattern => vec![
                Mission::default().pattern.to_text(),
                include_str!("../../tests/corpus/pattern-crlf.txt").to_string(),
            ],
            Target::Faults => vec![
                include_str!("../../assets/faults/example.toml").to_string(),
                include_str!("../../assets/faults/issue.toml").to_string(),
            ],
            Target::Layout => vec![
                toml::to_string(&crate::gui::layout::Saved::default()).unwrap_or_default(),
                include_str!("../../tests/corpus/layout-planning.toml").to_string(),
            ],
        }
    }
}

/// What a reader answered.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// Read, and (a mission or a pattern) valid.
    Read,
    /// Read, and refused by validation with this many errors.
    Invalid { errors: usize },
    /// Refused as it was read, with this message (for the layout: the default used, with it).
    Refused { message: String },
    /// The reader panicked, with this message.
    Panicked { message: String },
}

/// `text` through `target`'s reader, and on to validation where the reader has one.
pub fn answer(target: Target, text: &str) -> Answer {
    let name = target.file_name();
    let read = catch_unwind(AssertUnwindSafe(|| match target {
        Target::Mission => match Mission::from_toml(text, name) {
            Ok(m) => errors_of(&m),
            Err(e) => Answer::Refused {
                message: e.to_string(),
            },
        },
        Target::Pattern => match Pattern::parse(text, name) {
            Ok(p) => errors_of(&Mission {
                pattern: p,
                ..Mission::default()
            }),
            Err(e) => Answer::Refused {
                message: e.to_string(),
            },
        },
        Target::Faults => match crate::fault_file::parse_faults(text, name) {
            Ok(_) => Answer::Read,
            Err(e) => Answer::Refused {
                message: e.to_string(),
            },
        },
        Target::Layout => {
            match crate::gui::layout::parse_toml::<crate::gui::layout::Saved>(text, name, "the layout") {
                (_, None) => Answer::Read,
                (_, Some(message)) => Answer::Refused { message },
            }
        }
    }));
    read.unwrap_or_else(|panic| Answer::Panicked {
        message: panic
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default(),
    })
}

fn errors_of(m: &Mission) -> Answer {
    let errors = validate(m)
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .count();
    if errors == 0 {
        Answer::Read
    } else {
        Answer::Invalid { errors }
    }
}

/// Pieces a mutation inserts: the edges of numbers, TOML's brackets and quotes, and characters
/// past ASCII.
const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "18446744073709551616",
    "4294967296",
    "\"\"",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    "=",
    ",",
    ".",
    "#",
    "\n",
    "\"",
    "'",
    "true",
    "[]",
    "\u{feff}",
    "é",
    "\t",
    "x",
];

/// `text` with one to four random edits: a span deleted, a line repeated, a token inserted, a
/// number replaced by a token, or the end cut off.
pub fn mutate(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for _ in 0..rng.random_range(1..=4) {
        let at = rng.random_range(0..=chars.len());
        match rng.random_range(0..5) {
            0 => {
                let end = (at + rng.random_range(1..=40)).min(chars.len());
                chars.drain(at..end);
            }
            1 => {
                let start = chars[..at].iter().rposition(|c| *c == '\n').map_or(0, |i| i + 1);
                let end = chars[at..]
                    .iter()
                    .position(|c| *c == '\n')
                    .map_or(chars.len(), |i| at + i + 1);
                let line: Vec<char> = chars[start..end].to_vec();
                chars.splice(end..end, line);
            }
            2 => {
                let token = TOKENS[rng.random_range(0..TOKENS.len())];
                chars.splice(at..at, token.chars());
            }
            3 => {
                // The number nearest after `at`, replaced.
                if let Some(start) = chars[at..].iter().position(char::is_ascii_digit).map(|i| at + i) {
                    let end = chars[start..]
                        .iter()
                        .position(|c| !(c.is_ascii_digit() || *c == '.' || *c == 'e'))
                        .map_or(chars.len(), |i| start + i);
                    let token = TOKENS[rng.random_range(0..11)];
                    chars.splice(start..end, token.chars());
                }
            }
            _ => chars.truncate(at),
        }
    }
    chars.into_iter().collect()
}

/// What `runs` mutated files of `target` were answered, from `seed`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tally {
    pub tried: usize,
    pub read: usize,
    pub invalid: usize,
    pub refused: usize,
    /// Refusals that do not name the file.
    pub unnamed: Vec<String>,
    /// Panics, with the text that caused each.
    pub panics: Vec<(String, String)>,
}

/// Mutates the corpus of `target` `runs` times, from `seed`, and tallies the answers.
pub fn fuzz(target: Target, runs: usize, seed: u64) -> Tally {
    let corpus = target.corpus();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tally = Tally::default();
    for k in 0..runs {
        let text = mutate(&corpus[k % corpus.len()], &mut rng);
        tally.tried += 1;
        match answer(target, &text) {
            Answer::Read => tally.read += 1,
            Answer::Invalid { .. } => tally.invalid += 1,
            Answer::Refused { message } => {
                tally.refused += 1;
                if !message.contains(target.file_name()) {
                    tally.unnamed.push(message);
                }
            }
            Answer::Panicked { message } => tally.panics.push((message, text)),
        }
    }
    tally
}
