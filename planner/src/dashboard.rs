//! The dashboard: the ground station's database of pickup spots (pose, status, brick type,
//! points) and placement slots (pose, status, layer), and of where every brick is believed to be.
//! It is changed only through agent reports, by the station.

use std::collections::BTreeMap;

use glam::DVec3;
use serde::Serialize;

use crate::colour::{Colour, WallKind};
use crate::geometry::{Pose2, Pose3};
use crate::layout::{Layout, PileBrickId, Slot, SlotId, Spot, SpotId};
use crate::messages::{SiteObject, TaskId};
use crate::mission::{AgentId, Mission};
use crate::staging::{StagingId, StagingSpot};

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum SpotStatus {
    Available,
    /// Too many failed picks: left alone until then.
    Rested {
        until_secs: f64,
    },
    Empty,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpotRecord {
    #[serde(skip)]
    pub spot: Spot,
    pub id: SpotId,
    pub colour: Colour,
    pub pose: Pose3,
    pub status: SpotStatus,
    /// Bricks still there, next to pick first.
    pub remaining: Vec<PileBrickId>,
    /// Failed picks since the last success.
    pub failures: u32,
    /// Points a brick from here gains on its wall.
    pub points: f64,
    /// A spot made for one brick outside a pile: dropped and found intact, or staged.
    pub recovered: bool,
    /// The drop zone's staging spot this spot was made for, when a brick was staged there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub staging: Option<StagingId>,
}

/// What a staging spot of the drop zone holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum StagingStatus {
    Free,
    /// A UAV is on its way to lay a brick there.
    Reserved {
        task: TaskId,
    },
    /// A brick lies there, to be picked from `spot`.
    Holding {
        spot: SpotId,
    },
    /// A pick from it found nothing where the brick should be: what lies there is unknown, so
    /// nothing more is laid there.
    Closed,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StagingRecord {
    pub id: StagingId,
    #[serde(skip)]
    pub spot: StagingSpot,
    pub status: StagingStatus,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum SlotStatus {
    Open,
    Reserved {
        agent: AgentId,
        task: TaskId,
    },
    Completed {
        at_secs: f64,
        by: AgentId,
        /// The vehicle saw the brick land this far from where it dropped it, more than the
        /// scoring tolerance: laid, but not where it belongs (it earns nothing, and the layer
        /// goes on without it).
        missed_by_m: Option<f64>,
    },
    /// No brick of its colour is left for it (or for a slot it rests on).
    Unfillable,
    /// The bricks let go over it fell off the wall [`FALLS_BEFORE_GIVING_UP`] times: the wall
    /// goes on without it, as it would past a brick laid out of place.
    GivenUp,
}

/// Falls from one slot after which the station gives it up: every fall costs a brick of its
/// colour, and the slots after it in its layer wait for it.
pub const FALLS_BEFORE_GIVING_UP: u32 = 2;
/// Places given up over one slot after which the station gives it up: the vehicle keeps the
/// brick, but each try costs it the drive there and back, and the slots after it wait.
pub const ABORTS_BEFORE_GIVING_UP: u32 = 2;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlotRecord {
    #[serde(skip)]
    pub slot: Slot,
    pub id: SlotId,
    pub wall: WallKind,
    pub run: u32,
    pub layer: u32,
    pub colour: Colour,
    pub pose: Pose3,
    pub status: SlotStatus,
    /// Bricks let go over it that were seen to fall off the wall.
    pub falls: u32,
    /// Places over it that the vehicle gave up before letting go ([`crate::messages::FailReason::PlaceAborted`]:
    /// out of its arm's reach from where it stood).
    pub aborts: u32,
}

/// Where a brick is, as far as the ground station knows.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "state", rename_all = "kebab-case")]
pub enum BrickState {
    InPile {
        spot: SpotId,
    },
    /// Assigned to an agent's pick, still in the pile.
    Picking {
        agent: AgentId,
        spot: SpotId,
    },
    Carried {
        agent: AgentId,
    },
    Placed {
        slot: SlotId,
    },
    Dropped {
        at_m: DVec3,
    },
    /// Taken out of play (a reset removes carried bricks, a discard leaves them at home).
    Removed,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BrickRecord {
    pub colour: Colour,
    pub state: BrickState,
}

#[derive(Debug, Clone, Serialize)]
pub struct Dashboard {
    pub spots: Vec<SpotRecord>,
    pub slots: Vec<SlotRecord>,
    pub bricks: Vec<BrickRecord>,
    /// The drop zone's staging spots.
    pub staging: Vec<StagingRecord>,
    /// Runs being placed on, and by whom (channel blocking).
    pub blocked: BTreeMap<(WallKind, u32), AgentId>,
    /// What exploration has found.
    pub known: BTreeMap<SiteObject, Pose2>,
    pub points: f64,
    pub max_points: f64,
}

impl Dashboard {
    pub fn new(mission: &Mission, layout: &Layout) -> Dashboard {
        let spots = layout
            .spots
            .iter()
            .map(|spot| SpotRecord {
                spot: spot.clone(),
                id: spot.id,
                colour: spot.colour,
                pose: spot.pose,
                status: if spot.bricks.is_empty() {
                    SpotStatus::Empty
                } else {
                    SpotStatus::Available
                },
                remaining: spot.bricks.clone(),
                failures: 0,
                points: mission.bricks.get(spot.colour).points(spot.pile),
                recovered: false,
                staging: None,
            })
            .collect();
        let staging = layout
            .staging
            .iter()
            .map(|spot| StagingRecord {
                id: spot.id,
                spot: *spot,
                status: StagingStatus::Free,
            })
            .collect();
        let slots = layout.slots.iter().map(slot_record).collect();
        let bricks = layout
            .pile_bricks
            .iter()
            .map(|b| BrickRecord {
                colour: b.colour,
                state: BrickState::InPile { spot: b.spot },
            })
            .collect();
        let max_points = layout
            .slots
            .iter()
            .map(|s| mission.bricks.get(s.colour).points(s.wall))
            .sum();
        Dashboard {
            spots,
            slots,
            bricks,
            staging,
            blocked: BTreeMap::new(),
            known: BTreeMap::new(),
            points: 0.0,
            max_points,
        }
    }

    /// Takes the poses of a layout computed for newly known site poses; statuses stay.
    pub fn update_poses(&mut self, layout: &Layout) {
        for (record, slot) in self.slots.iter_mut().zip(&layout.slots) {
            record.slot = slot.clone();
            record.pose = slot.pose;
        }
        for (record, spot) in self.spots.iter_mut().zip(&layout.spots) {
            record.spot = spot.clone();
            record.pose = spot.pose;
        }
    }

    pub fn slot(&self, id: SlotId) -> &SlotRecord {
        &self.slots[id.0 as usize]
    }

    pub fn spot(&self, id: SpotId) -> &SpotRecord {
        &self.spots[id.0 as usize]
    }

    pub fn brick(&self, id: PileBrickId) -> &BrickRecord {
        &self.bricks[id.0 as usize]
    }

    pub(crate) fn slot_mut(&mut self, id: SlotId) -> &mut SlotRecord {
        &mut self.slots[id.0 as usize]
    }

    pub(crate) fn spot_mut(&mut self, id: SpotId) -> &mut SpotRecord {
        &mut self.spots[id.0 as usize]
    }

    pub(crate) fn set_brick(&mut self, id: PileBrickId, state: BrickState) {
        self.bricks[id.0 as usize].state = state;
    }

    /// A slot may be laid now: open, everything under and before it complete (or given up).
    pub fn precedence_met(&self, id: SlotId) -> bool {
        self.slot(id).slot.precedence().all(|p| {
            matches!(
                self.slot(p).status,
                SlotStatus::Completed { .. } | SlotStatus::GivenUp
            )
        })
    }

    /// Every slot complete, unfillable or given up.
    pub fn finished(&self) -> bool {
        self.slots.iter().all(|s| {
            matches!(
                s.status,
                SlotStatus::Completed { .. } | SlotStatus::Unfillable | SlotStatus::GivenUp
            )
        })
    }

    pub fn completed(&self, wall: WallKind) -> usize {
        self.slots
            .iter()
            .filter(|s| s.wall == wall && matches!(s.status, SlotStatus::Completed { .. }))
            .count()
    }

    /// Makes a pickup spot for a dropped brick that can be picked again.
    pub(crate) fn add_recovered_spot(
        &mut self,
        brick: PileBrickId,
        pile: WallKind,
        at_m: DVec3,
        points: f64,
    ) -> SpotId {
        let id = SpotId(self.spots.len() as u32);
        let colour = self.brick(brick).colour;
        let pose = Pose3 {
            p_m: at_m,
            yaw_rad: 0.0,
        };
        self.spots.push(SpotRecord {
            spot: Spot {
                id,
                pile,
                colour,
                partition: 0,
                pose,
                bricks: vec![brick],
            },
            id,
            colour,
            pose,
            status: SpotStatus::Available,
            remaining: vec![brick],
            failures: 0,
            points,
            recovered: true,
            staging: None,
        });
        self.set_brick(brick, BrickState::InPile { spot: id });
        id
    }
}

impl Dashboard {
    pub fn staging_spot(&self, id: StagingId) -> &StagingRecord {
        &self.staging[id.0 as usize]
    }

    pub(crate) fn staging_mut(&mut self, id: StagingId) -> &mut StagingRecord {
        &mut self.staging[id.0 as usize]
    }

    /// Makes a pickup spot of the UGV pile for `brick`, just laid in `staging` at `pose`.
    pub(crate) fn add_staged_spot(
        &mut self,
        brick: PileBrickId,
        staging: StagingId,
        pose: Pose3,
        points: f64,
    ) -> SpotId {
        let spot = self.add_recovered_spot(brick, WallKind::Ugv, pose.p_m, points);
        let record = self.spot_mut(spot);
        record.staging = Some(staging);
        record.pose = pose;
        record.spot.pose = pose;
        self.staging_mut(staging).status = StagingStatus::Holding { spot };
        spot
    }
}

fn slot_record(slot: &Slot) -> SlotRecord {
    SlotRecord {
        slot: slot.clone(),
        id: slot.id,
        wall: slot.wall,
        run: slot.run,
        layer: slot.layer,
        colour: slot.colour,
        pose: slot.pose,
        status: SlotStatus::Open,
        falls: 0,
        aborts: 0,
    }
}
