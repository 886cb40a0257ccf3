//! The arm's stages: the gripper face to a height over a target (lowered where the arm cannot
//! reach it), the magnet on or off, the wait for it to hold, and the arm back home.

use glam::DVec3;
use mason_planner::messages::FailReason;
use mason_planner::mission::AgentId;

use super::{FacePose, Stage, Target, UgvMachine};
use crate::convert::Frame;
use crate::magnet::MagnetStatus;
use crate::onboard::{Ctx, StageResult};
use crate::ugv::arm::HOME_RAD;
use crate::world::SimError;

/// The lowest the arm comes over a pile or the deck when it cannot reach the height asked (where
/// it clears the bricks beside).
pub const PICK_LIFT_FLOOR_M: f64 = 0.15;
/// The lowest the arm comes over a drop before it goes straight down, when it cannot reach
/// higher.
pub const DROP_APPROACH_FLOOR_M: f64 = 0.05;
/// How long the arm waits after switching the magnet on: the gripper goes on down with it on,
/// and the hold is waited for on the plate (`WaitHold`), so only the switch itself.
pub const MAGNET_ON_SECS: f64 = 0.05;
/// How long the arm waits over a brick it let go before it moves: the brick settles free of
/// the face.
pub const MAGNET_OFF_SECS: f64 = 0.3;

impl UgvMachine {
    /// The gripper face to its height over a target, by the first of the arm's ways there that
    /// it can take; the injected slip lets go on the way down to a drop.
    pub(super) fn arm_move(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        est: Frame,
    ) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Arm {
            to,
            up_m,
            started,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only an Arm stage here");
        };
        *elapsed += dt;
        Ok(if !*started {
            *started = true;
            let (to, up) = (*to, *up_m);
            if self.slip_armed && matches!(to, Target::Drop) && up < 0.1 {
                // The injected slip: the magnet lets go before the brick is down.
                self.slip_armed = false;
                ctx.world.set_magnet(agent, false)?;
                let at = est.transform_point(self.drop.map_or(DVec3::ZERO, |d| d.p_m));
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
                    for FacePose { p_m: p, yaw_rad: yaw } in targets {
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
        })
    }

    /// The magnet on or off, and a moment for it to take effect ([`MAGNET_ON_SECS`],
    /// [`MAGNET_OFF_SECS`]).
    pub(super) fn magnet(&mut self, ctx: &mut Ctx<'_>, agent: &AgentId) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::Magnet {
            on,
            into_fixture,
            elapsed,
        }) = self.stages.front_mut()
        else {
            unreachable!("step dispatches only a Magnet stage here");
        };
        if *elapsed == 0.0 {
            match into_fixture {
                Some(k) => ctx.world.stow(agent, *k)?,
                None => ctx.world.set_magnet(agent, *on)?,
            }
        }
        *elapsed += dt;
        let wait = if *on { MAGNET_ON_SECS } else { MAGNET_OFF_SECS };
        Ok(if *elapsed >= wait - 1e-9 {
            StageResult::Done
        } else {
            StageResult::Running
        })
    }

    /// Until the magnet holds, or reports it cannot.
    pub(super) fn wait_hold(&mut self, ctx: &mut Ctx<'_>, agent: &AgentId) -> Result<StageResult, SimError> {
        let dt = ctx.dt;
        let Some(Stage::WaitHold { elapsed }) = self.stages.front_mut() else {
            unreachable!("step dispatches only a WaitHold stage here");
        };
        *elapsed += dt;
        Ok(match ctx.world.magnet_status(agent)? {
            MagnetStatus::Holding { .. } => StageResult::Done,
            MagnetStatus::Failed { .. } => StageResult::Failed(FailReason::AttachFailed),
            _ if *elapsed > 1.5 => StageResult::Failed(FailReason::AttachFailed),
            _ => StageResult::Running,
        })
    }

    /// The arm to its home pose, and until it is there.
    pub(super) fn home(&mut self, ctx: &mut Ctx<'_>, agent: &AgentId) -> Result<StageResult, SimError> {
        let Some(Stage::Home { started }) = self.stages.front_mut() else {
            unreachable!("step dispatches only a Home stage here");
        };
        Ok(if !*started {
            *started = true;
            ctx.world.command_arm_joints(agent, HOME_RAD)?;
            StageResult::Running
        } else if ctx.world.arm_moving(agent)? {
            StageResult::Running
        } else {
            StageResult::Done
        })
    }
}

/// The heights an arm stage tries for a target `up_m` over it that the arm cannot reach: that
/// one, then 5 cm lower at a time down to `floor_m`.
pub(super) fn lowered_heights(up_m: f64, floor_m: f64) -> impl Iterator<Item = f64> {
    std::iter::successors(Some(up_m), |h| Some(h - 0.05)).take_while(move |h| *h >= floor_m - 1e-9)
}
