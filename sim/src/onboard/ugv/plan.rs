//! The plan of each UGV task: whether it is made from where the chassis stands, the back-out
//! from a stand-off, the route and approach to a pile brick and the stages of its pick onto the
//! deck, the route to a base pose beside the wall and the stages of a place.

use glam::{DVec2, DVec3};
use mason_planner::colour::Colour;
use mason_planner::geometry::{Pose2, Pose3};
use mason_planner::layout::SlotId;
use mason_planner::messages::{PlaceReference, TaskKind};
use mason_planner::mission::AgentId;

use super::geometry::{self, BasePose, base_pose};
use super::pick::PICK_GRIP_HEIGHTS_M;
use super::{LOOK_HEIGHT_M, Stage, Target, UgvMachine};
use crate::convert::Frame;
use crate::onboard::shared::nominal_reference;
use crate::world::{SimError, World};

/// Gap kept between the bumper and a pile's brick ends at the end of the approach.
pub const PILE_STANDOFF_M: f64 = 0.08;
/// Where the front-camera approach starts, before the stand-off.
pub const APPROACH_RUN_M: f64 = 1.5;
/// How far the UGV backs out of a stand-off before it routes anywhere, at least.
pub const BACK_OUT_M: f64 = 1.2;
/// The farthest it backs out: on from [`BACK_OUT_M`] until it is clear of every run and pile
/// by the routes' clearance, or this far.
pub const BACK_OUT_MAX_M: f64 = 6.0;

impl UgvMachine {
    pub(super) fn plan(
        &mut self,
        world: &mut World,
        agent: &AgentId,
        kind: &TaskKind,
    ) -> Result<(), SimError> {
        self.stages.clear();
        self.slipped = None;
        self.look = None;
        self.placing_from = None;
        self.failing = None;
        let est = Self::estimate(world, agent)?;
        let mut here = est.p_m.truncate();
        let stay = self.stays(world, kind, &est);
        self.picking_from_here = stay && matches!(kind, TaskKind::Pick { .. });
        self.placing_from_here = stay && matches!(kind, TaskKind::Place { .. });
        if matches!(kind, TaskKind::Place { .. }) && !stay {
            self.drive_next_place = false;
        }
        if matches!(kind, TaskKind::Pick { .. }) && !stay {
            self.approach_next_pick = false;
        }
        let clearance = self.clearance(world, agent)?;
        if !stay {
            here = self.back_out(world, &est, here, clearance);
        }
        match kind {
            TaskKind::Pick { colour, pose, .. } => {
                self.plan_pick(world, *colour, pose, here, clearance, stay)
            }
            TaskKind::Place {
                slot,
                colour,
                reference,
                ..
            } => self.plan_place(world, agent, *slot, *colour, *reference, here, clearance, stay)?,
            TaskKind::ReturnHome { position_m, .. } => {
                let path = self.route(world, clearance, here, *position_m, *position_m);
                self.stages.push_back(Stage::Drive {
                    path,
                    final_yaw: None,
                    turning: false,
                    elapsed: 0.0,
                });
            }
            // Staging is a UAV's task: the station sends a UGV none.
            TaskKind::Explore { .. } | TaskKind::Stage { .. } => {}
        }
        Ok(())
    }

    /// Whether the task is made from where the chassis stands. A place the arm reaches from
    /// there (beside the slot it laid the last brick in, on the same run) is: no backing out, no
    /// drive. So is a pick the arm reaches from where the last pick left it (the next brick of a
    /// pile's level): the seed's front-camera approach is made to the first brick of a visit.
    fn stays(&self, world: &World, kind: &TaskKind, est: &Frame) -> bool {
        let here = est.p_m.truncate();
        let chassis = Pose2::new(here, crate::bricks::brick_yaw(est));
        match kind {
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
                let plate = pick_plate(world, *colour, pose, here).top_m;
                geometry::picks_from_here(&self.model, plate, pose.yaw_rad, &chassis)
            }
            _ => false,
        }
    }

    /// Close to a pile or a wall (after a pick or a place), the chassis backs out before routing:
    /// at least [`BACK_OUT_M`], and on until the routes' `clearance_m` round every run and pile,
    /// for a turn on the spot nearer than that sweeps the chassis' corners, and the ends of the
    /// long bricks on its deck, into what it backed away from (alongside a run, the end of a long
    /// brick just laid). Where the route then starts.
    fn back_out(&mut self, world: &World, est: &Frame, here: DVec2, clearance_m: f64) -> DVec2 {
        if self.grid(world, clearance_m).is_free(here) {
            return here;
        }
        let behind = -DVec2::from_angle(crate::bricks::brick_yaw(est));
        let mut back = BACK_OUT_M;
        while back < BACK_OUT_MAX_M && !self.grid(world, clearance_m).is_free(here + behind * back) {
            back += 0.1;
        }
        self.stages.push_back(Stage::Reverse {
            from: here,
            distance_m: back,
            elapsed: 0.0,
        });
        here + behind * back
    }

    /// A pick's stages from `here`: unless it `stay`s, a route to the approach and the seed's
    /// front-camera approach to the brick's nearer end; then the look, the grip, and the brick
    /// onto a free deck fixture. None without a usable fixture free.
    fn plan_pick(
        &mut self,
        world: &World,
        colour: Colour,
        pose: &Pose3,
        here: DVec2,
        clearance_m: f64,
        stay: bool,
    ) {
        let clearance = clearance_m;
        let PilePlate {
            top_m: expected,
            offset_m: plate,
        } = pick_plate(world, colour, pose, here);
        if !stay {
            // Approach the brick's nearer end, facing along it.
            let t = world.mission().bricks.get(colour);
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
                colour,
                standoff,
                heading: heading.to_angle(),
                elapsed: 0.0,
            });
        }
        // No usable fixture free (one written off): the pick is not started.
        let Some(slot) = self.free_fixture() else {
            self.stages.clear();
            return;
        };
        self.stages.extend([
            Stage::LookPick {
                colour,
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
            Stage::stow(slot),
            Stage::Home { started: false },
            Stage::CheckStowed { slot, colour },
        ]);
    }

    /// A place's stages from `here`: unless it `stay`s, a route to a base pose beside the wall;
    /// then the look at the wall, the brick off the deck, the drop and the look at the brick
    /// let go. None without a brick of the colour on the deck, or without a base pose.
    #[allow(clippy::too_many_arguments)]
    fn plan_place(
        &mut self,
        world: &World,
        agent: &AgentId,
        slot: SlotId,
        colour: Colour,
        reference: PlaceReference,
        here: DVec2,
        clearance_m: f64,
        stay: bool,
    ) -> Result<(), SimError> {
        let clearance = clearance_m;
        // The fixture of that colour with the fewest failed attaches (a brick that sits
        // badly in its fixture is tried again only after the others).
        let Some(k) = (0..self.deck.len())
            .filter(|k| self.deck[*k] == Some(colour))
            .min_by_key(|k| self.deck_misses[*k])
        else {
            // Nothing to place: not started (nor backed out first).
            self.stages.clear();
            return Ok(());
        };
        self.placing_from = Some(k as u32);
        if !stay {
            let Some(BasePose {
                chassis: base,
                entry_m: entry,
            }) = base_pose(
                world,
                &self.model,
                slot,
                self.place_grip(world, colour),
                self.overhang(world, agent)?,
            )
            else {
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
                slot,
                reference,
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
                slot,
                colour,
                looks: 0,
            },
            Stage::Home { started: false },
        ]);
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

/// The plate of a pile brick the arm takes ([`pick_plate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct PilePlate {
    /// Its top face's centre.
    top_m: DVec3,
    /// How far it lies off the brick's centre.
    offset_m: f64,
}

/// The plate of a pile brick the arm takes, seen from `from`: the one nearest the brick's end
/// towards it.
fn pick_plate(world: &World, colour: Colour, pose: &Pose3, from: DVec2) -> PilePlate {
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
    PilePlate {
        top_m: top,
        offset_m: plate.abs(),
    }
}
