//! The look down after a place: up a little over the drop, then the down camera judges where
//! the brick came to rest; and a brick that slipped from the gripper, found and looked for
//! before the place is reported.

use glam::DVec3;
use mason_planner::colour::Colour;
use mason_planner::messages::{FailReason, PlaceLook, TaskKind};
use mason_planner::mission::AgentId;

use super::{Stage, UavMachine};
use crate::convert::Frame;
use crate::magnet::MagnetStatus;
use crate::onboard::look::{CHECK_LOOKS, LetGo, at_height, fallen_at, look_at_place};
use crate::onboard::pd::Pd;
use crate::onboard::shared::reached;
use crate::onboard::{Ctx, StageResult};
use crate::perception::CameraId;
use crate::uav::UavSetpoint;
use crate::world::{SimError, World};

/// After letting go, the UAV rises this far over the drop and looks down at the brick.
pub const CHECK_RISE_M: f64 = 0.6;
/// ... for at most this long.
pub const CHECK_SECS: f64 = 2.0;
/// The farthest off its slot in plan a slipped brick seen on the wall may lie and be built
/// upon: half the scoring's default tolerance. A brick that fell into its channel lies about
/// where it should; one seen further off rides on its neighbour or the channel's edge, propped
/// up by as much as half its height, which the look cannot tell by height (that comes from the
/// GPS fix, trusted to [`crate::onboard::look::HEIGHT_SIGMAS`] sigmas). Built upon, the bricks
/// laid over it would not lie in their slots either, and the station's picture would differ
/// from the wall (`a_comm_loss_a_failed_pick_and_place_and_a_crash_are_handled_and_the_trial_goes_on`).
pub const SLIPPED_LYING_M: f64 = 0.05;

/// A brick that left the gripper before the vehicle let it go, and the look down that follows
/// (a [`Stage::Check`]): did it come to rest in its slot anyway, or where on the ground is it?
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Slip {
    /// The GPS fix when the vehicle found its gripper empty.
    at_m: DVec3,
    /// Whether the look is the one planned over the slot (the brick may lie in it), or one
    /// from where the vehicle was (it slipped on the way).
    over_slot: bool,
}

impl UavMachine {
    /// The injected slip when it is due, and a brick that left the gripper on the way: a slip,
    /// whatever the stage (but the release), noted where the GPS fix puts the vehicle.
    pub(super) fn notice_slip(&mut self, ctx: &mut Ctx<'_>, agent: &AgentId) -> Result<(), SimError> {
        if self.slip_due() {
            // The injected slip: the magnet lets go on the way down to the drop.
            self.slip_armed = false;
            ctx.world.release_now(agent)?;
        }
        // A brick that left the gripper on the way is a slip, whatever the stage.
        let holding = matches!(ctx.world.magnet_status(agent)?, MagnetStatus::Holding { .. });
        if self.carrying.is_some() && !holding && !matches!(self.stages.front(), Some(Stage::Release { .. }))
        {
            self.carrying = None;
            let at = ctx.world.gps_fix(agent)?;
            self.slipped_at.get_or_insert(at);
        }
        Ok(())
    }

    /// A slip noticed during a place: the magnet off, and the look for the brick planned
    /// (see [`UavMachine::look_for_slipped`]).
    pub(super) fn look_for_slip(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        kind: &TaskKind,
        est: &Frame,
    ) -> Result<(), SimError> {
        if let Some(at_m) = self.slipped_at.take()
            && let TaskKind::Place { colour, .. } | TaskKind::Stage { colour, .. } = kind
        {
            // The release the look skips past would have turned the magnet off.
            ctx.world.set_magnet(agent, false)?;
            self.look_for_slipped(at_m, *colour, est, ctx.world);
        }
        Ok(())
    }

    /// The look down after letting go, or after a slip.
    pub(super) fn check(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Check {
            drop,
            colour,
            top_z,
            yaw_rad,
            elapsed,
            looks,
            slipped,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a Check stage here");
        };
        *elapsed += dt;
        let look_from = *drop + DVec3::Z * CHECK_RISE_M;
        ctx.world.command_uav(
            agent,
            UavSetpoint::Position {
                p_m: look_from,
                yaw_rad: crate::bricks::brick_yaw(&est),
            },
        )?;
        let there = reached(est.p_m, look_from, 0.15);
        if there || *elapsed > CHECK_SECS {
            let cam = CameraId::new(agent, "down");
            let blob = ctx.perception.pick(ctx.world, &cam, Some(*colour))?;
            *looks += 1;
            // A frame can miss what is there: only several in a row say it is gone.
            if blob.is_some() || *looks >= CHECK_LOOKS {
                let let_go = LetGo {
                    colour: *colour,
                    top_m: drop.truncate().extend(*top_z),
                    yaw_rad: *yaw_rad,
                };
                let (camera, _) = ctx.world.camera(&cam)?;
                let optical = est.compose(&camera.mount);
                // Its height is the GPS fix's.
                let sigma = ctx.world.mission().simulation.gps_sigma_z_m;
                let over_slot = slipped.is_none_or(|s| s.over_slot);
                let look = if over_slot {
                    look_at_place(ctx.world, &camera, &optical, blob, &let_go, sigma)
                } else {
                    None
                };
                // A slipped brick seen on the wall but further off its slot in plan than
                // one lying in its channel can be is propped on what is beside it.
                let propped = slipped.is_some()
                    && matches!(look, Some(PlaceLook::OnWall { offset_m }) if offset_m > SLIPPED_LYING_M);
                if let Some(slip) = *slipped
                    && (propped || !matches!(look, Some(PlaceLook::OnWall { .. })))
                {
                    // Not in its slot: where its plate's ray meets the top of a brick
                    // lying on the ground, if it was seen there; where the vehicle was,
                    // and not to be picked again, if not.
                    let brick = ctx.world.mission().bricks.get(*colour);
                    let (h, half_length) = (brick.height_m, brick.length_m / 2.0);
                    let seen = blob.and_then(|b| fallen_at(ctx.world, &camera, &optical, &b, *colour));
                    // Seen neither lying in the slot nor on the ground, but over the
                    // slot: propped askew on the wall where it should lie.
                    let in_slot = propped
                        || slip.over_slot
                            && seen.is_none()
                            && blob.is_some_and(|b| {
                                at_height(&camera, &optical, b.centre_px, *top_z)
                                    .is_some_and(|p| p.distance(drop.truncate()) <= half_length)
                            });
                    let dropped_at_m = match seen {
                        Some(at) => at.extend(h / 2.0),
                        None if in_slot => drop.truncate().extend(*top_z - h / 2.0),
                        None => slip.at_m.truncate().extend(h / 2.0),
                    };
                    self.stages.clear();
                    return Ok(StageResult::Failed(FailReason::BrickSlipped {
                        dropped_at_m,
                        intact: seen.is_some(),
                        in_slot,
                    }));
                }
                // Laid, or slipped and came to rest in its slot all the same: the look
                // goes to the station with the place.
                self.look = look;
                return self.advance();
            }
        }
        Ok(StageResult::Running)
    }

    /// The brick of `colour` left the gripper, at `at_m`, during a place: before the place's
    /// report, the vehicle looks down where the place's look was planned (it may have come to
    /// rest in its slot), or, where it slipped on the way, from where it is.
    fn look_for_slipped(&mut self, at_m: DVec3, colour: Colour, est: &Frame, world: &World) {
        self.hold = None;
        let planned = self.stages.iter().position(|s| matches!(s, Stage::Check { .. }));
        match planned {
            Some(i) => {
                self.stages.drain(..i);
            }
            None => {
                let h = world.mission().bricks.get(colour).height_m;
                self.stages.clear();
                self.stages.push_back(Stage::Check {
                    drop: est.p_m - DVec3::Z * CHECK_RISE_M,
                    colour,
                    top_z: h,
                    yaw_rad: crate::bricks::brick_yaw(est),
                    elapsed: 0.0,
                    looks: 0,
                    slipped: None,
                });
            }
        }
        if let Some(Stage::Check { slipped, .. }) = self.stages.front_mut() {
            *slipped = Some(Slip {
                at_m,
                over_slot: planned.is_some(),
            });
        }
        self.pd.iter_mut().for_each(Pd::reset);
        self.next_frame = 0.0;
    }
}
