//! The messages between the ground station and the vehicles: the only coupling between the
//! planner and whatever flies or drives (the sim, or real vehicles behind a bridge).

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::colour::{Colour, WallKind};
use crate::geometry::{Pose2, Pose3};
use crate::layout::{PileBrickId, SlotId, SpotId};
use crate::mission::AgentId;
use crate::staging::StagingId;

/// Identifies a task for its whole life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct TaskId(pub u64);

impl std::fmt::Display for TaskId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "task {}", self.0)
    }
}

/// Something exploration finds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SiteObject {
    UavPile,
    UgvPile,
    UavWall,
    UgvWall,
}

impl SiteObject {
    /// The pile and the wall a vehicle building `wall` needs to know.
    pub fn needed_by(wall: WallKind) -> [SiteObject; 2] {
        match wall {
            WallKind::Uav => [SiteObject::UavPile, SiteObject::UavWall],
            WallKind::Ugv => [SiteObject::UgvPile, SiteObject::UgvWall],
        }
    }
}

/// How a place is to be aligned: on the empty channel, or on the edge of the brick laid before.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlaceReference {
    Channel,
    LastBrick { slot: SlotId },
}

/// What a task asks of a vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum TaskKind {
    /// Sweep a region with the down camera and report what is found.
    Explore { waypoints_m: Vec<DVec3> },
    /// Pick the brick at `pose` from `spot` (onto the gripper, or onto the deck of a UGV).
    Pick {
        spot: SpotId,
        brick: PileBrickId,
        colour: Colour,
        pose: Pose3,
        /// Transit altitude for a UAV.
        corridor_m: Option<f64>,
    },
    /// Lay a carried brick of `colour` in `slot`.
    Place {
        slot: SlotId,
        colour: Colour,
        pose: Pose3,
        reference: PlaceReference,
        corridor_m: Option<f64>,
    },
    /// Lay a carried brick of `colour` on the ground at `pose`, in the drop zone's `staging`
    /// spot, for another agent to pick.
    Stage {
        staging: StagingId,
        colour: Colour,
        pose: Pose3,
        corridor_m: Option<f64>,
    },
    /// Fly or drive home; with `discard`, leave the carried bricks there (nothing wants them).
    ReturnHome {
        position_m: DVec2,
        corridor_m: Option<f64>,
        discard: bool,
    },
}

impl TaskKind {
    pub fn name(&self) -> &'static str {
        match self {
            TaskKind::Explore { .. } => "explore",
            TaskKind::Pick { .. } => "pick",
            TaskKind::Place { .. } => "place",
            TaskKind::Stage { .. } => "stage",
            TaskKind::ReturnHome { .. } => "return-home",
        }
    }

    pub fn corridor_m(&self) -> Option<f64> {
        match self {
            TaskKind::Pick { corridor_m, .. }
            | TaskKind::Place { corridor_m, .. }
            | TaskKind::Stage { corridor_m, .. }
            | TaskKind::ReturnHome { corridor_m, .. } => *corridor_m,
            TaskKind::Explore { waypoints_m } => waypoints_m.first().map(|p| p.z),
        }
    }
}

/// Why a vehicle gave a task up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum FailReason {
    /// The magnet did not hold the brick; the brick is still in the pile.
    AttachFailed,
    /// The brick was not where it was expected (spot empty, not seen).
    NotFound,
    /// The brick slipped during the place; where it fell, and whether it can be picked again.
    /// `in_slot`: it came to rest where its slot is but not lying in it (propped on the
    /// channel's edge or on the brick below), where nothing more can be laid.
    BrickSlipped {
        dropped_at_m: DVec3,
        intact: bool,
        #[serde(default)]
        in_slot: bool,
    },
    /// The channel or edge was not found, or alignment timed out; the brick is still carried.
    PlaceAborted,
    /// The vehicle's own time-out or abort.
    Aborted,
}

/// What a vehicle reports of a task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum ReportedStatus {
    Engaged,
    /// Done. For a place, the brick was let go over its slot and nobody looked where it went.
    Completed,
    /// A place is done, and the vehicle looked at the brick it let go. The look rides on the
    /// final status, which the vehicle repeats until the station confirms it, so it cannot be
    /// lost on its own.
    Laid {
        look: PlaceLook,
    },
    Failed(FailReason),
}

/// What the look just after a place found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "seen", rename_all = "kebab-case")]
pub enum PlaceLook {
    /// On top of the wall, its nearest plate `offset_m` from where it was dropped: in plan, and
    /// in height too where the vehicle saw it higher than it could be wrong by.
    OnWall { offset_m: f64 },
    /// Off the wall's top: not in view (`low_m` none), or seen `low_m` lower than its top should
    /// be, by more than the vehicle's own height could be wrong.
    Fell { low_m: Option<f64> },
}

/// A vehicle's state report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    pub position_m: DVec3,
    pub velocity_mps: DVec3,
    pub yaw_rad: f64,
    /// Colours of the bricks on the gripper or the deck, as the vehicle believes.
    pub carrying: Vec<Colour>,
    /// Holding still on a Hold or Yield from the station. The station compares it with what
    /// it asked for and repeats the command when they differ (a command can be lost).
    #[serde(default)]
    pub stopped: bool,
}

/// Vehicle to ground station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum ToStation {
    Heartbeat {
        agent: AgentId,
    },
    Telemetry {
        agent: AgentId,
        telemetry: Telemetry,
    },
    /// A free vehicle asks for work.
    TaskQuery {
        agent: AgentId,
    },
    TaskStatus {
        agent: AgentId,
        task: TaskId,
        status: ReportedStatus,
    },
    /// Exploration found an object at `pose`.
    Discovery {
        agent: AgentId,
        object: SiteObject,
        pose: Pose2,
    },
    /// The vehicle touched another vehicle (or something) at `position_m`.
    Collision {
        agent: AgentId,
        other: Option<AgentId>,
        position_m: DVec3,
    },
}

impl ToStation {
    pub fn agent(&self) -> &AgentId {
        match self {
            ToStation::Heartbeat { agent }
            | ToStation::Telemetry { agent, .. }
            | ToStation::TaskQuery { agent }
            | ToStation::TaskStatus { agent, .. }
            | ToStation::Discovery { agent, .. }
            | ToStation::Collision { agent, .. } => agent,
        }
    }
}

/// Why a vehicle is told to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HoldReason {
    OperatorPause,
    Collision,
}

/// Commands that are not tasks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "kebab-case")]
pub enum Command {
    /// Stop and hover (or stand) where you are, keeping the task.
    Hold { reason: HoldReason },
    /// Stop until told to resume: `to` has the right of way. With `hold_at_m`, stop there
    /// instead of where you are: a point out of the way of the agents passing.
    Yield {
        to: AgentId,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        hold_at_m: Option<DVec3>,
    },
    /// Carry on with the current task.
    Resume,
    /// Abandon the task, go back to the start pose (the trial's reset); carried bricks are removed.
    Reset { home_m: DVec2 },
    /// The task was taken back.
    Cancel { task: TaskId },
}

/// Ground station to vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum ToVehicle {
    Assign {
        task: TaskId,
        kind: TaskKind,
    },
    /// Answer to a task query when there is nothing to do yet.
    NoTask {
        reason: String,
        retry_after_secs: f64,
    },
    Command(Command),
    /// The station is there: sent to every vehicle each [`STATION_HEARTBEAT_SECS`]. A vehicle
    /// that hears nothing from the station for the heartbeat time-out holds where it is (its
    /// lost-link failsafe), which is where the station, having lost it, keeps it clear of.
    Heartbeat,
}

/// How often the station tells every vehicle it is there.
pub const STATION_HEARTBEAT_SECS: f64 = 1.0;

/// A message on its way to one vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    pub to: AgentId,
    pub message: ToVehicle,
}

/// What the operator at the ground station can do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "kebab-case")]
pub enum OperatorCommand {
    Pause,
    Resume,
    /// The trial's reset: vehicles back to the start, placed bricks and points kept.
    Reset,
    /// Release an agent held after a collision.
    Release {
        agent: AgentId,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip_through_serde() {
        let msgs = vec![
            ToStation::TaskStatus {
                agent: AgentId::new("uav1"),
                task: TaskId(3),
                status: ReportedStatus::Failed(FailReason::BrickSlipped {
                    dropped_at_m: DVec3::new(1.0, 2.0, 0.1),
                    intact: true,
                    in_slot: false,
                }),
            },
            ToStation::TaskStatus {
                agent: AgentId::new("ugv1"),
                task: TaskId(4),
                status: ReportedStatus::Laid {
                    look: PlaceLook::OnWall { offset_m: 0.02 },
                },
            },
            ToStation::TaskStatus {
                agent: AgentId::new("uav3"),
                task: TaskId(5),
                status: ReportedStatus::Laid {
                    look: PlaceLook::Fell { low_m: Some(0.2) },
                },
            },
            ToStation::Discovery {
                agent: AgentId::new("uav2"),
                object: SiteObject::UgvWall,
                pose: Pose2::new(DVec2::new(3.0, 4.0), 0.5),
            },
        ];
        for m in msgs {
            let text = round_trip(&m);
            assert!(text.contains(&m.agent().0));
        }
    }

    /// The planner has no JSON dependency; TOML round-trips a wrapped message just as well.
    fn round_trip(m: &ToStation) -> String {
        #[derive(Serialize, Deserialize, PartialEq, Debug)]
        struct Wrap {
            m: ToStation,
        }
        let text = toml::to_string(&Wrap { m: m.clone() }).unwrap();
        let back: Wrap = toml::from_str(&text).unwrap();
        assert_eq!(&back.m, m);
        text
    }
}
