//! Layout presets: which panels show and how wide, for the operator (the whole trial), for
//! debugging a controller (camera and plots large) and for watching the fleet (cards, tasks and
//! the planner). The last one chosen is saved, atomically, and restored on the next start.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    #[default]
    Operator,
    Controller,
    Fleet,
}

impl Preset {
    pub const ALL: [Preset; 3] = [Preset::Operator, Preset::Controller, Preset::Fleet];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Operator => "operator",
            Preset::Controller => "controller debugging",
            Preset::Fleet => "fleet",
        }
    }

    /// Widths of the fleet and camera panels and the event log's height; `None` hides one.
    pub fn sizes(self) -> (Option<f32>, Option<f32>, Option<f32>) {
        match self {
            Preset::Operator => (Some(280.0), Some(360.0), Some(150.0)),
            Preset::Controller => (None, Some(660.0), Some(110.0)),
            Preset::Fleet => (Some(460.0), None, Some(260.0)),
        }
    }
}

/// What is saved between runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Saved {
    pub preset: Preset,
}

/// Where the layout is kept: `$MASON_CONFIG_DIR`, else `$XDG_CONFIG_HOME/mason`, else
/// `~/.config/mason`.
pub fn default_file() -> Option<PathBuf> {
    let dir = std::env::var_os("MASON_CONFIG_DIR")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("XDG_CONFIG_HOME").map(|d| PathBuf::from(d).join("mason")))
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config/mason")))?;
    Some(dir.join("layout.json"))
}

/// The saved layout; a missing file is the default, a damaged one is reported and replaced by
/// the default (the layout is a convenience, not the user's work).
pub fn load(path: &Path) -> (Saved, Option<String>) {
    match std::fs::read_to_string(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => (Saved::default(), None),
        Err(e) => (
            Saved::default(),
            Some(format!("{}: cannot read the layout: {e}", path.display())),
        ),
        Ok(text) => match serde_json::from_str(&text) {
            Ok(s) => (s, None),
            Err(e) => (
                Saved::default(),
                Some(format!("{}: {e}; using the default layout", path.display())),
            ),
        },
    }
}

pub fn save(path: &Path, saved: &Saved) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let text = serde_json::to_string_pretty(saved)? + "\n";
    mason_planner::mission::write_atomic(path, text.as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_layout_loads_back_and_a_damaged_one_is_reported() {
        let dir = std::env::temp_dir().join(format!("mason-layout-{}", std::process::id()));
        let path = dir.join("layout.json");
        assert_eq!(load(&path), (Saved::default(), None));
        let s = Saved {
            preset: Preset::Controller,
        };
        save(&path, &s).unwrap();
        assert_eq!(load(&path), (s, None));
        std::fs::write(&path, "{ nope").unwrap();
        let (loaded, warning) = load(&path);
        assert_eq!(loaded, Saved::default());
        assert!(warning.unwrap().contains("layout.json"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
