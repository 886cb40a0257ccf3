//! The as-built walls scored against the pattern, with the mission's points and scoring rule,
//! and every laid brick's position and yaw error against its slot.

use std::collections::BTreeMap;

use mason_planner::colour::{Colour, WallKind};
use mason_planner::geometry::wrap_angle;
use mason_planner::layout::SlotId;
use mason_planner::mission::ScoringKind;
use serde::{Deserialize, Serialize};

use crate::bricks::{BrickId, BrickState, brick_yaw};
use crate::world::World;

/// One slot of the pattern and what was laid in it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlotScore {
    pub slot: SlotId,
    pub wall: WallKind,
    pub run: u32,
    pub layer: u32,
    pub index: u32,
    pub expected: Colour,
    pub brick: Option<BrickId>,
    pub colour: Option<Colour>,
    pub position_error_m: Option<f64>,
    /// Modulo 180 degrees: a brick is symmetric end for end.
    pub yaw_error_deg: Option<f64>,
    pub points: f64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct WallScore {
    pub placed: usize,
    pub expected: usize,
    pub points: f64,
    pub max_points: f64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    pub bricks: usize,
    pub mean_position_m: f64,
    pub max_position_m: f64,
    pub mean_yaw_deg: f64,
    pub max_yaw_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    pub points: f64,
    pub max_points: f64,
    pub uav_wall: WallScore,
    pub ugv_wall: WallScore,
    pub errors: ErrorStats,
    pub slots: Vec<SlotScore>,
}

/// Scores the walls as they stand in `world`.
pub fn score(world: &World) -> Score {
    let mission = world.mission();
    let layout = world.layout();
    let placed: BTreeMap<SlotId, BrickId> = world
        .bricks()
        .iter()
        .filter_map(|b| match b.state {
            BrickState::Placed { slot } => Some((slot, b.id)),
            _ => None,
        })
        .collect();
    let mut slots: Vec<SlotScore> = layout
        .slots
        .iter()
        .map(|s| {
            let brick = placed.get(&s.id).copied();
            let (colour, pos, yaw) = match brick {
                Some(id) => {
                    let f = world.brick_frame(id);
                    let dyaw = wrap_angle(2.0 * (brick_yaw(&f) - s.pose.yaw_rad)) / 2.0;
                    (
                        Some(world.bricks()[id.0 as usize].colour),
                        Some(f.p_m.distance(s.pose.p_m)),
                        Some(dyaw.abs().to_degrees()),
                    )
                }
                None => (None, None, None),
            };
            SlotScore {
                slot: s.id,
                wall: s.wall,
                run: s.run,
                layer: s.layer,
                index: s.index,
                expected: s.colour,
                brick,
                colour,
                position_error_m: pos,
                yaw_error_deg: yaw,
                points: 0.0,
            }
        })
        .collect();
    match mission.rules.scoring.kind {
        ScoringKind::SlotAndColour => {
            for s in &mut slots {
                if s.colour == Some(s.expected) {
                    s.points = mission.bricks.get(s.expected).points(s.wall);
                }
            }
        }
        ScoringKind::ColourInLayer => {
            // Within a run's layer, each laid brick of a wanted colour fills one wanted place of
            // that colour, wherever it lies in the layer.
            let mut groups: BTreeMap<(WallKind, u32, u32), Vec<usize>> = BTreeMap::new();
            for (i, s) in slots.iter().enumerate() {
                groups.entry((s.wall, s.run, s.layer)).or_default().push(i);
            }
            for members in groups.values() {
                let mut laid: Vec<Colour> = members.iter().filter_map(|i| slots[*i].colour).collect();
                for i in members {
                    let want = slots[*i].expected;
                    if let Some(k) = laid.iter().position(|c| *c == want) {
                        laid.remove(k);
                        slots[*i].points = mission.bricks.get(want).points(slots[*i].wall);
                    }
                }
            }
        }
    }
    let wall = |w: WallKind| {
        let of: Vec<&SlotScore> = slots.iter().filter(|s| s.wall == w).collect();
        WallScore {
            placed: of.iter().filter(|s| s.brick.is_some()).count(),
            expected: of.len(),
            points: of.iter().map(|s| s.points).sum(),
            max_points: of.iter().map(|s| mission.bricks.get(s.expected).points(w)).sum(),
        }
    };
    let (uav_wall, ugv_wall) = (wall(WallKind::Uav), wall(WallKind::Ugv));
    let pos: Vec<f64> = slots.iter().filter_map(|s| s.position_error_m).collect();
    let yaw: Vec<f64> = slots.iter().filter_map(|s| s.yaw_error_deg).collect();
    let mean = |v: &[f64]| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    Score {
        points: uav_wall.points + ugv_wall.points,
        max_points: uav_wall.max_points + ugv_wall.max_points,
        uav_wall,
        ugv_wall,
        errors: ErrorStats {
            bricks: pos.len(),
            mean_position_m: mean(&pos),
            max_position_m: max(&pos),
            mean_yaw_deg: mean(&yaw),
            max_yaw_deg: max(&yaw),
        },
        slots,
    }
}
