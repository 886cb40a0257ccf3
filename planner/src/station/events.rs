//! The ground station's event log: what happened, what was decided and why.

use glam::DVec3;
use serde::Serialize;

use crate::colour::Colour;
use crate::geometry::Pose2;
use crate::layout::{PileBrickId, SlotId, SpotId};
use crate::messages::{FailReason, SiteObject, TaskId};
use crate::mission::AgentId;
use crate::scheduler::{DropChoice, PickChoice};
use crate::staging::StagingId;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    pub t_secs: f64,
    pub agent: Option<AgentId>,
    pub kind: EventKind,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum EventKind {
    Discovered {
        object: SiteObject,
        pose: Pose2,
    },
    ExploreAssigned {
        task: TaskId,
        strip: usize,
    },
    PickAssigned {
        task: TaskId,
        colour: Colour,
        choice: PickChoice,
        corridor_m: Option<f64>,
    },
    PlaceAssigned {
        task: TaskId,
        colour: Colour,
        choice: DropChoice,
        corridor_m: Option<f64>,
    },
    ReturnAssigned {
        task: TaskId,
        discard: bool,
    },
    /// A UAV sent to lay the UGV-pile brick it ferries in a staging spot of the drop zone.
    StageAssigned {
        task: TaskId,
        colour: Colour,
        staging: StagingId,
    },
    /// The ferried brick lies in its staging spot, a pickup spot for the UGV.
    Staged {
        task: TaskId,
        staging: StagingId,
        spot: SpotId,
    },
    StageFailed {
        task: TaskId,
        staging: StagingId,
        reason: FailReason,
    },
    Engaged {
        task: TaskId,
    },
    Picked {
        task: TaskId,
        brick: PileBrickId,
    },
    Placed {
        task: TaskId,
        slot: SlotId,
        points: f64,
    },
    /// Laid, but seen to land `offset_m` from its drop, beyond the scoring tolerance.
    PlaceMissed {
        task: TaskId,
        slot: SlotId,
        offset_m: f64,
    },
    /// Let go over its slot, but seen after off the wall's top (`low_m` below it), or not seen:
    /// the slot is open again.
    PlaceFell {
        task: TaskId,
        slot: SlotId,
        low_m: Option<f64>,
    },
    Explored {
        task: TaskId,
    },
    PickFailed {
        task: TaskId,
        spot: SpotId,
        reason: FailReason,
        failures: u32,
    },
    SpotRested {
        spot: SpotId,
        until_secs: f64,
    },
    PlaceFailed {
        task: TaskId,
        slot: SlotId,
        reason: FailReason,
    },
    BrickDropped {
        brick: PileBrickId,
        at_m: DVec3,
    },
    BrickRecovered {
        brick: PileBrickId,
        spot: SpotId,
    },
    BricksRemoved {
        count: usize,
    },
    TaskCancelled {
        task: TaskId,
        why: String,
    },
    AgentLost {
        silent_secs: f64,
    },
    AgentReinstated,
    Collision {
        with: Option<AgentId>,
    },
    Released,
    Paused,
    Resumed,
    Reset,
    Yield {
        to: AgentId,
        in_secs: f64,
        horizontal_m: f64,
        vertical_m: f64,
    },
    YieldCleared,
    /// Bricks fell from it too often: the wall goes on without it.
    SlotGivenUp {
        slot: SlotId,
    },
    SlotUnfillable {
        slot: SlotId,
    },
    Rejected {
        why: String,
    },
    MissionFinished {
        points: f64,
    },
}

impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:8.2}s ", self.t_secs)?;
        if let Some(agent) = &self.agent {
            write!(f, "{agent}: ")?;
        }
        match &self.kind {
            EventKind::PickAssigned {
                task,
                colour,
                choice,
                corridor_m,
            } => write!(
                f,
                "{task} pick {colour} at {} (spot {:.2} + travel {:.2}, points {}){}",
                choice.spot,
                choice.spot_cost,
                choice.travel_cost,
                choice.points,
                corridor_m.map_or(String::new(), |c| format!(", corridor {c} m"))
            ),
            EventKind::PlaceAssigned {
                task,
                colour,
                choice,
                corridor_m,
            } => write!(
                f,
                "{task} place {colour} in {} (placement {:.2} + travel {:.2}){}",
                choice.slot,
                choice.placement_cost,
                choice.travel_cost,
                corridor_m.map_or(String::new(), |c| format!(", corridor {c} m"))
            ),
            EventKind::StageAssigned {
                task,
                colour,
                staging,
            } => {
                write!(f, "{task} stage {colour} in {staging} of the drop zone")
            }
            EventKind::Staged { task, staging, spot } => {
                write!(f, "{task} staged in {staging}, now {spot} for the UGV")
            }
            other => write!(f, "{other:?}"),
        }
    }
}
