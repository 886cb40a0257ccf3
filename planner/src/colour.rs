//! The four brick colours and the two walls they are laid on.

use serde::{Deserialize, Serialize};

/// A brick colour; it fixes the brick type (size, mass, plates, points).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Colour {
    Red,
    Green,
    Blue,
    Orange,
}

impl Colour {
    /// All colours, in the order of the seed's score and points matrices' rows reversed
    /// (light to heavy). Use [`Colour::SEED_ROWS`] for the matrix order.
    pub const ALL: [Colour; 4] = [Colour::Red, Colour::Green, Colour::Blue, Colour::Orange];

    /// The seed's row order of the 4 x 3 score and points matrices: orange, blue, green, red.
    pub const SEED_ROWS: [Colour; 4] = [Colour::Orange, Colour::Blue, Colour::Green, Colour::Red];

    /// The word used in the official pattern file.
    pub fn pattern_word(self) -> &'static str {
        match self {
            Colour::Red => "RED",
            Colour::Green => "GREEN",
            Colour::Blue => "BLUE",
            Colour::Orange => "ORANGE",
        }
    }

    /// Parses an official pattern word (upper case, as the organisers write it).
    pub fn from_pattern_word(word: &str) -> Option<Colour> {
        Colour::ALL.into_iter().find(|c| c.pattern_word() == word)
    }

    /// Row of this colour in the seed's 4 x 3 matrices.
    pub fn seed_row(self) -> usize {
        match self {
            Colour::Orange => 0,
            Colour::Blue => 1,
            Colour::Green => 2,
            Colour::Red => 3,
        }
    }
}

impl std::fmt::Display for Colour {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Colour::Red => "red",
            Colour::Green => "green",
            Colour::Blue => "blue",
            Colour::Orange => "orange",
        })
    }
}

/// Which of the two walls: the UAVs' zig-zag ("wall 2", pattern lines "Channel") or the UGV's L
/// ("wall 1", pattern lines "Segment").
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallKind {
    Uav,
    Ugv,
}

impl WallKind {
    pub const ALL: [WallKind; 2] = [WallKind::Uav, WallKind::Ugv];

    /// The word that starts this wall's lines in the official pattern file.
    pub fn pattern_word(self) -> &'static str {
        match self {
            WallKind::Uav => "Channel",
            WallKind::Ugv => "Segment",
        }
    }

    /// What one run of this wall is called in messages ("channel" or "segment").
    pub fn run_noun(self) -> &'static str {
        match self {
            WallKind::Uav => "channel",
            WallKind::Ugv => "segment",
        }
    }
}

impl std::fmt::Display for WallKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            WallKind::Uav => "UAV wall",
            WallKind::Ugv => "UGV wall",
        })
    }
}
