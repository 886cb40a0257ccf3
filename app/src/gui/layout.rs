//! Dockable panels (egui_dock: drag a tab to split, stack or move it) and layout presets: for
//! the operator (the whole trial), for debugging a controller (camera and plots large) and for
//! watching the fleet (cards, tasks and the planner). The layout as left is saved, atomically,
//! when the window closes or a preset is chosen, and restored on the next start.

use std::path::{Path, PathBuf};

use egui_dock::{DockState, NodeIndex};
use serde::{Deserialize, Serialize};

/// A dockable panel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tab {
    View3d,
    Fleet,
    Events,
    Cameras,
    Editor,
    Sweep,
}

impl Tab {
    pub fn title(self) -> &'static str {
        match self {
            Tab::View3d => "3D view",
            Tab::Fleet => "Fleet and planner",
            Tab::Events => "Event log",
            Tab::Cameras => "Cameras and controller",
            Tab::Editor => "Mission editor",
            Tab::Sweep => "Sweep",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    #[default]
    Operator,
    Controller,
    Fleet,
    /// The mission editor beside the 3D view.
    Planning,
}

impl Preset {
    pub const ALL: [Preset; 4] = [
        Preset::Operator,
        Preset::Controller,
        Preset::Fleet,
        Preset::Planning,
    ];

    /// Every panel is in every preset's arrangement.
    pub fn tabs_complete(dock: &DockState<Tab>) -> bool {
        [
            Tab::View3d,
            Tab::Fleet,
            Tab::Events,
            Tab::Cameras,
            Tab::Editor,
            Tab::Sweep,
        ]
        .iter()
        .all(|t| dock.iter_all_tabs().any(|(_, x)| x == t))
    }

    pub fn name(self) -> &'static str {
        match self {
            Preset::Operator => "operator",
            Preset::Controller => "controller debugging",
            Preset::Fleet => "fleet",
            Preset::Planning => "mission planning",
        }
    }

    /// The preset's arrangement of the panels.
    pub fn dock(self) -> DockState<Tab> {
        let mut dock = DockState::new(vec![Tab::View3d]);
        let tree = dock.main_surface_mut();
        let root = NodeIndex::root();
        match self {
            Preset::Operator => {
                let [view, _] = tree.split_left(root, 0.22, vec![Tab::Fleet, Tab::Editor]);
                let [view, _] = tree.split_right(view, 0.66, vec![Tab::Cameras]);
                tree.split_below(view, 0.78, vec![Tab::Events, Tab::Sweep]);
            }
            Preset::Controller => {
                let [view, _] = tree.split_right(root, 0.42, vec![Tab::Cameras]);
                tree.split_below(view, 0.7, vec![Tab::Events, Tab::Fleet, Tab::Editor, Tab::Sweep]);
            }
            Preset::Fleet => {
                let [view, _] = tree.split_left(root, 0.4, vec![Tab::Fleet, Tab::Editor, Tab::Sweep]);
                tree.split_below(view, 0.6, vec![Tab::Events, Tab::Cameras]);
            }
            Preset::Planning => {
                let [view, _] = tree.split_left(root, 0.45, vec![Tab::Editor, Tab::Sweep]);
                tree.split_below(view, 0.72, vec![Tab::Events, Tab::Fleet, Tab::Cameras]);
            }
        }
        dock
    }
}

/// What is saved between runs: the last preset chosen and the panels as they were left.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Saved {
    pub preset: Preset,
    #[serde(default)]
    pub dock: Option<DockState<Tab>>,
}

/// Where the layout is kept: `$MASON_CONFIG_DIR`, else `$XDG_CONFIG_HOME/mason`, else
/// `~/.config/mason`.
pub fn default_file() -> Option<PathBuf> {
    let dir = std::env::var_os("MASON_CONFIG_DIR")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("XDG_CONFIG_HOME").map(|d| PathBuf::from(d).join("mason")))
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config/mason")))?;
    Some(dir.join("layout.toml"))
}

/// The saved layout; a missing file is the default, a damaged one is reported and replaced by
/// the default (the layout is a convenience, not the user's work).
pub fn load(path: &Path) -> (Saved, Option<String>) {
    load_toml(path, "the layout")
}

/// A convenience file of the window (layout, recent files) in TOML: the default when it is
/// missing, and the default with a warning naming the file when it cannot be read.
pub fn load_toml<T: Default + serde::de::DeserializeOwned>(path: &Path, what: &str) -> (T, Option<String>) {
    match std::fs::read_to_string(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => (T::default(), None),
        Err(e) => (
            T::default(),
            Some(format!("{}: cannot read {what}: {e}", path.display())),
        ),
        Ok(text) => parse_toml(&text, &path.display().to_string(), what),
    }
}

/// A convenience file's text read as `T`, or the default with a warning naming `name`.
pub fn parse_toml<T: Default + serde::de::DeserializeOwned>(
    text: &str,
    name: &str,
    what: &str,
) -> (T, Option<String>) {
    match toml::from_str(text) {
        Ok(s) => (s, None),
        Err(e) => (
            T::default(),
            Some(format!("{name}: {e}; using the default {what}")),
        ),
    }
}

/// Writes a convenience file atomically, making its directory first.
pub fn save_toml<T: Serialize>(path: &Path, value: &T) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let text = toml::to_string(value)?;
    mason_planner::mission::write_atomic(path, text.as_bytes())?;
    Ok(())
}

pub fn save(path: &Path, saved: &Saved) -> anyhow::Result<()> {
    // TOML, not JSON: egui's layout holds infinite rectangles, which JSON cannot carry.
    save_toml(path, saved)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_layout_loads_back_and_a_damaged_one_is_reported() {
        let dir = std::env::temp_dir().join(format!("mason-layout-{}", std::process::id()));
        let path = dir.join("layout.toml");
        let (fresh, warning) = load(&path);
        assert!(fresh.dock.is_none() && warning.is_none());
        let mut dock = Preset::Fleet.dock();
        // Moved by the user: a tab more in the main leaf.
        dock.push_to_focused_leaf(Tab::Events);
        let s = Saved {
            preset: Preset::Controller,
            dock: Some(dock.clone()),
        };
        save(&path, &s).unwrap();
        let (back, warning) = load(&path);
        assert!(warning.is_none(), "{warning:?}");
        assert_eq!(back.preset, Preset::Controller);
        let tabs = |d: &DockState<Tab>| d.iter_all_tabs().map(|(_, t)| *t).collect::<Vec<_>>();
        assert_eq!(tabs(&back.dock.unwrap()), tabs(&dock));
        std::fs::write(&path, "{ nope").unwrap();
        let (loaded, warning) = load(&path);
        assert!(loaded.dock.is_none() && loaded.preset == Preset::Operator);
        assert!(warning.unwrap().contains("layout.toml"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn every_preset_shows_every_panel() {
        for p in Preset::ALL {
            assert!(Preset::tabs_complete(&p.dock()), "{p:?}");
        }
    }
}
