//! The mission's `[strategy]`: how the agents work together beyond each building its own wall.
//! The rules the station follows for each strategy are in `docs/design/collaboration.md`.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::site::Zone;

/// Which collaboration the station plans.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StrategyKind {
    /// Each vehicle fetches from its own pile for its own wall: the seed's behaviour.
    #[default]
    None,
    /// UAVs with nothing better to do carry UGV-pile bricks to staging spots in the drop zone,
    /// near the UGV wall, where the UGV picks them instead of driving to its pile.
    DropZone,
}

impl StrategyKind {
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::None => "none",
            StrategyKind::DropZone => "drop-zone",
        }
    }
}

/// The `[strategy]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StrategyParams {
    pub kind: StrategyKind,
    /// The staging area of the drop zone: its staging spots run along its local x, each brick
    /// lying along its local y, as in a level of the UGV pile.
    pub drop_zone: Zone,
    /// The gap between two staged bricks side by side: room for a UAV's placement error, and
    /// for the UGV's gripper beside a brick.
    pub spot_gap_m: f64,
}

impl Default for StrategyParams {
    /// A zone on the UGV pile's side of the default UGV wall, clear of the space its arm sweeps
    /// while it lays the wall.
    fn default() -> Self {
        Self {
            kind: StrategyKind::None,
            drop_zone: Zone {
                centre_m: DVec2::new(29.5, 10.0),
                size_m: DVec2::new(3.0, 2.4),
                yaw_deg: 0.0,
            },
            spot_gap_m: 0.2,
        }
    }
}
