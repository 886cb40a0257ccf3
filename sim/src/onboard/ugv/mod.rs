//! The UGV's onboard behaviour: routes around the site, the seed's front-camera approach (area
//! to speed, centre error to yaw rate), picks with the arm camera and IK onto the deck, then
//! from a base pose beside the wall places each brick by the last brick's edge.

use std::collections::{BTreeSet, VecDeque};

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::geometry::{Pose2, Pose3, wrap_angle};
use mason_planner::layout::{Layout, SlotId};
use mason_planner::messages::{FailReason, PlaceLook, PlaceReference, TaskKind};
use mason_planner::mission::{AgentId, UgvModel};

mod geometry;

use super::look::CHECK_LOOKS;
use super::pd::Pd;
use super::route::{ARRIVE_M, Grid, WAYPOINT_PASS_M, follow, turn_rate};
use super::shared::{nearest_heading, nominal_reference};
use super::{ControlSample, Ctx, StageResult};
use crate::convert::Frame;
use crate::magnet::MagnetStatus;
use crate::perception::{CameraId, PlaceTarget};
use crate::ugv::arm::HOME_RAD;
use crate::world::{SimError, World};
use geometry::locate_plate;
pub use geometry::{ALONGSIDE_CLEARANCE_M, base_pose};

/// Gap kept between the bumper and a pile's brick ends at the end of the approach.
pub const PILE_STANDOFF_M: f64 = 0.08;
/// Inside this distance of the stand-off the approach holds its heading instead of steering
/// by the image (the brick fills the view, and a turn there would sweep the pile).
pub const APPROACH_HOLD_M: f64 = 0.6;
/// Where the front-camera approach starts, before the stand-off.
pub const APPROACH_RUN_M: f64 = 1.5;
/// Height of the gripper face above a target while the arm camera looks.
pub const LOOK_HEIGHT_M: f64 = 0.35;
/// Heights of the gripper face over a pile brick's plate from which the pick's look is tried,
/// highest (the widest view) first.
pub const PICK_LOOK_HEIGHTS_M: [f64; 3] = [LOOK_HEIGHT_M, 0.25, 0.15];
/// How far below where the layout puts a pile plate the arm camera's ranged height may put it.
pub const PICK_RANGE_SLACK_M: f64 = 0.02;
/// Heights of the gripper face over the plate in the pick's grip: over it, on it, lifted off.
pub const PICK_GRIP_HEIGHTS_M: [f64; 3] = [0.12, 0.002, 0.45];
/// The lowest the arm comes over a pile or the deck when it cannot reach the height asked (where
/// it clears the bricks beside).
pub const PICK_LIFT_FLOOR_M: f64 = 0.15;
/// The arm looks from this far above the top of any slot it laid within [`LOOK_CLEAR_RADIUS_M`]
/// in plan.
pub const LOOK_CLEARANCE_M: f64 = 0.1;
/// How far in plan from the point it looks at the arm's wrist and camera reach.
pub const LOOK_CLEAR_RADIUS_M: f64 = 0.3;
/// How far short of the reference (towards the arm's base) the look at a wall may be taken.
pub const LOOK_SHIFTS_M: [f64; 4] = [0.0, 0.1, 0.2, 0.3];
/// A look taken short of its reference by at most this times its height keeps the reference
/// well inside the arm camera's view (70 degrees wide: 0.7 times the height either side).
pub const LOOK_SHIFT_PER_HEIGHT: f64 = 0.5;
/// A deck fixture whose brick the magnet failed to take this many times in a row is written off:
/// the brick stays clamped there, no longer counted as carried, and the fixture is not used again.
pub const DECK_MISS_LIMIT: u32 = 2;
/// The lowest the arm comes over a drop before it goes straight down, when it cannot reach
/// higher.
pub const DROP_APPROACH_FLOOR_M: f64 = 0.05;
/// A drive that has not arrived after this long is given up.
pub const DRIVE_TIMEOUT_SECS: f64 = 240.0;
/// How far the UGV backs out of a stand-off before it routes anywhere, at least.
pub const BACK_OUT_M: f64 = 1.2;
/// The farthest it backs out: on from [`BACK_OUT_M`] until it is clear of every run and pile
/// by the routes' clearance, or this far.
pub const BACK_OUT_MAX_M: f64 = 6.0;
/// The longest it backs out for (at 0.5 m/s).
pub const REVERSE_TIMEOUT_SECS: f64 = 16.0;
/// Clearance kept around obstacles by routes: the chassis' half diagonal and a margin.
pub const ROUTE_CLEARANCE_M: f64 = 0.75;
/// Margin kept between what a turn on the spot sweeps (the chassis, and the ends of long bricks
/// on its deck) and the runs and piles round it.
pub const TURN_MARGIN_M: f64 = 0.15;

/// Where a gripper-face target is, in the chassis frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Looked,
    Deck(u32),
    Drop,
}

#[derive(Debug, Clone, PartialEq)]
enum Stage {
    Drive {
        path: VecDeque<DVec2>,
        final_yaw: Option<f64>,
        /// Turning on the spot to face the next waypoint (see [`follow`]).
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
        Stage::Magnet { on, elapsed: 0.0 }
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
    looked: Option<(DVec3, f64)>,
    /// The colour in the gripper, between the pile and the deck.
    holding: Option<Colour>,
    /// Where the gripped brick's centre is from the gripper face, in the tool's heading frame
    /// (an orange brick is taken by its end plate from the pile).
    grip_offset: DVec2,
    drop: Option<(DVec3, f64)>,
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
    unstowed: Option<(u32, Colour)>,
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

    /// The first deck fixture free for another brick: empty and not written off.
    fn free_fixture(&self) -> Option<u32> {
        (0..self.deck.len())
            .find(|k| self.deck[*k].is_none() && !self.deck_stuck[*k])
            .map(|k| k as u32)
    }

    pub fn carrying(&self) -> Vec<Colour> {
        self.deck
            .iter()
            .flatten()
            .chain(self.unstowed.as_ref().map(|(_, c)| c))
            .copied()
            .collect()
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
            Some((k, colour)) if matches!(world.magnet_status(agent)?, MagnetStatus::Holding { .. }) => {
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

    fn plan(&mut self, world: &mut World, agent: &AgentId, kind: &TaskKind) -> Result<(), SimError> {
        self.stages.clear();
        self.slipped = None;
        self.look = None;
        self.placing_from = None;
        self.failing = None;
        let est = Self::estimate(world, agent)?;
        let mut here = est.p_m.truncate();
        // A place the arm reaches from where the chassis stands (beside the slot it laid the
        // last brick in, on the same run) is made from there: no backing out, no drive.
        // So is a pick the arm reaches from where the last pick left it (the next brick of a
        // pile's level): the seed's front-camera approach is made to the first brick of a visit.
        let chassis = Pose2::new(here, crate::bricks::brick_yaw(&est));
        let stay = match kind {
            // Not after a place from here failed, and not where the reference is out of the
            // arm's reach to look at (the place would be made by the GPS alone).
            TaskKind::Place {
                slot,
                colour,
                reference,
                ..
            } if !self.drive_next_place => {
                let s = world.layout().slot(*slot);
                let r = nominal_reference(world, world.layout(), s.wall, s.run, s.layer, *reference);
                let arm = est.transform_point(self.model.arm.mount_xyz_m);
                r.truncate().distance(arm.truncate()) <= self.model.arm.reach_m
                    && geometry::reaches_from_here(
                        world,
                        &self.model,
                        *slot,
                        self.place_grip(world, *colour),
                        &chassis,
                    )
            }
            TaskKind::Pick { colour, pose, .. } if !self.approach_next_pick => {
                let (plate, _) = pick_plate(world, *colour, pose, here);
                geometry::picks_from_here(&self.model, plate, pose.yaw_rad, &chassis)
            }
            _ => false,
        };
        self.picking_from_here = stay && matches!(kind, TaskKind::Pick { .. });
        self.placing_from_here = stay && matches!(kind, TaskKind::Place { .. });
        if matches!(kind, TaskKind::Place { .. }) && !stay {
            self.drive_next_place = false;
        }
        if matches!(kind, TaskKind::Pick { .. }) && !stay {
            self.approach_next_pick = false;
        }
        // Close to a pile or a wall (after a pick or a place), back out before routing: at
        // least `BACK_OUT_M`, and on until the routes' clearance round every run and pile, for a
        // turn on the spot nearer than that sweeps the chassis' corners, and the ends of the long
        // bricks on its deck, into what it backed away from (alongside a run, the end of a long
        // brick just laid).
        let clearance = self.clearance(world, agent)?;
        if !stay && !self.grid(world, clearance).is_free(here) {
            let behind = -DVec2::from_angle(crate::bricks::brick_yaw(&est));
            let mut back = BACK_OUT_M;
            while back < BACK_OUT_MAX_M && !self.grid(world, clearance).is_free(here + behind * back) {
                back += 0.1;
            }
            self.stages.push_back(Stage::Reverse {
                from: here,
                distance_m: back,
                elapsed: 0.0,
            });
            here += behind * back;
        }
        match kind {
            TaskKind::Pick { colour, pose, .. } => {
                let (expected, plate) = pick_plate(world, *colour, pose, here);
                if !stay {
                    // Approach the brick's nearer end, facing along it.
                    let t = world.mission().bricks.get(*colour);
                    let heading = -DVec2::from_angle(pose.yaw_rad) * nearer_end(pose, here);
                    let front = self.model.size_m.x / 2.0;
                    let standoff = pose.xy() - heading * (t.length_m / 2.0 + PILE_STANDOFF_M + front);
                    let entry = standoff - heading * APPROACH_RUN_M;
                    let path = self.route(world, clearance, here, entry, entry);
                    self.stages.push_back(Stage::Drive {
                        path,
                        final_yaw: Some(heading.to_angle()),
                        turning: false,
                        elapsed: 0.0,
                    });
                    self.stages.push_back(Stage::Approach {
                        colour: *colour,
                        standoff,
                        heading: heading.to_angle(),
                        elapsed: 0.0,
                    });
                }
                // No usable fixture free (one written off): the pick is not started.
                let Some(slot) = self.free_fixture() else {
                    self.stages.clear();
                    return Ok(());
                };
                self.stages.extend([
                    Stage::LookPick {
                        colour: *colour,
                        expected,
                        plate_offset_m: plate,
                        expected_yaw: pose.yaw_rad,
                        started: false,
                        elapsed: 0.0,
                    },
                    Stage::arm(Target::Looked, PICK_GRIP_HEIGHTS_M[0]),
                    Stage::magnet(true),
                    Stage::arm(Target::Looked, PICK_GRIP_HEIGHTS_M[1]),
                    Stage::WaitHold { elapsed: 0.0 },
                    Stage::arm(Target::Looked, PICK_GRIP_HEIGHTS_M[2]),
                    Stage::arm(Target::Deck(slot), 0.3),
                    Stage::arm(Target::Deck(slot), 0.01),
                    Stage::magnet(false),
                    Stage::Home { started: false },
                    Stage::CheckStowed {
                        slot,
                        colour: *colour,
                    },
                ]);
            }
            TaskKind::Place {
                slot,
                colour,
                reference,
                ..
            } => {
                // The fixture of that colour with the fewest failed attaches (a brick that sits
                // badly in its fixture is tried again only after the others).
                let Some(k) = (0..self.deck.len())
                    .filter(|k| self.deck[*k] == Some(*colour))
                    .min_by_key(|k| self.deck_misses[*k])
                else {
                    // Nothing to place: not started (nor backed out first).
                    self.stages.clear();
                    return Ok(());
                };
                self.placing_from = Some(k as u32);
                if !stay {
                    let Some((base, entry)) = base_pose(
                        world,
                        &self.model,
                        *slot,
                        self.place_grip(world, *colour),
                        self.overhang(world, agent)?,
                    ) else {
                        self.stages.clear();
                        return Ok(());
                    };
                    let path = self.route(world, clearance, here, entry, base.p_m);
                    self.stages.push_back(Stage::Drive {
                        path,
                        final_yaw: Some(base.yaw_rad),
                        turning: false,
                        elapsed: 0.0,
                    });
                }
                // The look at the wall comes first, with the gripper empty: the arm then
                // reaches higher over the bricks laid round the reference than with a long
                // brick held, and what it finds holds until the chassis moves.
                self.stages.extend([
                    Stage::LookPlace {
                        slot: *slot,
                        reference: *reference,
                        started: false,
                        samples: Vec::new(),
                        elapsed: 0.0,
                    },
                    Stage::ChooseDeckPlate { slot: k as u32 },
                    Stage::arm(Target::Deck(k as u32), 0.25),
                    Stage::magnet(true),
                    Stage::arm(Target::Deck(k as u32), 0.002),
                    Stage::WaitHold { elapsed: 0.0 },
                    Stage::arm(Target::Deck(k as u32), 0.35),
                    Stage::Unstowed { slot: k as u32 },
                    Stage::arm(Target::Drop, 0.2),
                    Stage::arm(Target::Drop, 0.015),
                    Stage::magnet(false),
                    Stage::arm(Target::Drop, LOOK_HEIGHT_M),
                    Stage::CheckPlace {
                        slot: *slot,
                        colour: *colour,
                        looks: 0,
                    },
                    Stage::Home { started: false },
                ]);
            }
            TaskKind::ReturnHome { position_m, .. } => {
                let path = self.route(world, clearance, here, *position_m, *position_m);
                self.stages.push_back(Stage::Drive {
                    path,
                    final_yaw: None,
                    turning: false,
                    elapsed: 0.0,
                });
            }
            TaskKind::Explore { .. } => {}
        }
        Ok(())
    }

    /// How far off its centre the arm takes a brick of `colour` off the deck, which decides how
    /// the base must stand to place it: by its centre plate when the deck lane puts that near the
    /// arm, otherwise by the end plate nearer the arm.
    fn place_grip(&self, world: &World, colour: Colour) -> f64 {
        let t = world.mission().bricks.get(colour);
        let centre_plate = t.plates.iter().any(|p| p.offset_m.abs() < 1e-6);
        let lane_slot = self.model.size_m.x / 2.0 - crate::ugv::DECK_FRONT_GAP_M - t.length_m / 2.0;
        let arm_x = self.model.arm.mount_xyz_m.x;
        let near_plate = t
            .plates
            .iter()
            .map(|p| p.offset_m)
            .min_by(|a, b| {
                (lane_slot + a - arm_x)
                    .abs()
                    .total_cmp(&(lane_slot + b - arm_x).abs())
            })
            .unwrap_or(0.0);
        if centre_plate && (lane_slot - arm_x).abs() < 0.7 {
            0.0
        } else {
            near_plate.abs()
        }
    }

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
        let dt = ctx.dt;
        let est = Self::estimate(ctx.world, agent)?;
        let chassis = ctx.world.vehicle_frame(agent)?;
        let Some(stage) = self.stages.front_mut() else {
            return Ok(StageResult::Done);
        };
        let result = match stage {
            Stage::Drive {
                path,
                final_yaw,
                turning,
                elapsed,
            } => {
                *elapsed += dt;
                let heading = crate::bricks::brick_yaw(&est);
                if *elapsed > DRIVE_TIMEOUT_SECS {
                    ctx.world.command_drive(agent, 0.0, 0.0)?;
                    StageResult::Failed(FailReason::Aborted)
                } else {
                    let limits = &self.model.limits;
                    match path.front().copied() {
                        Some(to) => {
                            let pass = if path.len() == 1 {
                                ARRIVE_M
                            } else {
                                WAYPOINT_PASS_M
                            };
                            if to.distance(est.p_m.truncate()) < pass {
                                path.pop_front();
                            } else {
                                let (v, w) = follow(path, est.p_m.truncate(), heading, limits, turning);
                                ctx.world.command_drive(agent, v, w)?;
                            }
                            StageResult::Running
                        }
                        None => match final_yaw {
                            Some(yaw) if wrap_angle(*yaw - heading).abs() > 0.01 => {
                                let w = turn_rate(wrap_angle(*yaw - heading), limits);
                                ctx.world.command_drive(agent, 0.0, w)?;
                                StageResult::Running
                            }
                            _ => {
                                ctx.world.command_drive(agent, 0.0, 0.0)?;
                                StageResult::Done
                            }
                        },
                    }
                }
            }
            Stage::Reverse {
                from,
                distance_m,
                elapsed,
            } => {
                *elapsed += dt;
                if est.p_m.truncate().distance(*from) >= *distance_m || *elapsed > REVERSE_TIMEOUT_SECS {
                    ctx.world.command_drive(agent, 0.0, 0.0)?;
                    StageResult::Done
                } else {
                    ctx.world.command_drive(agent, -0.5, 0.0)?;
                    StageResult::Running
                }
            }
            Stage::Approach {
                colour,
                standoff,
                heading,
                elapsed,
            } => {
                *elapsed += dt;
                let left = standoff.distance(est.p_m.truncate());
                let toward =
                    (*standoff - est.p_m.truncate()).dot(DVec2::from_angle(crate::bricks::brick_yaw(&est)));
                if left < 0.03 || toward <= 0.0 || *elapsed > 30.0 {
                    ctx.world.command_drive(agent, 0.0, 0.0)?;
                    StageResult::Done
                } else {
                    if ctx.now >= self.next_frame {
                        self.next_frame =
                            ctx.now + 1.0 / self.model.cameras.first().map_or(15.0, |c| c.rate_hz);
                        let cam = CameraId::new(agent, "front");
                        let gains = &self.model.front_pd;
                        let (v, w) = match ctx.perception.front(ctx.world, &cam, *colour)? {
                            Some(d) => {
                                let e_cx = d.centre_px.x - f64::from(self.model.cameras[0].width_px) / 2.0;
                                let v = gains.kp_v * (gains.desired_area_px - d.area_px);
                                // The image's x grows to the right; a positive yaw rate turns left.
                                let w = -self.pd_yaw.update(e_cx);
                                *control = ControlSample {
                                    e_cx_px: e_cx,
                                    e_area_px: d.area_px - gains.desired_area_px,
                                    cmd_v_mps: [v, 0.0, 0.0],
                                    cmd_yaw_rate_rad_s: w,
                                    seen: true,
                                    ..ControlSample::default()
                                };
                                (v, w)
                            }
                            None => {
                                control.seen = false;
                                (0.2, 0.0)
                            }
                        };
                        // Never past the stand-off the layout gives, and gently near it.
                        let v = v.clamp(0.05, 0.5).min(0.8 * left);
                        let w = if left < APPROACH_HOLD_M {
                            2.0 * wrap_angle(*heading - crate::bricks::brick_yaw(&est))
                        } else {
                            w.clamp(-0.3, 0.3)
                        };
                        ctx.world.command_drive(agent, v, w)?;
                    }
                    StageResult::Running
                }
            }
            Stage::Arm {
                to,
                up_m,
                started,
                elapsed,
            } => {
                *elapsed += dt;
                if !*started {
                    *started = true;
                    let (to, up) = (*to, *up_m);
                    if self.slip_armed && matches!(to, Target::Drop) && up < 0.1 {
                        // The injected slip: the magnet lets go before the brick is down.
                        self.slip_armed = false;
                        ctx.world.set_magnet(agent, false)?;
                        let at = est.transform_point(self.drop.map_or(DVec3::ZERO, |d| d.0));
                        self.slipped = Some(at);
                    }
                    // One of the arm's ways there (`World::command_arm_line_chassis`); a height
                    // the arm cannot reach is lowered, 5 cm at a time, down to 15 cm over a pile
                    // or the deck (where it clears the bricks beside), 5 cm over the drop (the
                    // wall's top is level), or the height asked, if lower.
                    let floor = match to {
                        Target::Drop => DROP_APPROACH_FLOOR_M,
                        Target::Looked | Target::Deck(_) => PICK_LIFT_FLOOR_M,
                    }
                    .min(up);
                    // Ways that keep a held brick clear of all that stands near first, at any
                    // of those heights; then ways that keep it clear of the walls only.
                    let mut result = StageResult::Failed(FailReason::PlaceAborted);
                    'ways: for strict in [true, false] {
                        for h in lowered_heights(up, floor) {
                            let targets = self.face_targets(ctx.world, agent, to, h)?;
                            if targets.is_empty() {
                                break;
                            }
                            for (p, yaw) in targets {
                                match ctx.world.command_arm_line_chassis(agent, p, yaw, strict) {
                                    Ok(()) => {
                                        result = StageResult::Running;
                                        break 'ways;
                                    }
                                    Err(SimError::Arm { .. }) => {}
                                    Err(e) => return Err(e),
                                }
                            }
                        }
                    }
                    result
                } else if !ctx.world.arm_moving(agent)? {
                    StageResult::Done
                } else {
                    StageResult::Running
                }
            }
            Stage::LookPick {
                colour,
                expected,
                plate_offset_m,
                expected_yaw,
                started,
                elapsed,
            } => {
                *elapsed += dt;
                if !*started {
                    *started = true;
                    let yaw = *expected_yaw - crate::bricks::brick_yaw(&est);
                    let at = est.inverse_transform_point(*expected);
                    // As high as the arm reaches, for the widest view.
                    let reached = PICK_LOOK_HEIGHTS_M.iter().any(|h| {
                        ctx.world
                            .command_arm_face_down_chassis(agent, at + DVec3::Z * *h, yaw)
                            .is_ok()
                    });
                    if reached {
                        StageResult::Running
                    } else {
                        StageResult::Failed(FailReason::NotFound)
                    }
                } else if ctx.world.arm_moving(agent)? {
                    StageResult::Running
                } else {
                    let colour = *colour;
                    let offset = *plate_offset_m;
                    match locate_plate(ctx, agent, colour, &chassis)? {
                        Some(mut found) => {
                            // The plate's height is ranged from its apparent size, and a plate
                            // seen smaller than it is (cut by the frame's edge) reads too far:
                            // gripped there, the arm would press the brick into the ground (seed
                            // 20: 7 cm, and the brick was flung out of it). No lower than the
                            // layout puts it, less a margin.
                            let floor = chassis.inverse_transform_point(*expected).z - PICK_RANGE_SLACK_M;
                            found.0.z = found.0.z.max(floor);
                            self.looked = Some(found);
                            self.holding = Some(colour);
                            // The brick's centre lies along its axis, away from the chassis.
                            let axis = DVec2::from_angle(found.1);
                            let away = if axis.dot(found.0.truncate()) >= 0.0 {
                                1.0
                            } else {
                                -1.0
                            };
                            self.grip_offset = DVec2::new(away * offset, 0.0);
                            StageResult::Done
                        }
                        None if *elapsed > 6.0 => StageResult::Failed(FailReason::NotFound),
                        None => StageResult::Running,
                    }
                }
            }
            Stage::LookPlace {
                slot,
                reference,
                started,
                samples,
                elapsed,
            } => {
                *elapsed += dt;
                let s = ctx.layout.slot(*slot).clone();
                let nominal_ref =
                    nominal_reference(ctx.world, ctx.layout, s.wall, s.run, s.layer, *reference);
                if !*started {
                    *started = true;
                    let at = est.inverse_transform_point(nominal_ref);
                    // Along the run either way: first the one that leaves the wrist the more
                    // room for the move down to the drop, which keeps the look's heading.
                    let run_yaw = s.pose.yaw_rad - crate::bricks::brick_yaw(&est);
                    let mut yaws = Vec::new();
                    for yaw in [run_yaw, wrap_angle(run_yaw + std::f64::consts::PI)] {
                        let wind =
                            Self::wrist_wind(ctx.world.ugv(agent)?, at + DVec3::Z * LOOK_HEIGHT_M, yaw);
                        yaws.push((wind.unwrap_or(f64::INFINITY), yaw));
                    }
                    yaws.sort_by(|a, b| a.0.total_cmp(&b.0));
                    // As high as the arm reaches over the reference, for the widest view, and
                    // clear of the bricks it laid around it: the layers above stand there already
                    // where their supports were laid first, and an arm pressing on them knocks
                    // them off.
                    let near = nominal_ref.truncate();
                    let clear_up =
                        wall_top_near(ctx.world, ctx.layout, &self.laid, near, LOOK_CLEAR_RADIUS_M)
                            .map_or(0.0, |top| top + LOOK_CLEARANCE_M - nominal_ref.z);
                    let heights = [clear_up.max(LOOK_HEIGHT_M), LOOK_HEIGHT_M, 0.28, 0.22, 0.16];
                    // Over the reference, or short of it towards the arm's base, the reference
                    // then off the middle of the view but in it: high over a tall stack, or
                    // at the edge of the reach, the point over it is out of the arm's reach.
                    let towards_arm = (self.model.arm.mount_xyz_m.truncate() - at.truncate())
                        .normalize_or_zero()
                        .extend(0.0);
                    let reached = [true, false].into_iter().any(|strict| {
                        heights.iter().filter(|h| **h >= clear_up).any(|h| {
                            LOOK_SHIFTS_M
                                .iter()
                                .filter(|shift| **shift <= LOOK_SHIFT_PER_HEIGHT * *h)
                                .any(|shift| {
                                    yaws.iter().any(|(_, yaw)| {
                                        let over = at + towards_arm * *shift + DVec3::Z * *h;
                                        ctx.world
                                            .command_arm_line_chassis(agent, over, *yaw, strict)
                                            .is_ok()
                                    })
                                })
                        })
                    });
                    if !reached {
                        // Out of reach to look: place by the layout and the GPS alone.
                        *elapsed = 1e9;
                    }
                    StageResult::Running
                } else if ctx.world.arm_moving(agent)? && *elapsed < 1e8 {
                    StageResult::Running
                } else {
                    let target = PlaceTarget {
                        wall: s.wall,
                        run: s.run,
                        layer: s.layer,
                    };
                    if *elapsed < 1e8
                        && let Some(d) =
                            ctx.perception
                                .place(ctx.world, &CameraId::new(agent, "arm"), target)?
                    {
                        samples.push((d.point_body_m, d.yaw_body_rad));
                    }
                    if samples.len() >= 5 || *elapsed > 4.0 {
                        let nominal_c = est.inverse_transform_point(nominal_ref);
                        let slot_c = est.inverse_transform_point(s.pose.p_m);
                        let run_yaw_c = s.pose.yaw_rad - crate::bricks::brick_yaw(&est);
                        let (shift, yaw) = if samples.is_empty() {
                            (DVec3::ZERO, run_yaw_c)
                        } else {
                            let n = samples.len() as f64;
                            let p = samples.iter().map(|s| s.0).sum::<DVec3>() / n;
                            let (c, sn) = samples
                                .iter()
                                .fold((0.0, 0.0), |(c, s), x| (c + x.1.cos(), s + x.1.sin()));
                            ((p - nominal_c) * DVec3::new(1.0, 1.0, 0.0), sn.atan2(c))
                        };
                        let h = ctx.world.mission().bricks.get(s.colour).height_m;
                        let top = slot_c + shift + DVec3::Z * (h / 2.0);
                        self.drop = Some((top, nearest_heading(yaw, 0.0)));
                        StageResult::Done
                    } else {
                        StageResult::Running
                    }
                }
            }
            Stage::CheckPlace { slot, colour, looks } => {
                // Let go over the slot: laid or fallen, no longer carried.
                self.unstowed = None;
                let cam = CameraId::new(agent, "arm");
                let blob = ctx.perception.pick(ctx.world, &cam, Some(*colour))?;
                *looks += 1;
                // A frame can miss what is there: only several in a row say it is gone.
                if blob.is_none() && *looks < CHECK_LOOKS {
                    StageResult::Running
                } else {
                    if let Some((top, yaw)) = self.drop {
                        // The arm's pose on the chassis is known exactly from its joints; the
                        // chassis is where the vehicle estimates it is.
                        let (camera, optical_true) = ctx.world.camera(&cam)?;
                        let chassis_true = ctx.world.vehicle_frame(agent)?;
                        let optical = est.compose(&chassis_true.inverse().compose(&optical_true));
                        let let_go = super::LetGo {
                            colour: *colour,
                            top_m: est.transform_point(top),
                            yaw_rad: yaw + crate::bricks::brick_yaw(&est),
                        };
                        // On the arena's floor, it knows its own height.
                        self.look = super::look_at_place(ctx.world, &camera, &optical, blob, &let_go, 0.0);
                        if matches!(self.look, Some(PlaceLook::OnWall { .. }) | None) {
                            self.laid.insert(*slot);
                        }
                    }
                    StageResult::Done
                }
            }
            Stage::Magnet { on, elapsed } => {
                if *elapsed == 0.0 {
                    ctx.world.set_magnet(agent, *on)?;
                }
                *elapsed += dt;
                if *elapsed >= 0.3 {
                    StageResult::Done
                } else {
                    StageResult::Running
                }
            }
            Stage::WaitHold { elapsed } => {
                *elapsed += dt;
                match ctx.world.magnet_status(agent)? {
                    MagnetStatus::Holding { .. } => StageResult::Done,
                    MagnetStatus::Failed { .. } => StageResult::Failed(FailReason::AttachFailed),
                    _ if *elapsed > 1.5 => StageResult::Failed(FailReason::AttachFailed),
                    _ => StageResult::Running,
                }
            }
            Stage::CheckStowed { slot, colour } => {
                let (slot, colour) = (*slot, *colour);
                let clamped = ctx
                    .world
                    .ugv(agent)?
                    .deck
                    .get(slot as usize)
                    .is_some_and(Option::is_some);
                self.grip_offset = DVec2::ZERO;
                self.holding = None;
                self.unstowed = None;
                if clamped {
                    self.deck[slot as usize] = Some(colour);
                    StageResult::Done
                } else {
                    self.deck[slot as usize] = None;
                    StageResult::Failed(FailReason::Aborted)
                }
            }
            Stage::Unstowed { slot } => {
                self.holding = self.deck[*slot as usize].take();
                self.unstowed = self.holding.map(|c| (*slot, c));
                self.deck_misses[*slot as usize] = 0;
                StageResult::Done
            }
            Stage::ChooseDeckPlate { slot } => {
                let k = *slot;
                self.choose_deck_plate(ctx.world, agent, k)?;
                StageResult::Done
            }
            Stage::Home { started } => {
                if !*started {
                    *started = true;
                    ctx.world.command_arm_joints(agent, HOME_RAD)?;
                    StageResult::Running
                } else if ctx.world.arm_moving(agent)? {
                    StageResult::Running
                } else {
                    StageResult::Done
                }
            }
        };
        match result {
            StageResult::Running => Ok(StageResult::Running),
            StageResult::Done => {
                self.stages.pop_front();
                self.pd_yaw.reset();
                if let Some(at) = self.slipped.take() {
                    self.stages.clear();
                    ctx.world.command_arm_joints(agent, HOME_RAD)?;
                    return Ok(StageResult::Failed(FailReason::BrickSlipped {
                        dropped_at_m: at,
                        intact: true,
                        in_slot: false,
                    }));
                }
                Ok(match (self.stages.is_empty(), self.failing) {
                    (false, _) => StageResult::Running,
                    (true, Some(reason)) => {
                        self.failing = None;
                        StageResult::Failed(reason)
                    }
                    (true, None) => StageResult::Done,
                })
            }
            StageResult::Failed(reason) => {
                self.stages.clear();
                if std::mem::take(&mut self.picking_from_here) {
                    self.approach_next_pick = true;
                }
                if std::mem::take(&mut self.placing_from_here) {
                    self.drive_next_place = true;
                }
                let held = matches!(ctx.world.magnet_status(agent)?, MagnetStatus::Holding { .. });
                if let Some((k, colour)) = self.unstowed
                    && held
                    && self.failing.is_none()
                {
                    // A place given up with the brick in the gripper: it goes back to its
                    // fixture first (the arm is over the wall or beside the chassis, and let go
                    // there it would fall).
                    self.failing = Some(reason);
                    self.stages.extend(restow_stages(k, colour));
                    return Ok(StageResult::Running);
                }
                let reason = self.failing.take().unwrap_or(reason);
                if reason == FailReason::AttachFailed
                    && let Some(k) = self.placing_from.map(|k| k as usize)
                    && self.deck[k].is_some()
                {
                    self.deck_misses[k] += 1;
                    if self.deck_misses[k] >= DECK_MISS_LIMIT {
                        self.deck[k] = None;
                        self.deck_stuck[k] = true;
                    }
                }
                // What the gripper holds is let go where it is.
                self.unstowed = None;
                ctx.world.set_magnet(agent, false)?;
                ctx.world.command_drive(agent, 0.0, 0.0)?;
                ctx.world.command_arm_joints(agent, HOME_RAD)?;
                Ok(StageResult::Failed(reason))
            }
        }
    }
}

/// The stages that put a deck brick of `colour` held in the gripper back in fixture `k`.
fn restow_stages(k: u32, colour: Colour) -> [Stage; 5] {
    [
        Stage::arm(Target::Deck(k), 0.3),
        Stage::arm(Target::Deck(k), 0.01),
        Stage::magnet(false),
        Stage::Home { started: false },
        Stage::CheckStowed { slot: k, colour },
    ]
}

/// What a task that could not be planned (no brick of the colour on the deck, no base pose)
/// ends with, given whether a deck fixture is free.
fn unplanned(kind: &TaskKind, fixture_free: bool) -> Result<(), FailReason> {
    match kind {
        TaskKind::Place { .. } => Err(FailReason::PlaceAborted),
        // A full deck, not a missing brick (that is found out on the way).
        TaskKind::Pick { .. } if !fixture_free => Err(FailReason::Aborted),
        TaskKind::Pick { .. } => Err(FailReason::NotFound),
        _ => Ok(()),
    }
}

/// The heights an arm stage tries for a target `up_m` over it that the arm cannot reach: that
/// one, then 5 cm lower at a time down to `floor_m`.
pub(super) fn lowered_heights(up_m: f64, floor_m: f64) -> impl Iterator<Item = f64> {
    std::iter::successors(Some(up_m), |h| Some(h - 0.05)).take_while(move |h| *h >= floor_m - 1e-9)
}

/// Which end of a brick lying at `pose` is nearer `from`: 1 for the one along its heading, -1
/// for the other.
fn nearer_end(pose: &Pose3, from: DVec2) -> f64 {
    if (from - pose.xy()).dot(DVec2::from_angle(pose.yaw_rad)) < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// The plate of a pile brick the arm takes, seen from `from`: the one nearest the brick's end
/// towards it. Its top face's centre, and how far it lies off the brick's centre.
fn pick_plate(world: &World, colour: Colour, pose: &Pose3, from: DVec2) -> (DVec3, f64) {
    let t = world.mission().bricks.get(colour);
    let axis = DVec2::from_angle(pose.yaw_rad);
    let end = nearer_end(pose, from);
    let plate = t
        .plates
        .iter()
        .map(|p| p.offset_m)
        .min_by(|a, b| (a * end).total_cmp(&(b * end)).reverse())
        .unwrap_or(0.0);
    let top = (pose.xy() + axis * plate).extend(pose.p_m.z + t.height_m / 2.0);
    (top, plate.abs())
}

/// The highest top of the slots in `laid` whose footprint comes within `radius_m` of `at` in
/// plan.
fn wall_top_near(
    world: &World,
    layout: &Layout,
    laid: &BTreeSet<SlotId>,
    at: DVec2,
    radius_m: f64,
) -> Option<f64> {
    let bricks = &world.mission().bricks;
    laid.iter()
        .map(|id| layout.slot(*id))
        .filter(|s| {
            let t = bricks.get(s.colour);
            let local = DVec2::from_angle(-s.pose.yaw_rad).rotate(at - s.pose.p_m.truncate());
            let outside = (local.abs() - DVec2::new(t.length_m, t.width_m) / 2.0).max(DVec2::ZERO);
            outside.length() <= radius_m
        })
        .map(|s| s.pose.p_m.z + bricks.get(s.colour).height_m / 2.0)
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::colour::WallKind;
    use mason_planner::mission::Mission;

    #[test]
    fn long_bricks_on_the_deck_widen_the_clearance_routes_keep() {
        let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let agent = AgentId::new("ugv1");
        let Some(mason_planner::mission::VehicleModel::Ugv(model)) = world.mission().model(&agent) else {
            panic!("no ugv1")
        };
        let mut m = UgvMachine::new(model.clone());
        let clearance = |m: &UgvMachine| m.clearance(&world, &agent).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(clearance(&m), ROUTE_CLEARANCE_M);
        // A short brick lies within the chassis' turning circle.
        m.deck[0] = Some(Colour::Red);
        assert_eq!(clearance(&m), ROUTE_CLEARANCE_M);
        // An orange one stands out 0.8 m behind it, and a turn on the spot sweeps its end round.
        m.deck[1] = Some(Colour::Orange);
        let wide = clearance(&m);
        assert!(wide > 1.4 && wide < 1.6, "{wide}");
        // So a point 1.2 m beyond the end of the orange run is on a route for the bare chassis,
        // and not with the orange brick on the deck.
        let run = world
            .layout()
            .runs
            .iter()
            .find(|r| r.wall == WallKind::Ugv && r.number == 2)
            .unwrap_or_else(|| panic!("no run 2"));
        let beyond = run.point(run.length_m + 1.2, 0.0).truncate();
        assert!(m.grid(&world, ROUTE_CLEARANCE_M).is_free(beyond));
        assert!(!m.grid(&world, wide).is_free(beyond));
    }

    #[test]
    fn the_arm_looks_from_above_the_bricks_it_laid_around_the_reference() {
        let world = World::new(&Mission::default()).unwrap_or_else(|e| panic!("{e}"));
        let layout = world.layout();
        let bricks = &world.mission().bricks;
        let top = |s: &mason_planner::layout::Slot| s.pose.p_m.z + bricks.get(s.colour).height_m / 2.0;
        let run: Vec<_> = layout
            .slots
            .iter()
            .filter(|s| s.wall == WallKind::Ugv && s.run == 1)
            .collect();
        let first = run[0];
        let at = first.pose.p_m.truncate();
        // Nothing laid: nothing to keep above.
        assert_eq!(wall_top_near(&world, layout, &BTreeSet::new(), at, 0.3), None);
        // The whole run laid: over its first brick, the highest layer that reaches there.
        let laid: BTreeSet<SlotId> = run.iter().map(|s| s.id).collect();
        let highest = run.iter().map(|s| top(s)).fold(f64::MIN, f64::max);
        let near = wall_top_near(&world, layout, &laid, at, 0.3).unwrap_or_else(|| panic!("laid slots"));
        assert!(near > top(first) + 0.1, "{near} against {}", top(first));
        assert!((near - highest).abs() < 1e-9, "{near} against {highest}");
        // Far from the wall, nothing.
        assert_eq!(
            wall_top_near(&world, layout, &laid, DVec2::new(-50.0, -50.0), 0.3),
            None
        );
    }
}
