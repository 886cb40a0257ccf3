//! The official wall pattern file ("Channel 1, Layer 1: BLUE GREEN RED ..."), read and written
//! exactly as the organisers hand it out, and the organisers' generator.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::colour::{Colour, WallKind};
use crate::rng::subsystem_rng;

/// One line of the pattern: the bricks of one layer of one channel (UAV wall) or segment (UGV
/// wall), in order from the run's start.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PatternLine {
    pub wall: WallKind,
    /// 1-based channel or segment number, as in the file.
    pub run: u32,
    /// 1-based layer number, 1 at the bottom.
    pub layer: u32,
    pub bricks: Vec<Colour>,
}

impl std::fmt::Display for PatternLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}, Layer {}:",
            self.wall.pattern_word(),
            self.run,
            self.layer
        )?;
        for brick in &self.bricks {
            write!(f, " {}", brick.pattern_word())?;
        }
        Ok(())
    }
}

/// A whole pattern: the lines in the order they were read or generated.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Pattern {
    pub lines: Vec<PatternLine>,
}

/// A pattern file that could not be read, located to the line and column.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{source_name}:{line}:{column}: {message}")]
pub struct PatternError {
    pub source_name: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
}

/// Where a line failed, before the file name is known.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LineError {
    /// 1-based column of the offending token.
    pub column: usize,
    pub message: String,
}

impl std::fmt::Display for LineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "column {}: {}", self.column, self.message)
    }
}

/// What the organisers' generator needs to know about the walls.
#[derive(Debug, Clone, PartialEq)]
pub struct PatternSpec {
    pub walls: Vec<WallSpec>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct WallSpec {
    pub wall: WallKind,
    pub runs: u32,
    pub layers: u32,
    /// 1-based number of the run reserved for orange bricks.
    pub orange_run: u32,
    pub orange_per_layer: u32,
    /// The multiset every other run's layer is a permutation of (RRRRGGB in the rules).
    pub layer_recipe: Vec<Colour>,
}

impl PatternLine {
    /// Parses one line of the official format.
    pub fn parse(text: &str) -> Result<PatternLine, LineError> {
        let mut cur = Cursor::new(text);
        cur.skip_spaces();
        let (col, word) = cur.word();
        let wall = match word {
            "Channel" => WallKind::Uav,
            "Segment" => WallKind::Ugv,
            other => {
                return Err(LineError {
                    column: col,
                    message: format!("unknown line kind \"{other}\", expected \"Channel\" or \"Segment\""),
                });
            }
        };
        cur.skip_spaces();
        let run = cur.number(&format!("{} number", wall.run_noun()))?;
        cur.skip_spaces();
        cur.expect(',')?;
        cur.skip_spaces();
        let (col, word) = cur.word();
        if word != "Layer" {
            return Err(LineError {
                column: col,
                message: format!("found \"{word}\", expected \"Layer\""),
            });
        }
        cur.skip_spaces();
        let layer = cur.number("layer number")?;
        cur.skip_spaces();
        cur.expect(':')?;
        let mut bricks = Vec::new();
        loop {
            cur.skip_spaces();
            if cur.at_end() {
                break;
            }
            let (col, word) = cur.word();
            match Colour::from_pattern_word(word) {
                Some(colour) => bricks.push(colour),
                None => {
                    return Err(LineError {
                        column: col,
                        message: format!("unknown colour \"{word}\", expected RED, GREEN, BLUE or ORANGE"),
                    });
                }
            }
        }
        if bricks.is_empty() {
            return Err(LineError {
                column: cur.column(),
                message: "expected at least one colour (RED, GREEN, BLUE or ORANGE) after the colon".into(),
            });
        }
        Ok(PatternLine {
            wall,
            run,
            layer,
            bricks,
        })
    }
}

impl Pattern {
    /// Parses a whole pattern file. Blank lines are skipped; a channel/layer given twice is an
    /// error. `source_name` is what error messages call the file.
    pub fn parse(text: &str, source_name: &str) -> Result<Pattern, PatternError> {
        let mut lines = Vec::new();
        let mut first_seen: BTreeMap<(WallKind, u32, u32), usize> = BTreeMap::new();
        for (index, raw) in text.lines().enumerate() {
            let line_no = index + 1;
            if raw.trim().is_empty() {
                continue;
            }
            let line = PatternLine::parse(raw).map_err(|e| PatternError {
                source_name: source_name.to_string(),
                line: line_no,
                column: e.column,
                message: e.message,
            })?;
            if let Some(first) = first_seen.insert((line.wall, line.run, line.layer), line_no) {
                return Err(PatternError {
                    source_name: source_name.to_string(),
                    line: line_no,
                    column: 1,
                    message: format!(
                        "{} {}, Layer {} is given twice (first on line {first})",
                        line.wall.pattern_word(),
                        line.run,
                        line.layer
                    ),
                });
            }
            lines.push(line);
        }
        if lines.is_empty() {
            return Err(PatternError {
                source_name: source_name.to_string(),
                line: 1,
                column: 1,
                message: "the pattern is empty, expected lines like \"Channel 1, Layer 1: RED GREEN ...\""
                    .into(),
            });
        }
        Ok(Pattern { lines })
    }

    /// The official text, one line per channel or segment and layer, each ending in a newline.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        for line in &self.lines {
            let _ = writeln!(out, "{line}");
        }
        out
    }

    /// The bricks of one layer of one run, if the pattern has that line.
    pub fn layer(&self, wall: WallKind, run: u32, layer: u32) -> Option<&[Colour]> {
        self.lines
            .iter()
            .find(|l| l.wall == wall && l.run == run && l.layer == layer)
            .map(|l| l.bricks.as_slice())
    }

    /// Index of the line for a run and layer, for locating diagnostics.
    pub fn line_index(&self, wall: WallKind, run: u32, layer: u32) -> Option<usize> {
        self.lines
            .iter()
            .position(|l| l.wall == wall && l.run == run && l.layer == layer)
    }

    /// How many bricks of each colour one wall needs.
    pub fn count(&self, wall: WallKind, colour: Colour) -> usize {
        self.lines
            .iter()
            .filter(|l| l.wall == wall)
            .flat_map(|l| l.bricks.iter())
            .filter(|c| **c == colour)
            .count()
    }

    /// The organisers' generator: every non-orange run's layer is a uniformly random permutation
    /// of the recipe (105 distinct orders for RRRRGGB), the orange run gets its oranges. The same
    /// seed always gives the same pattern.
    pub fn generate(seed: u64, spec: &PatternSpec) -> Pattern {
        let mut rng = subsystem_rng(seed, "pattern");
        let mut lines = Vec::new();
        for wall in &spec.walls {
            for layer in 1..=wall.layers {
                for run in 1..=wall.runs {
                    let bricks = if run == wall.orange_run {
                        vec![Colour::Orange; wall.orange_per_layer as usize]
                    } else {
                        let mut bricks = wall.layer_recipe.clone();
                        bricks.shuffle(&mut rng);
                        bricks
                    };
                    lines.push(PatternLine {
                        wall: wall.wall,
                        run,
                        layer,
                        bricks,
                    });
                }
            }
        }
        Pattern { lines }
    }
}

impl WallSpec {
    /// One layer of one run as the organisers' generator draws it: the oranges on the orange
    /// run, else a uniformly random order of the recipe. The same seed, run and layer always
    /// give the same layer.
    pub fn random_layer(&self, seed: u64, run: u32, layer: u32) -> Vec<Colour> {
        if run == self.orange_run {
            return vec![Colour::Orange; self.orange_per_layer as usize];
        }
        let mut rng = subsystem_rng(seed, &format!("pattern layer {:?} {run} {layer}", self.wall));
        let mut bricks = self.layer_recipe.clone();
        bricks.shuffle(&mut rng);
        bricks
    }
}

impl Serialize for Pattern {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.lines.iter().map(|l| l.to_string()))
    }
}

impl<'de> Deserialize<'de> for Pattern {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let lines = Vec::<PatternLineText>::deserialize(deserializer)?;
        Ok(Pattern {
            lines: lines.into_iter().map(|l| l.0).collect(),
        })
    }
}

/// How a bad pattern line inside a mission file starts its error, so the mission reader can
/// point at the offending word.
pub const MISSION_LINE_ERROR_PREFIX: &str = "pattern line \"";

/// One pattern line inside a mission file: a string in the official format. Deserialising it
/// element by element lets the TOML reader point at the offending string.
struct PatternLineText(PatternLine);

impl<'de> Deserialize<'de> for PatternLineText {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        PatternLine::parse(&text)
            .map(PatternLineText)
            .map_err(|e| serde::de::Error::custom(format!("{MISSION_LINE_ERROR_PREFIX}{text}\", {e}")))
    }
}

struct Cursor<'a> {
    text: &'a str,
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn new(text: &'a str) -> Self {
        Self { text, pos: 0 }
    }

    fn rest(&self) -> &'a str {
        &self.text[self.pos..]
    }

    fn at_end(&self) -> bool {
        self.rest().trim().is_empty()
    }

    /// 1-based column of the cursor, in characters.
    fn column(&self) -> usize {
        self.text[..self.pos].chars().count() + 1
    }

    fn skip_spaces(&mut self) {
        let trimmed = self.rest().trim_start_matches([' ', '\t']);
        self.pos = self.text.len() - trimmed.len();
    }

    /// The next run of letters (or, for a bad token, of anything but spaces and punctuation).
    fn word(&mut self) -> (usize, &'a str) {
        let col = self.column();
        let rest = self.rest();
        let end = rest
            .find(|c: char| c.is_whitespace() || c == ',' || c == ':')
            .unwrap_or(rest.len());
        let end = if end == 0 {
            rest.chars().next().map_or(0, char::len_utf8)
        } else {
            end
        };
        self.pos += end;
        (col, &rest[..end])
    }

    fn number(&mut self, what: &str) -> Result<u32, LineError> {
        let col = self.column();
        let rest = self.rest();
        let end = rest.find(|c: char| !c.is_ascii_digit()).unwrap_or(rest.len());
        let digits = &rest[..end];
        match digits.parse::<u32>() {
            Ok(n) if n >= 1 => {
                self.pos += end;
                Ok(n)
            }
            _ => {
                let (_, found) = self.word();
                Err(LineError {
                    column: col,
                    message: format!("found \"{found}\", expected a {what} (1, 2, ...)"),
                })
            }
        }
    }

    fn expect(&mut self, c: char) -> Result<(), LineError> {
        if self.rest().starts_with(c) {
            self.pos += c.len_utf8();
            Ok(())
        } else {
            let col = self.column();
            let found = self
                .rest()
                .chars()
                .next()
                .map_or("end of line".to_string(), |f| format!("\"{f}\""));
            Err(LineError {
                column: col,
                message: format!("found {found}, expected \"{c}\""),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const EXAMPLE: &str = "Channel 1, Layer 1: BLUE GREEN RED RED RED RED GREEN\n\
                           Channel 4, Layer 2: ORANGE ORANGE\n\
                           Segment 1, Layer 3: RED GREEN RED BLUE RED GREEN RED\n\
                           Segment 2, Layer 5: ORANGE ORANGE\n";

    fn official_spec() -> PatternSpec {
        let recipe = vec![
            Colour::Red,
            Colour::Red,
            Colour::Red,
            Colour::Red,
            Colour::Green,
            Colour::Green,
            Colour::Blue,
        ];
        PatternSpec {
            walls: vec![
                WallSpec {
                    wall: WallKind::Uav,
                    runs: 4,
                    layers: 2,
                    orange_run: 4,
                    orange_per_layer: 2,
                    layer_recipe: recipe.clone(),
                },
                WallSpec {
                    wall: WallKind::Ugv,
                    runs: 2,
                    layers: 5,
                    orange_run: 2,
                    orange_per_layer: 2,
                    layer_recipe: recipe,
                },
            ],
        }
    }

    #[test]
    fn reads_the_official_example_and_writes_it_back_unchanged() {
        let pattern = Pattern::parse(EXAMPLE, "pattern.txt").unwrap();
        assert_eq!(pattern.lines.len(), 4);
        assert_eq!(pattern.lines[2].wall, WallKind::Ugv);
        assert_eq!(pattern.lines[2].layer, 3);
        assert_eq!(
            pattern.layer(WallKind::Uav, 4, 2),
            Some(&[Colour::Orange, Colour::Orange][..])
        );
        assert_eq!(pattern.to_text(), EXAMPLE);
    }

    #[test]
    fn unknown_colour_is_located_to_line_and_column() {
        let text = "Channel 1, Layer 1: RED\nChannel 2, Layer 1: RED\nChannel 3, Layer 1: PURPLE RED\n";
        let err = Pattern::parse(text, "pattern.txt").unwrap_err();
        assert_eq!(
            err.to_string(),
            "pattern.txt:3:21: unknown colour \"PURPLE\", expected RED, GREEN, BLUE or ORANGE"
        );
    }

    #[test]
    fn malformed_lines_say_what_was_expected() {
        let cases = [
            ("Chanel 1, Layer 1: RED", 1, "expected \"Channel\" or \"Segment\""),
            ("Channel x, Layer 1: RED", 9, "expected a channel number"),
            ("Channel 1 Layer 1: RED", 11, "expected \",\""),
            ("Channel 1, Level 1: RED", 12, "expected \"Layer\""),
            ("Segment 2, Layer 0: RED", 18, "expected a layer number"),
            ("Channel 1, Layer 1 RED", 20, "expected \":\""),
            ("Channel 1, Layer 1:", 20, "expected at least one colour"),
        ];
        for (line, column, expected) in cases {
            let err = Pattern::parse(line, "p.txt").unwrap_err();
            assert_eq!(err.line, 1, "{line}");
            assert_eq!(err.column, column, "{line}: {err}");
            assert!(err.message.contains(expected), "{line}: {err}");
        }
    }

    #[test]
    fn a_line_given_twice_is_refused() {
        let text = "Channel 1, Layer 1: RED\n\nChannel 1, Layer 1: GREEN\n";
        let err = Pattern::parse(text, "p.txt").unwrap_err();
        assert_eq!(err.line, 3);
        assert!(err.message.contains("first on line 1"), "{err}");
    }

    #[test]
    fn empty_file_is_refused() {
        assert!(Pattern::parse("\n \n", "p.txt").is_err());
    }

    #[test]
    fn generator_is_deterministic_and_covers_every_line() {
        let spec = official_spec();
        let a = Pattern::generate(42, &spec);
        assert_eq!(a, Pattern::generate(42, &spec));
        assert_ne!(a, Pattern::generate(43, &spec));
        assert_eq!(a.lines.len(), 4 * 2 + 2 * 5);
        assert_eq!(a.count(WallKind::Uav, Colour::Orange), 4);
        assert_eq!(a.count(WallKind::Ugv, Colour::Red), 20);
    }

    #[test]
    fn generator_reaches_all_105_orders() {
        let spec = official_spec();
        let mut orders = std::collections::BTreeSet::new();
        for seed in 0..400 {
            let p = Pattern::generate(seed, &spec);
            for line in p.lines.iter().filter(|l| l.bricks.len() == 7) {
                orders.insert(line.to_string().split(':').nth(1).unwrap_or_default().to_string());
            }
        }
        assert_eq!(orders.len(), 105);
    }

    #[test]
    fn a_random_layer_is_a_seeded_order_of_the_recipe() {
        let spec = official_spec();
        let wall = &spec.walls[0];
        let a = wall.random_layer(7, 1, 2);
        assert_eq!(a, wall.random_layer(7, 1, 2));
        let mut sorted = a.clone();
        sorted.sort();
        assert_eq!(sorted, wall.layer_recipe);
        let orders: std::collections::BTreeSet<_> = (0..50).map(|s| wall.random_layer(s, 1, 2)).collect();
        assert!(orders.len() > 20, "{} orders from 50 seeds", orders.len());
        assert_eq!(wall.random_layer(7, 4, 1), vec![Colour::Orange; 2]);
    }

    proptest! {
        #[test]
        fn generated_layers_are_permutations_of_the_recipe(seed in any::<u64>()) {
            let spec = official_spec();
            let p = Pattern::generate(seed, &spec);
            for line in &p.lines {
                let wall = spec.walls.iter().find(|w| w.wall == line.wall).unwrap();
                if line.run == wall.orange_run {
                    prop_assert_eq!(&line.bricks, &vec![Colour::Orange; 2]);
                } else {
                    let mut sorted = line.bricks.clone();
                    sorted.sort();
                    prop_assert_eq!(sorted, wall.layer_recipe.clone());
                }
            }
        }

        #[test]
        fn pattern_text_round_trips(seed in any::<u64>()) {
            let p = Pattern::generate(seed, &official_spec());
            let text = p.to_text();
            let back = Pattern::parse(&text, "p.txt").unwrap();
            prop_assert_eq!(&back, &p);
            prop_assert_eq!(back.to_text(), text);
        }
    }
}
