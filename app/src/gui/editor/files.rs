//! The editor's files: missions opened and saved (atomically), pattern files imported and
//! exported in the official format, and the recent-files list kept beside the layout.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use mason_planner::mission::write_atomic;
use mason_planner::{Mission, Pattern};
use serde::{Deserialize, Serialize};

/// Files kept in the recent list.
pub const RECENT_MAX: usize = 10;

/// Recently opened or saved missions, newest first.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Recent {
    pub files: Vec<PathBuf>,
}

impl Recent {
    /// The list in `path`; a missing file is an empty list, a damaged one is reported (the list
    /// is a convenience, not the user's work).
    pub fn load(path: &Path) -> (Recent, Option<String>) {
        crate::gui::layout::load_toml(path, "recent files")
    }

    /// Puts `file` first, once.
    pub fn add(&mut self, file: &Path) {
        let file = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
        self.files.retain(|f| *f != file);
        self.files.insert(0, file);
        self.files.truncate(RECENT_MAX);
    }

    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        crate::gui::layout::save_toml(path, self)
            .with_context(|| format!("{}: cannot save the recent files", path.display()))
    }
}

/// The recent-files list beside a layout file.
pub fn recent_file(layout_file: &Path) -> PathBuf {
    layout_file.with_file_name("recent.toml")
}

/// Reads a mission for editing. Validation problems are the editor's to show, so only a file
/// that cannot be read or parsed is an error (located to its line and column).
pub fn open_mission(path: &Path) -> anyhow::Result<Mission> {
    Ok(Mission::load(path)?)
}

/// Reads an official pattern file.
pub fn import_pattern(path: &Path) -> anyhow::Result<Pattern> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("{name}: cannot read the pattern"))?;
    Ok(Pattern::parse(&text, &name)?)
}

/// Writes the pattern in the official format, atomically.
pub fn export_pattern(pattern: &Pattern, path: &Path) -> anyhow::Result<()> {
    write_atomic(path, pattern.to_text().as_bytes())
        .with_context(|| format!("{}: cannot write the pattern", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recent_files_are_newest_first_once_and_bounded() {
        let dir = std::env::temp_dir().join(format!("mason-recent-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("recent.toml");
        let mut r = Recent::default();
        for k in 0..12 {
            r.add(&dir.join(format!("m{k}.toml")));
        }
        r.add(&dir.join("m5.toml"));
        assert_eq!(r.files.len(), RECENT_MAX);
        assert!(r.files[0].ends_with("m5.toml"));
        assert_eq!(r.files.iter().filter(|f| f.ends_with("m5.toml")).count(), 1);
        r.save(&path).unwrap();
        assert_eq!(Recent::load(&path).0, r);
        std::fs::write(&path, "files = 3").unwrap();
        let (empty, warning) = Recent::load(&path);
        assert!(empty.files.is_empty() && warning.unwrap().contains("recent.toml"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
