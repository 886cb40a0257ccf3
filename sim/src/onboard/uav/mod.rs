//! The UAV's onboard behaviour, a file per stage or small group of stages: the plan of each
//! task (`plan`); transits, exploration reporting what the down camera sees, and the landing
//! (`fly`); the seed's camera PD alignment over a plate and the grip (`pick`); the place
//! camera's channel or edge detection with the drop pose update (`observe`); the settle over
//! the drop and the release (`settle`); the look down at the brick let go, or slipped
//! (`check`). This file holds the machine, its stages, and the step that dispatches on them.

mod check;
mod fly;
mod observe;
mod pick;
mod plan;
mod settle;

use std::collections::VecDeque;

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::messages::{PlaceLook, SiteObject, TaskKind};
use mason_planner::mission::{AgentId, UavModel, VehicleModel};

use super::pd::Pd;
use super::{ControlSample, Ctx, StageResult};
use crate::convert::Frame;
use crate::uav::UavSetpoint;
use crate::world::{SimError, World};
use check::Slip;
pub use check::{CHECK_RISE_M, CHECK_SECS};
pub use observe::{DropShift, MAX_REFERENCE_SHIFT_M, OBSERVE_FRAMES, RELEASE_GAP_M, Seen, drop_shift};
pub use pick::{ALIGN_HEIGHT_M, TOUCH_DOWN_MPS};
use plan::TRANSIT_POINTS;
pub use plan::{APPROACH_HEIGHT_M, OBSERVE_HEIGHT_M};
pub use settle::{SETTLE_SECS, SETTLE_TIMEOUT_SECS, SETTLE_TOLERANCE_M, TRACK_GAIN, TrackedReference};

#[derive(Debug, Clone, PartialEq)]
enum Stage {
    /// Through waypoints (GPS frame) with a heading; `explore` reports what it sees on the way.
    Fly {
        path: VecDeque<DVec3>,
        yaw: f64,
        explore: bool,
        elapsed: f64,
    },
    /// To one point and settle there: within [`SETTLE_TOLERANCE_M`], nearly still, for
    /// [`SETTLE_SECS`] (where a brick is let go).
    Settle {
        to: DVec3,
        yaw: f64,
        still: f64,
        elapsed: f64,
        /// Over a drop: keep looking at the reference and move `to` with it, so that the GPS
        /// fix drifting while the vehicle settles and goes down does not move the drop.
        track: Option<TrackedReference>,
    },
    /// The seed's PD laws over the plate until centred, aligned and at the grip height.
    AlignPick {
        colour: Colour,
        desired_area: f64,
        stable: f64,
        elapsed: f64,
    },
    /// Magnet on, straight down at a fixed speed, still re-centring, until it holds.
    TouchDown {
        colour: Colour,
        start_z: f64,
        elapsed: f64,
    },
    /// Just after letting go, up a little and a look down: where did the brick land? The
    /// distance of its plate from where it was dropped goes to the station.
    Check {
        drop: DVec3,
        colour: Colour,
        /// The brick's top face.
        top_z: f64,
        /// The brick's heading (its plates lie along it).
        yaw_rad: f64,
        elapsed: f64,
        /// Frames looked at since the vehicle got there.
        looks: u32,
        /// Set when the brick left the gripper before it was let go (see [`Slip`]).
        slipped: Option<Slip>,
    },
    /// The place camera's detections of the reference, averaged.
    Observe { samples: Vec<Seen>, elapsed: f64 },
    /// Magnet off above the drop pose; wait for the brick to leave.
    Release { elapsed: f64 },
    /// Down to the ground and motors off.
    Land { elapsed: f64 },
}

impl Stage {
    /// The stage's name in the report's time breakdown.
    fn name(&self) -> &'static str {
        match self {
            Stage::Fly { .. } => "fly",
            Stage::Settle { .. } => "settle",
            Stage::AlignPick { .. } => "align over the plate",
            Stage::TouchDown { .. } => "touch down",
            Stage::Check { .. } => "look after the place",
            Stage::Observe { .. } => "look at the reference",
            Stage::Release { .. } => "release",
            Stage::Land { .. } => "land",
        }
    }
}

#[derive(Debug, Clone)]
pub struct UavMachine {
    pub model: UavModel,
    stages: VecDeque<Stage>,
    /// What the vehicle believes it carries.
    pub carrying: Option<Colour>,
    pub slip_armed: bool,
    slipped_at: Option<DVec3>,
    next_frame: f64,
    pd: [Pd; 4],
    /// Heading the vehicle holds while hovering.
    hold: Option<(DVec3, f64)>,
    reported: Vec<SiteObject>,
    /// What the look after the last place found, for its report.
    pub look: Option<PlaceLook>,
}

impl UavMachine {
    pub fn new(model: UavModel) -> Self {
        let g = model.vision_pd.clone();
        Self {
            pd: [
                Pd::new(g.centre),
                Pd::new(g.centre),
                Pd::new(g.yaw),
                Pd::new(g.area),
            ],
            model,
            stages: VecDeque::new(),
            carrying: None,
            slip_armed: false,
            slipped_at: None,
            next_frame: 0.0,
            hold: None,
            reported: Vec::new(),
            look: None,
        }
    }

    /// The name of the stage under way, for the report's time breakdown.
    pub fn stage_name(&self) -> Option<&'static str> {
        self.stages.front().map(Stage::name)
    }

    fn camera_period(&self, name: &str) -> f64 {
        1.0 / self
            .model
            .cameras
            .iter()
            .find(|c| c.name == name)
            .map_or(30.0, |c| c.rate_hz)
    }

    fn down_camera_z(&self) -> f64 {
        self.model.cameras.first().map_or(0.0, |c| c.mount_xyz_m.z)
    }

    fn estimate(world: &World, agent: &AgentId) -> Result<Frame, SimError> {
        let truth = world.vehicle_frame(agent)?;
        Ok(Frame::new(world.gps_fix(agent)?, truth.q))
    }

    pub fn hover_here(&mut self, world: &mut World, agent: &AgentId) -> Result<(), SimError> {
        self.stages.clear();
        self.hold = None;
        self.hold(world, agent)
    }

    /// Hover where it is (held, yielding, or between tasks in the air).
    pub fn hold(&mut self, world: &mut World, agent: &AgentId) -> Result<(), SimError> {
        let est = Self::estimate(world, agent)?;
        if est.p_m.z - self.model.gripper_offset_m < 0.1 {
            return world.command_uav(agent, UavSetpoint::Off);
        }
        let (p, yaw) = *self.hold.get_or_insert((est.p_m, crate::bricks::brick_yaw(&est)));
        world.command_uav(agent, UavSetpoint::Position { p_m: p, yaw_rad: yaw })
    }

    /// Looking at the brick it has just let go (the look after a place). It goes on with it
    /// through a silence: clear over the drop, with nothing in the gripper, it makes the look
    /// the station needs to judge the place, and holds over the drop after it.
    pub fn looking_after_place(&self) -> bool {
        matches!(self.stages.front(), Some(Stage::Check { .. }))
    }

    /// The next hold is where it is then, not where the last one was.
    pub fn forget_hold(&mut self) {
        self.hold = None;
    }

    /// Where a hold for a lost link begins: where the vehicle is, or, on its way down to a
    /// drop (settling over it, letting go, or looking at what it let go), straight up to [`OBSERVE_HEIGHT_M`] over the
    /// drop, in the column it was given for the place. Held low over a wall for the length of
    /// the silence, the fix's height wanders and the brick comes down on the wall: a UAV did, fell
    /// off it, and the others gave way to it for the rest of the trial.
    pub fn hold_for_lost_link(&mut self, world: &World, agent: &AgentId) -> Result<(), SimError> {
        self.hold = None;
        let drop = self.stages.iter().find_map(|s| match s {
            Stage::Settle { to, .. } => Some(*to),
            Stage::Check { drop, .. } => Some(*drop),
            _ => None,
        });
        let down_to_drop = matches!(
            self.stages.front(),
            Some(Stage::Settle { .. } | Stage::Release { .. } | Stage::Check { .. })
        );
        if let (true, Some(drop)) = (down_to_drop, drop) {
            let est = Self::estimate(world, agent)?;
            let z = est.p_m.z.max(drop.z + OBSERVE_HEIGHT_M);
            self.hold = Some((est.p_m.truncate().extend(z), crate::bricks::brick_yaw(&est)));
        }
        Ok(())
    }

    /// Goes on after a hold or a yield. One still on the climb to its corridor climbs where it
    /// is now: the point it set off from may be metres back, where it gave way from (over a
    /// pile spot another UAV has gone down to since), and the station expects it to go on from
    /// where it waited.
    pub fn resume(&mut self, world: &World, agent: &AgentId) -> Result<(), SimError> {
        self.hold = None;
        let est = Self::estimate(world, agent)?;
        if let Some(Stage::Fly {
            path, explore: false, ..
        }) = self.stages.front_mut()
            && path.len() == TRANSIT_POINTS
            && let Some(climb) = path.front_mut()
        {
            *climb = est.p_m.truncate().extend(climb.z);
        }
        Ok(())
    }

    /// Hover at `at` from now on while held or yielding (a point out of the others' way).
    pub fn hold_at(&mut self, world: &mut World, agent: &AgentId, at: DVec3) -> Result<(), SimError> {
        let est = Self::estimate(world, agent)?;
        self.hold = Some((at, crate::bricks::brick_yaw(&est)));
        Ok(())
    }

    pub fn crash(&mut self, world: &mut World, agent: &AgentId) -> Result<(), SimError> {
        self.stages.clear();
        self.carrying = None;
        world.command_uav(agent, UavSetpoint::Off)
    }

    pub fn reset(&mut self, world: &mut World, agent: &AgentId, home_m: DVec2) -> Result<(), SimError> {
        self.stages.clear();
        self.hold = None;
        self.slip_armed = false;
        if let Some(brick) = world.release_now(agent)? {
            // The crew takes the brick off and lays it beside the take-off point.
            world.teleport_brick(
                brick,
                Frame::yaw(home_m.extend(0.1) + DVec3::new(0.0, -1.5, 0.0), 0.0),
            )?;
        }
        world.set_magnet(agent, false)?;
        self.carrying = None;
        world.teleport_vehicle(agent, Frame::yaw(home_m.extend(self.model.gripper_offset_m), 0.0))?;
        world.command_uav(agent, UavSetpoint::Off)
    }

    fn down_fx(&self) -> f64 {
        self.model.cameras.first().map_or(1.0, |c| {
            f64::from(c.width_px) / 2.0 / (c.hfov_deg.to_radians() / 2.0).tan()
        })
    }

    /// One control step of the task `kind`: what a slip changes first, then the stage under
    /// way.
    pub fn step(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        kind: &TaskKind,
        control: &mut ControlSample,
    ) -> Result<StageResult, SimError> {
        self.notice_slip(ctx, agent)?;
        let est = Self::estimate(ctx.world, agent)?;
        self.look_for_slip(ctx, agent, kind, &est)?;
        let outcome = match self.stages.front() {
            None => return Ok(StageResult::Done),
            Some(Stage::Fly { .. }) => self.fly(ctx, agent, est)?,
            Some(Stage::Settle { .. }) => self.settle(ctx, agent, est)?,
            Some(Stage::AlignPick { .. }) => self.align_pick(ctx, agent, est, control)?,
            Some(Stage::TouchDown { .. }) => self.touch_down(ctx, agent, est, control)?,
            Some(Stage::Observe { .. }) => self.observe(ctx, agent, est, kind)?,
            Some(Stage::Check { .. }) => self.check(ctx, agent, est)?,
            Some(Stage::Release { .. }) => self.release(ctx, agent)?,
            Some(Stage::Land { .. }) => self.land(ctx, agent, est)?,
        };
        if let StageResult::Failed(_) = outcome {
            self.stages.clear();
        }
        Ok(outcome)
    }

    fn advance(&mut self) -> Result<StageResult, SimError> {
        self.stages.pop_front();
        self.pd.iter_mut().for_each(Pd::reset);
        self.next_frame = 0.0;
        self.hold = None;
        Ok(if self.stages.is_empty() {
            StageResult::Done
        } else {
            StageResult::Running
        })
    }

    /// True when the slip fault is due: the magnet lets go on the way down to the drop.
    pub fn slip_due(&self) -> bool {
        self.slip_armed
            && matches!(self.stages.front(), Some(Stage::Settle { .. }))
            && self.carrying.is_some()
    }
}

/// The UAV model of `agent`, if it is one.
pub fn model_of(world: &World, agent: &AgentId) -> Option<UavModel> {
    match world.mission().model(agent) {
        Some(VehicleModel::Uav(m)) => Some(m.clone()),
        _ => None,
    }
}
