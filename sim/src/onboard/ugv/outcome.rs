//! What the end of a UGV stage does to the task: on to the next stage, the task's end (a slip
//! reported, a failure reported once the brick in the gripper is back on the deck), and what a
//! task that could not be planned ends with.

use mason_planner::colour::Colour;
use mason_planner::messages::{FailReason, TaskKind};
use mason_planner::mission::AgentId;

use super::deck::{DECK_MISS_LIMIT, DeckBrick};
use super::{Stage, Target, UgvMachine};
use crate::magnet::MagnetStatus;
use crate::onboard::{Ctx, StageResult};
use crate::ugv::arm::HOME_RAD;
use crate::world::SimError;

impl UgvMachine {
    /// What the end of the stage under way does: the next stage, or the task's end. A slip
    /// noticed on the way ends the task; a stage that failed with a deck brick in the gripper
    /// puts it back first; a deck brick the magnet keeps failing to take is written off.
    pub(super) fn finish(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
        result: StageResult,
    ) -> Result<StageResult, SimError> {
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
                if let Some(DeckBrick { fixture: k, colour }) = self.unstowed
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
pub(super) fn restow_stages(k: u32, colour: Colour) -> [Stage; 5] {
    [
        Stage::arm(Target::Deck(k), 0.3),
        Stage::arm(Target::Deck(k), 0.01),
        Stage::stow(k),
        Stage::Home { started: false },
        Stage::CheckStowed { slot: k, colour },
    ]
}

/// What a task that could not be planned (no brick of the colour on the deck, no base pose)
/// ends with, given whether a deck fixture is free.
pub(super) fn unplanned(kind: &TaskKind, fixture_free: bool) -> Result<(), FailReason> {
    match kind {
        TaskKind::Place { .. } => Err(FailReason::PlaceAborted),
        // A full deck, not a missing brick (that is found out on the way).
        TaskKind::Pick { .. } if !fixture_free => Err(FailReason::Aborted),
        TaskKind::Pick { .. } => Err(FailReason::NotFound),
        _ => Ok(()),
    }
}
