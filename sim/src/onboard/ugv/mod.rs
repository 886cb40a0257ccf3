//! The UGV's onboard behaviour, a file per stage or small group of stages: the plan of each
//! task (`plan`); routes, drives and the seed's front-camera approach (area to speed, centre
//! error to yaw rate) (`drive`); the arm's moves, the magnet and the arm's home (`arm`); the
//! pick's look with the arm camera (`pick`); the place's look at the last brick's edge from a
//! base pose beside the wall and the look after it (`place`); the deck's fixtures (`deck`);
//! what a stage's end does to the task (`outcome`); where the gripper and the chassis go
//! (`geometry`). This file holds the machine, its stages, and the step that dispatches on them.

use std::collections::{BTreeSet, VecDeque};

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::layout::SlotId;
use mason_planner::messages::{FailReason, PlaceLook, PlaceReference, TaskKind};
use mason_planner::mission::{AgentId, UgvModel};

mod arm;
mod deck;
mod drive;
mod geometry;
mod outcome;
mod pick;
mod place;
mod plan;

use super::pd::Pd;
use super::route::Grid;
use super::{ControlSample, Ctx, StageResult};
use crate::convert::Frame;
use crate::magnet::MagnetStatus;
use crate::ugv::arm::HOME_RAD;
use crate::world::{SimError, World};
pub use arm::{DROP_APPROACH_FLOOR_M, PICK_LIFT_FLOOR_M};
pub use deck::DECK_MISS_LIMIT;
use deck::DeckBrick;
pub use drive::{
    APPROACH_HOLD_M, DRIVE_TIMEOUT_SECS, REVERSE_TIMEOUT_SECS, ROUTE_CLEARANCE_M, TURN_MARGIN_M,
};
pub use geometry::{ALONGSIDE_CLEARANCE_M, BasePose, base_pose};
use outcome::{restow_stages, unplanned};
pub use pick::{PICK_GRIP_HEIGHTS_M, PICK_LOOK_HEIGHTS_M, PICK_RANGE_SLACK_M};
pub use place::{LOOK_CLEAR_RADIUS_M, LOOK_CLEARANCE_M, LOOK_SHIFT_PER_HEIGHT, LOOK_SHIFTS_M};
pub use plan::{APPROACH_RUN_M, BACK_OUT_M, BACK_OUT_MAX_M, PILE_STANDOFF_M};

/// Height of the gripper face above a target while the arm camera looks.
pub const LOOK_HEIGHT_M: f64 = 0.35;

/// Where a gripper-face target is, in the chassis frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Looked,
    Deck(u32),
    Drop,
}

/// A point in the chassis frame and a heading about the vertical: a gripper-face target, a
/// plate the arm camera found, or where a brick's top goes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FacePose {
    p_m: DVec3,
    yaw_rad: f64,
}

#[derive(Debug, Clone, PartialEq)]
enum Stage {
    Drive {
        path: VecDeque<DVec2>,
        final_yaw: Option<f64>,
        /// Turning on the spot to face the next waypoint (see [`follow`](super::route::follow)).
        turning: bool,
        elapsed: f64,
    },
    /// Straight back out of a stand-off, the way it came in, until clear.
    Reverse {
        from: DVec2,
        distance_m: f64,
        elapsed: f64,
    },
    Approach {
        colour: Colour,
        standoff: DVec2,
        heading: f64,
        elapsed: f64,
    },
    /// Gripper face `up_m` above a target, pointing down.
    Arm {
        to: Target,
        up_m: f64,
        started: bool,
        elapsed: f64,
    },
    /// Face down over where the layout says a plate is, then the arm camera finds it.
    LookPick {
        colour: Colour,
        expected: DVec3,
        plate_offset_m: f64,
        expected_yaw: f64,
        started: bool,
        elapsed: f64,
    },
    LookPlace {
        slot: SlotId,
        reference: PlaceReference,
        started: bool,
        samples: Vec<(DVec3, f64)>,
        elapsed: f64,
    },
    Magnet {
        on: bool,
        /// Switched off into this deck fixture, its clamp open ([`World::stow`]).
        into_fixture: Option<u32>,
        elapsed: f64,
    },
    WaitHold {
        elapsed: f64,
    },
    /// The deck clamp reports what the arm let go over it.
    CheckStowed {
        slot: u32,
        colour: Colour,
    },
    Unstowed {
        slot: u32,
    },
    /// Which plate of a deck brick the magnet will take.
    ChooseDeckPlate {
        slot: u32,
    },
    Home {
        started: bool,
    },
    /// The arm, risen over the brick it let go, looks down: how far from the drop did it land?
    CheckPlace {
        slot: SlotId,
        colour: Colour,
        /// Frames looked at.
        looks: u32,
    },
}

impl Stage {
    /// The stage's name in the report's time breakdown.
    fn name(&self) -> &'static str {
        match self {
            Stage::Drive { .. } => "drive",
            Stage::Reverse { .. } => "reverse",
            Stage::Approach { .. } => "approach",
            Stage::Arm { .. } => "arm move",
            Stage::LookPick { .. } => "look at the pile",
            Stage::LookPlace { .. } => "look at the wall",
            Stage::Magnet { .. } => "magnet",
            Stage::WaitHold { .. } => "wait for the hold",
            Stage::CheckStowed { .. } | Stage::Unstowed { .. } | Stage::ChooseDeckPlate { .. } => "deck",
            Stage::Home { .. } => "arm home",
            Stage::CheckPlace { .. } => "look after the place",
        }
    }

    /// A gripper-face move to `up_m` above `to`, not started.
    fn arm(to: Target, up_m: f64) -> Stage {
        Stage::Arm {
            to,
            up_m,
            started: false,
            elapsed: 0.0,
        }
    }

    fn magnet(on: bool) -> Stage {
        Stage::Magnet {
            on,
            into_fixture: None,
            elapsed: 0.0,
        }
    }

    /// The magnet off over deck fixture `k`, its clamp open for the brick.
    fn stow(k: u32) -> Stage {
        Stage::Magnet {
            on: false,
            into_fixture: Some(k),
            elapsed: 0.0,
        }
    }
}

#[derive(Debug, Clone)]
pub struct UgvMachine {
    pub model: UgvModel,
    stages: VecDeque<Stage>,
    pub slip_armed: bool,
    /// What the vehicle believes is in each deck fixture.
    pub deck: Vec<Option<Colour>>,
    /// The last plate the arm camera found: face point and heading, chassis frame.
    looked: Option<FacePose>,
    /// The colour in the gripper, between the pile and the deck.
    holding: Option<Colour>,
    /// Where the gripped brick's centre is from the gripper face, in the tool's heading frame
    /// (an orange brick is taken by its end plate from the pile).
    grip_offset: DVec2,
    /// Where the brick's top goes and its heading, chassis frame: from the look at the wall.
    drop: Option<FacePose>,
    pd_yaw: Pd,
    next_frame: f64,
    /// Route grids, each with the clearance it keeps (see [`UgvMachine::clearance`]).
    grids: Vec<(f64, Grid)>,
    slipped: Option<DVec3>,
    /// What the look after the last place found, for its report.
    pub look: Option<PlaceLook>,
    /// The slots it laid and saw on the wall: the arm keeps above them.
    laid: BTreeSet<SlotId>,
    /// Failed attaches in a row on each deck fixture's brick.
    deck_misses: Vec<u32>,
    /// Fixtures written off (see [`DECK_MISS_LIMIT`]).
    deck_stuck: Vec<bool>,
    /// The fixture the place under way takes its brick from.
    placing_from: Option<u32>,
    /// A deck brick in the gripper on its way to the wall, and the fixture it came from: still
    /// carried (telemetry reports it) until the look after the place, or until it is back.
    unstowed: Option<DeckBrick>,
    /// A place that failed with its brick in the gripper: the reason, reported once the brick
    /// is back on the deck.
    failing: Option<FailReason>,
    /// The pick under way is made from where the last one left the chassis, without an approach.
    picking_from_here: bool,
    /// A pick made from where the last left the chassis failed: the next one approaches.
    approach_next_pick: bool,
    /// The place under way is made from where the chassis stood, without a drive.
    placing_from_here: bool,
    /// A place made from where the chassis stood failed: the next one drives to its base pose.
    drive_next_place: bool,
}

impl UgvMachine {
    pub fn new(model: UgvModel) -> Self {
        let fixtures = model.deck_capacity as usize;
        Self {
            deck: vec![None; fixtures],
            pd_yaw: Pd::new(model.front_pd.yaw),
            model,
            stages: VecDeque::new(),
            slip_armed: false,
            looked: None,
            holding: None,
            grip_offset: DVec2::ZERO,
            drop: None,
            next_frame: 0.0,
            grids: Vec::new(),
            slipped: None,
            look: None,
            laid: BTreeSet::new(),
            deck_misses: vec![0; fixtures],
            deck_stuck: vec![false; fixtures],
            placing_from: None,
            unstowed: None,
            failing: None,
            picking_from_here: false,
            approach_next_pick: false,
            placing_from_here: false,
            drive_next_place: false,
        }
    }

    pub fn carrying(&self) -> Vec<Colour> {
        self.deck
            .iter()
            .flatten()
            .chain(self.unstowed.as_ref().map(|b| &b.colour))
            .copied()
            .collect()
    }

    /// The name of the stage under way, for the report's time breakdown.
    pub fn stage_name(&self) -> Option<&'static str> {
        self.stages.front().map(Stage::name)
    }

    /// The stage under way and how many follow it, in words: for traces.
    pub fn stage(&self) -> String {
        match self.stages.front() {
            // A drive's path can be long: its length and the next point say enough.
            Some(Stage::Drive { path, elapsed, .. }) => format!(
                "Drive {{ {} points, next {:.2?}, elapsed: {elapsed:.1} }} (+{})",
                path.len(),
                path.front(),
                self.stages.len() - 1
            ),
            Some(stage) => format!("{stage:?} (+{})", self.stages.len() - 1),
            None => "idle".to_string(),
        }
    }

    pub fn stop(&mut self, world: &mut World, agent: &AgentId) -> Result<(), SimError> {
        world.command_drive(agent, 0.0, 0.0)
    }

    pub fn reset(&mut self, world: &mut World, agent: &AgentId, home_m: DVec2) -> Result<(), SimError> {
        self.stages.clear();
        self.failing = None;
        self.unstowed = None;
        world.command_drive(agent, 0.0, 0.0)?;
        if let Some(brick) = world.release_now(agent)? {
            world.teleport_brick(
                brick,
                Frame::yaw(home_m.extend(0.1) + DVec3::new(0.0, -1.5, 0.0), 0.0),
            )?;
        }
        // The crew unloads the deck beside the start.
        let on_deck: Vec<_> = world
            .bricks()
            .iter()
            .filter(|b| matches!(&b.state, crate::BrickState::OnDeck { agent: a, .. } if a == agent))
            .map(|b| b.id)
            .collect();
        for (k, b) in on_deck.into_iter().enumerate() {
            world.unclamp(agent, b)?;
            world.teleport_brick(
                b,
                Frame::yaw(home_m.extend(0.1) + DVec3::new(0.4 * k as f64, -2.5, 0.0), 0.0),
            )?;
        }
        self.deck.iter_mut().for_each(|d| *d = None);
        self.deck_misses.iter_mut().for_each(|m| *m = 0);
        self.deck_stuck.iter_mut().for_each(|s| *s = false);
        world.command_arm_joints(agent, HOME_RAD)?;
        world.teleport_vehicle(agent, Frame::yaw(home_m.extend(0.0), 0.0))
    }

    fn estimate(world: &World, agent: &AgentId) -> Result<Frame, SimError> {
        let truth = world.vehicle_frame(agent)?;
        let gps = world.gps_fix(agent)?;
        Ok(Frame::new(DVec3::new(gps.x, gps.y, 0.0), truth.q))
    }

    pub fn start(&mut self, world: &mut World, agent: &AgentId, kind: &TaskKind) -> Result<(), SimError> {
        // A task taken back (cancelled) with a deck brick in the gripper: the brick goes back to
        // its fixture before anything else, and the new task plans with it there. One let go
        // already lies where it was let go.
        let restow = match self.unstowed.take() {
            Some(DeckBrick { fixture: k, colour })
                if matches!(world.magnet_status(agent)?, MagnetStatus::Holding { .. }) =>
            {
                self.deck[k as usize] = Some(colour);
                Some(restow_stages(k, colour))
            }
            _ => None,
        };
        self.plan(world, agent, kind)?;
        if let Some(stages) = restow {
            if self.stages.is_empty() {
                self.failing = unplanned(kind, self.free_fixture().is_some()).err();
            }
            for stage in stages.into_iter().rev() {
                self.stages.push_front(stage);
            }
        }
        Ok(())
    }

    /// One control step of the task `kind`: the stage under way, then what its end does (see
    /// `UgvMachine::finish`).
    pub fn step(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        kind: &TaskKind,
        control: &mut ControlSample,
    ) -> Result<StageResult, SimError> {
        if self.stages.is_empty() {
            return Ok(match unplanned(kind, self.free_fixture().is_some()) {
                Ok(()) => StageResult::Done,
                Err(reason) => StageResult::Failed(reason),
            });
        }
        let est = Self::estimate(ctx.world, agent)?;
        let chassis = ctx.world.vehicle_frame(agent)?;
        let result = match self.stages.front() {
            None => return Ok(StageResult::Done),
            Some(Stage::Drive { .. }) => self.drive(ctx, agent, est)?,
            Some(Stage::Reverse { .. }) => self.reverse(ctx, agent, est)?,
            Some(Stage::Approach { .. }) => self.approach(ctx, agent, est, control)?,
            Some(Stage::Arm { .. }) => self.arm_move(ctx, agent, est)?,
            Some(Stage::LookPick { .. }) => self.look_pick(ctx, agent, est, &chassis)?,
            Some(Stage::LookPlace { .. }) => self.look_place(ctx, agent, est)?,
            Some(Stage::CheckPlace { .. }) => self.check_place(ctx, agent, est)?,
            Some(Stage::Magnet { .. }) => self.magnet(ctx, agent)?,
            Some(Stage::WaitHold { .. }) => self.wait_hold(ctx, agent)?,
            Some(Stage::CheckStowed { .. }) => self.check_stowed(ctx, agent)?,
            Some(Stage::Unstowed { .. }) => self.unstowed()?,
            Some(Stage::ChooseDeckPlate { .. }) => self.choose_deck_plate_stage(ctx, agent)?,
            Some(Stage::Home { .. }) => self.home(ctx, agent)?,
        };
        self.finish(ctx, agent, result)
    }
}
