//! The mission file: one serde data model for a whole trial, stored as TOML with a
//! `format_version`. Every field has the default of `docs/reference/challenge.md` and
//! `docs/reference/vehicles.md`, so a
//! mission file only needs what differs; the default MBZIRC 2020 mission is embedded.

mod overrides;
mod params;
mod site;
mod strategy;
mod vehicles;

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::Path;

use glam::DVec2;
use serde::{Deserialize, Serialize};

pub use overrides::{Override, OverrideError};
pub use params::{
    CameraNoise, Corridors, ExplorationParams, PlannerParams, Rules, ScoringKind, ScoringRule,
    SeparationParams, SimulationParams, UnladenRule,
};
pub use site::{
    Arena, BrickType, BrickTypes, PileBlock, PileRow, Plate, UavPile, UavWall, UgvPile, UgvWall, WallChannel,
    WallSegment, Zone,
};
pub use strategy::{StrategyKind, StrategyParams};
pub use vehicles::{
    AgentId, ArmModel, Camera, DhRow, FrontPdGains, GRAVITY_MPS2, MountLink, PdGains, Pid, Rotor, Spin,
    UavGains, UavLimits, UavModel, UgvLimits, UgvModel, Vehicle, VehicleModel, VisionPdGains, heavy_lift,
    husky_ur5, iris, ur5_dh,
};

use crate::colour::WallKind;
use crate::pattern::{Pattern, PatternSpec, WallSpec};

/// The mission format this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// The default MBZIRC 2020 Challenge 2 mission, as shipped in `assets/missions/`.
pub const DEFAULT_MISSION_TOML: &str = include_str!("../../../assets/missions/mbzirc2020.toml");

/// The name error messages give the embedded default mission.
pub const DEFAULT_MISSION_NAME: &str = "<embedded mbzirc2020.toml>";

/// A whole trial: site, pattern, vehicles, corridors, rules, planner parameters and run seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    pub format_version: u32,
    #[serde(default)]
    pub name: String,
    /// Seeds the run's one generator (noise, faults, generated patterns).
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub arena: Arena,
    #[serde(default)]
    pub bricks: BrickTypes,
    #[serde(default)]
    pub uav_pile: UavPile,
    #[serde(default)]
    pub ugv_pile: UgvPile,
    #[serde(default)]
    pub uav_wall: UavWall,
    #[serde(default)]
    pub ugv_wall: UgvWall,
    /// The official pattern lines ("Channel 1, Layer 1: ..."); `--pattern FILE` replaces them.
    #[serde(default)]
    pub pattern: Pattern,
    #[serde(default)]
    pub corridors: Corridors,
    #[serde(default)]
    pub rules: Rules,
    #[serde(default)]
    pub planner: PlannerParams,
    #[serde(default)]
    pub simulation: SimulationParams,
    /// How the agents collaborate.
    #[serde(default)]
    pub strategy: StrategyParams,
    /// Vehicle models by preset name.
    #[serde(default = "default_presets")]
    pub presets: BTreeMap<String, VehicleModel>,
    /// The roster, by agent id.
    #[serde(default = "default_vehicles")]
    pub vehicles: BTreeMap<AgentId, Vehicle>,
}

/// A mission file that could not be read, located to the line and column or the field.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    #[error("{file}: cannot read the mission: {source}")]
    Read { file: String, source: std::io::Error },
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}: format_version {found} is not supported, expected {FORMAT_VERSION}")]
    Version { file: String, found: i64 },
    #[error("{file}: cannot save the mission: {source}")]
    Write { file: String, source: std::io::Error },
    #[error("cannot write the mission as TOML: {0}")]
    Serialize(#[from] toml::ser::Error),
}

fn default_presets() -> BTreeMap<String, VehicleModel> {
    BTreeMap::from([
        ("heavy-lift".to_string(), VehicleModel::Uav(heavy_lift())),
        ("iris".to_string(), VehicleModel::Uav(iris())),
        ("husky-ur5".to_string(), VehicleModel::Ugv(husky_ur5())),
    ])
}

fn default_vehicles() -> BTreeMap<AgentId, Vehicle> {
    let vehicle = |preset: &str, x, y| Vehicle {
        preset: preset.into(),
        start_m: DVec2::new(x, y),
        start_yaw_deg: 90.0,
    };
    BTreeMap::from([
        (AgentId::new("uav1"), vehicle("heavy-lift", 21.0, 4.0)),
        (AgentId::new("uav2"), vehicle("heavy-lift", 24.0, 4.0)),
        (AgentId::new("uav3"), vehicle("heavy-lift", 27.0, 4.0)),
        (AgentId::new("ugv1"), vehicle("husky-ur5", 25.0, 2.0)),
    ])
}

impl Default for Mission {
    /// The MBZIRC 2020 defaults, with a pattern from the organisers' generator at seed 2020.
    fn default() -> Self {
        let mut mission = Mission {
            format_version: FORMAT_VERSION,
            name: "MBZIRC 2020 Challenge 2".into(),
            seed: 2020,
            arena: Arena::default(),
            bricks: BrickTypes::default(),
            uav_pile: UavPile::default(),
            ugv_pile: UgvPile::default(),
            uav_wall: UavWall::default(),
            ugv_wall: UgvWall::default(),
            pattern: Pattern::default(),
            corridors: Corridors::default(),
            rules: Rules::default(),
            planner: PlannerParams::default(),
            simulation: SimulationParams::default(),
            strategy: StrategyParams::default(),
            presets: default_presets(),
            vehicles: default_vehicles(),
        };
        mission.pattern = Pattern::generate(mission.seed, &mission.pattern_spec());
        mission
    }
}

impl Mission {
    /// The embedded default mission.
    pub fn embedded_default() -> Result<Mission, MissionError> {
        Mission::from_toml(DEFAULT_MISSION_TOML, DEFAULT_MISSION_NAME)
    }

    /// Parses a mission; `file` names the source in error messages.
    pub fn from_toml(text: &str, file: &str) -> Result<Mission, MissionError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| parse_error(text, file, &e))?;
        match table.get("format_version") {
            Some(toml::Value::Integer(v)) if *v == i64::from(FORMAT_VERSION) => {}
            Some(toml::Value::Integer(v)) => {
                return Err(MissionError::Version {
                    file: file.into(),
                    found: *v,
                });
            }
            Some(_) => {
                return Err(MissionError::Parse {
                    file: file.into(),
                    line: 1,
                    column: 1,
                    message: format!("format_version must be an integer, expected {FORMAT_VERSION}"),
                });
            }
            None => {
                return Err(MissionError::Parse {
                    file: file.into(),
                    line: 1,
                    column: 1,
                    message: format!("missing format_version, expected `format_version = {FORMAT_VERSION}`"),
                });
            }
        }
        toml::from_str(text).map_err(|e| parse_error(text, file, &e))
    }

    /// Reads a mission file.
    pub fn load(path: &Path) -> Result<Mission, MissionError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| MissionError::Read {
            file: file.clone(),
            source,
        })?;
        Mission::from_toml(&text, &file)
    }

    /// The mission as TOML: inline arrays for vectors, one pattern line per row.
    pub fn to_toml(&self) -> Result<String, MissionError> {
        let text = toml::to_string(self)?;
        // Pattern lines hold only letters, digits, spaces, commas and colons, so they need no
        // escaping; one per row reads like the official file.
        let mut pattern = String::from("pattern = [\n");
        for line in &self.pattern.lines {
            pattern.push_str(&format!("    \"{line}\",\n"));
        }
        pattern.push(']');
        Ok(text
            .lines()
            .map(|l| {
                if l.starts_with("pattern = [") {
                    pattern.as_str()
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n")
    }

    /// Saves atomically: the file is written beside the target, flushed, then renamed over it,
    /// so a crash never leaves a half-written mission.
    pub fn save(&self, path: &Path) -> Result<(), MissionError> {
        let text = self.to_toml()?;
        write_atomic(path, text.as_bytes()).map_err(|source| MissionError::Write {
            file: path.display().to_string(),
            source,
        })
    }

    /// What the organisers' generator needs to draw a pattern for these walls.
    pub fn pattern_spec(&self) -> PatternSpec {
        PatternSpec {
            walls: vec![
                WallSpec {
                    wall: WallKind::Uav,
                    runs: self.uav_wall.channels.len() as u32,
                    layers: self.uav_wall.layers,
                    orange_run: self.uav_wall.orange_channel,
                    orange_per_layer: self.rules.orange_per_layer,
                    layer_recipe: self.rules.layer_recipe.clone(),
                },
                WallSpec {
                    wall: WallKind::Ugv,
                    runs: self.ugv_wall.segments.len() as u32,
                    layers: self.ugv_wall.layers,
                    orange_run: self.ugv_wall.orange_segment,
                    orange_per_layer: self.rules.orange_per_layer,
                    layer_recipe: self.rules.layer_recipe.clone(),
                },
            ],
        }
    }

    /// The model of an agent, if its preset exists.
    pub fn model(&self, agent: &AgentId) -> Option<&VehicleModel> {
        self.vehicles.get(agent).and_then(|v| self.presets.get(&v.preset))
    }

    /// Number of runs (channels or segments) and layers of a wall.
    pub fn wall_shape(&self, wall: WallKind) -> (u32, u32) {
        match wall {
            WallKind::Uav => (self.uav_wall.channels.len() as u32, self.uav_wall.layers),
            WallKind::Ugv => (self.ugv_wall.segments.len() as u32, self.ugv_wall.layers),
        }
    }

    /// The 1-based run reserved for orange on a wall.
    pub fn orange_run(&self, wall: WallKind) -> u32 {
        match wall {
            WallKind::Uav => self.uav_wall.orange_channel,
            WallKind::Ugv => self.ugv_wall.orange_segment,
        }
    }
}

fn parse_error(text: &str, file: &str, err: &toml::de::Error) -> MissionError {
    let start = err.span().map_or(0, |span| span.start);
    let message = err.message().trim().to_string();
    // toml points at the whole pattern array; point at the offending word of the line instead.
    if let Some((offset, message)) = locate_pattern_error(text, start, &message) {
        let (line, column) = line_column(text, offset);
        return MissionError::Parse {
            file: file.into(),
            line,
            column,
            message,
        };
    }
    let (line, column) = line_column(text, start);
    MissionError::Parse {
        file: file.into(),
        line,
        column,
        message,
    }
}

/// For an error raised by a pattern line (`pattern line "TEXT", column N: MESSAGE`), the byte
/// offset of the offending word in the mission text and the bare message.
fn locate_pattern_error(text: &str, from: usize, message: &str) -> Option<(usize, String)> {
    let rest = message.strip_prefix(crate::pattern::MISSION_LINE_ERROR_PREFIX)?;
    let (line_text, rest) = rest.split_once("\", column ")?;
    let (column, bare) = rest.split_once(": ")?;
    let column: usize = column.parse().ok()?;
    let quoted = format!("\"{line_text}\"");
    let at = from + text.get(from..)?.find(&quoted)?;
    let in_line: usize = line_text
        .chars()
        .take(column.saturating_sub(1))
        .map(char::len_utf8)
        .sum();
    Some((
        at + 1 + in_line,
        format!("{bare} (in pattern line \"{line_text}\")"),
    ))
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[line_start..offset].chars().count() + 1)
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map_or("mission".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::colour::Colour;

    #[test]
    fn embedded_default_is_the_built_in_default() {
        if std::env::var_os("UPDATE_ASSETS").is_some() {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/missions/mbzirc2020.toml");
            let header = "# The default MBZIRC 2020 Challenge 2 mission, embedded in Mason.\n\
                          # Regenerate with `UPDATE_ASSETS=1 cargo test -p mason-planner embedded_default`.\n";
            let text = format!("{header}{}", Mission::default().to_toml().unwrap());
            std::fs::write(path, text).unwrap();
            return;
        }
        let embedded = Mission::embedded_default().unwrap();
        assert_eq!(embedded, Mission::default());
    }

    #[test]
    fn default_mission_round_trips_through_toml() {
        let mission = Mission::default();
        let text = mission.to_toml().unwrap();
        let back = Mission::from_toml(&text, "m.toml").unwrap();
        assert_eq!(back, mission);
        assert_eq!(back.to_toml().unwrap(), text);
    }

    #[test]
    fn defaults_follow_the_challenge() {
        let m = Mission::default();
        assert_eq!(m.uav_pile.count(Colour::Red), 24);
        assert_eq!(m.uav_pile.count(Colour::Green), 12);
        assert_eq!(m.uav_pile.count(Colour::Blue), 6);
        assert_eq!(m.uav_pile.count(Colour::Orange), 4);
        assert_eq!(m.pattern.lines.len(), 18);
        assert_eq!(m.bricks.orange.plates.len(), 3);
        assert_eq!(m.vehicles.len(), 4);
        let VehicleModel::Uav(heavy) = &m.presets["heavy-lift"] else {
            panic!("heavy-lift is a UAV");
        };
        assert!((heavy.max_thrust_n() - 90.0).abs() < 1e-9);
        let VehicleModel::Uav(iris) = &m.presets["iris"] else {
            panic!("iris is a UAV");
        };
        assert!((iris.max_thrust_n() - 28.27).abs() < 0.01);
    }

    #[test]
    fn a_minimal_file_takes_every_default() {
        let m = Mission::from_toml("format_version = 1\n", "m.toml").unwrap();
        assert_eq!(m.arena, Arena::default());
        assert!(m.pattern.lines.is_empty());
        assert_eq!(m.vehicles.len(), 4);
    }

    #[test]
    fn a_wrong_type_is_located_to_its_line_and_column() {
        let text = "format_version = 1\n[arena]\nsize_m = [50.0, \"forty\", 20.0]\n";
        let err = Mission::from_toml(text, "m.toml").unwrap_err().to_string();
        assert!(err.starts_with("m.toml:3:"), "{err}");
        assert!(err.contains("f64") || err.contains("float"), "{err}");
    }

    #[test]
    fn an_unknown_field_is_named() {
        let text = "format_version = 1\n[uav_pile]\npartitons = 3\n";
        let err = Mission::from_toml(text, "m.toml").unwrap_err().to_string();
        assert!(err.starts_with("m.toml:3:1:"), "{err}");
        assert!(err.contains("partitons"), "{err}");
    }

    #[test]
    fn a_bad_pattern_line_inside_a_mission_is_located() {
        let text = "format_version = 1\npattern = [\n  \"Channel 1, Layer 1: RED\",\n  \"Channel 2, Layer 1: PURPLE\",\n]\n";
        let err = Mission::from_toml(text, "m.toml").unwrap_err().to_string();
        assert!(err.starts_with("m.toml:4:24:"), "{err}");
        assert!(err.contains("unknown colour \"PURPLE\""), "{err}");
    }

    #[test]
    fn version_is_checked_first() {
        let err = Mission::from_toml("format_version = 7\n", "m.toml")
            .unwrap_err()
            .to_string();
        assert_eq!(err, "m.toml: format_version 7 is not supported, expected 1");
        let err = Mission::from_toml("name = \"x\"\n", "m.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("missing format_version"), "{err}");
    }

    #[test]
    fn save_is_atomic_and_loads_back() {
        let dir = std::env::temp_dir().join(format!("mason-save-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.toml");
        let mission = Mission::default();
        mission.save(&path).unwrap();
        assert_eq!(Mission::load(&path).unwrap(), mission);
        let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(Result::ok).collect();
        assert_eq!(leftovers.len(), 1, "no temporary file is left behind");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
