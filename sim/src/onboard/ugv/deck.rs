//! The deck's fixtures: which is free, the bricks on them as footprints (for the clearance and
//! the overhang), the stages that check a brick stowed and take one off, and which plate of a
//! deck brick the magnet takes.

use glam::DVec2;
use mason_planner::colour::Colour;
use mason_planner::messages::FailReason;
use mason_planner::mission::AgentId;

use super::{Stage, UgvMachine};
use crate::onboard::{Ctx, StageResult};
use crate::world::{SimError, World};

/// A deck fixture whose brick the magnet failed to take this many times in a row is written off:
/// the brick stays clamped there, no longer counted as carried, and the fixture is not used again.
pub const DECK_MISS_LIMIT: u32 = 2;

/// A deck brick and the fixture it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DeckBrick {
    pub(super) fixture: u32,
    pub(super) colour: Colour,
}

/// A brick's footprint on the deck, in the chassis frame (a brick lies along the chassis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Footprint {
    pub(super) centre_m: DVec2,
    pub(super) half_extents_m: DVec2,
}

impl UgvMachine {
    /// The first deck fixture free for another brick: empty and not written off.
    pub(super) fn free_fixture(&self) -> Option<u32> {
        (0..self.deck.len())
            .find(|k| self.deck[*k].is_none() && !self.deck_stuck[*k])
            .map(|k| k as u32)
    }

    /// Each brick it believes on its deck as the centre and half extents of its footprint in the
    /// chassis frame (a brick lies along the chassis).
    pub(super) fn deck_footprints(&self, world: &World, agent: &AgentId) -> Result<Vec<Footprint>, SimError> {
        let u = world.ugv(agent)?;
        Ok(self
            .deck
            .iter()
            .enumerate()
            .filter_map(|(k, colour)| {
                let t = world.mission().bricks.get((*colour)?);
                let at = u.deck_slot(k as u32, t.length_m, t.height_m).p_m.truncate();
                Some(Footprint {
                    centre_m: at,
                    half_extents_m: DVec2::new(t.length_m, t.width_m) / 2.0,
                })
            })
            .collect())
    }

    /// How far the bricks it believes on its deck stand out past the chassis' left and right
    /// sides (the outer two fixtures overhang them).
    pub(super) fn overhang(&self, world: &World, agent: &AgentId) -> Result<[f64; 2], SimError> {
        let half = self.model.size_m.y / 2.0;
        let mut out = [0.0_f64; 2];
        for Footprint {
            centre_m: at,
            half_extents_m: extent,
        } in self.deck_footprints(world, agent)?
        {
            let side = usize::from(at.y < 0.0);
            out[side] = out[side].max(at.y.abs() + extent.y - half);
        }
        Ok(out)
    }

    /// Before taking a brick off the deck: the plate nearest the arm, so that the long orange
    /// brick is reached by an end plate.
    pub(super) fn choose_deck_plate(
        &mut self,
        world: &World,
        agent: &AgentId,
        k: u32,
    ) -> Result<(), SimError> {
        let u = world.ugv(agent)?;
        let arm = u.model.arm.mount_xyz_m.truncate();
        let Some(colour) = self.deck[k as usize] else {
            return Ok(());
        };
        let t = world.mission().bricks.get(colour);
        let slot = u.deck_slot(k, t.length_m, t.height_m);
        let axis = DVec2::from_angle(crate::bricks::brick_yaw(&slot));
        let best = t
            .plates
            .iter()
            .map(|p| p.offset_m)
            .min_by(|a, b| {
                let pa = slot.p_m.truncate() + axis * *a;
                let pb = slot.p_m.truncate() + axis * *b;
                pa.distance(arm).total_cmp(&pb.distance(arm))
            })
            .unwrap_or(0.0);
        // Centre from face, in the slot's heading frame.
        self.grip_offset = DVec2::new(-best, 0.0);
        Ok(())
    }

    /// The deck clamp reports what the arm let go over it.
    pub(super) fn check_stowed(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
    ) -> Result<StageResult, SimError> {
        let Some(Stage::CheckStowed { slot, colour }) = self.stages.front_mut() else {
            unreachable!("step dispatches only a CheckStowed stage here");
        };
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
        Ok(if clamped {
            self.deck[slot as usize] = Some(colour);
            StageResult::Done
        } else {
            self.deck[slot as usize] = None;
            StageResult::Failed(FailReason::Aborted)
        })
    }

    /// The brick taken off its fixture: held, and still carried until the look after the place.
    pub(super) fn unstowed(&mut self) -> Result<StageResult, SimError> {
        let Some(Stage::Unstowed { slot }) = self.stages.front_mut() else {
            unreachable!("step dispatches only an Unstowed stage here");
        };
        self.holding = self.deck[*slot as usize].take();
        self.unstowed = self.holding.map(|c| DeckBrick {
            fixture: *slot,
            colour: c,
        });
        self.deck_misses[*slot as usize] = 0;
        Ok(StageResult::Done)
    }

    /// Which plate of a deck brick the magnet will take.
    pub(super) fn choose_deck_plate_stage(
        &mut self,
        ctx: &mut Ctx<'_>,
        agent: &AgentId,
    ) -> Result<StageResult, SimError> {
        let Some(Stage::ChooseDeckPlate { slot }) = self.stages.front_mut() else {
            unreachable!("step dispatches only a ChooseDeckPlate stage here");
        };
        let k = *slot;
        self.choose_deck_plate(ctx.world, agent, k)?;
        Ok(StageResult::Done)
    }
}
