//! Bricks as dynamic bodies and the ledger that knows, at every step, where each one is.

use std::collections::BTreeMap;

use glam::DVec3;
use mason_planner::colour::{Colour, WallKind};
use mason_planner::geometry::wrap_angle;
use mason_planner::layout::{Layout, PileBrickId, SlotId};
use mason_planner::mission::{AgentId, Plate, ScoringRule};
use mason_planner::staging::StagingId;
use rapier3d::prelude::RigidBodyHandle;
use serde::{Deserialize, Serialize};

use crate::convert::Frame;

/// Index of a brick in [`crate::World::bricks`]; equal to the pile brick it starts as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub struct BrickId(pub u32);

impl std::fmt::Display for BrickId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "brick {}", self.0)
    }
}

/// Where a brick is. Every brick is in exactly one of these at every step.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "state", rename_all = "snake_case")]
pub enum BrickState {
    InPile {
        pile: WallKind,
    },
    Gripped {
        agent: AgentId,
    },
    OnDeck {
        agent: AgentId,
        slot: u32,
    },
    Placed {
        slot: SlotId,
    },
    /// At rest, lying flat, in a staging spot of the drop zone.
    Staged {
        spot: StagingId,
    },
    /// Anywhere else: released, knocked off a pile, or fallen; `at_m` is where it came to rest
    /// (or was let go, until it rests).
    Dropped {
        at_m: DVec3,
    },
}

/// One brick: its physical make and its body.
#[derive(Debug, Clone)]
pub struct Brick {
    pub id: BrickId,
    pub colour: Colour,
    /// Length (local x), width (local y), height (local z); the plates are on the +z face.
    pub size_m: DVec3,
    pub mass_kg: f64,
    pub plates: Vec<Plate>,
    pub body: RigidBodyHandle,
    pub pile: WallKind,
    pub pile_brick: PileBrickId,
    /// Where it stood in its pile at the start.
    pub home: Frame,
    pub state: BrickState,
}

/// How many bricks are in each state; the total never changes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Balance {
    pub in_pile: u32,
    pub gripped: u32,
    pub on_deck: u32,
    pub placed: u32,
    /// Lying in the drop zone's staging spots, laid there for the UGV.
    #[serde(default)]
    pub staged: u32,
    pub dropped: u32,
}

impl Balance {
    pub fn total(&self) -> u32 {
        self.in_pile + self.gripped + self.on_deck + self.placed + self.staged + self.dropped
    }
}

/// What the vehicles hold, as their grippers and decks know it, to check against the ledger.
#[derive(Debug, Default)]
pub struct Holdings {
    pub gripped: Vec<(AgentId, BrickId)>,
    pub on_deck: Vec<(AgentId, u32, BrickId)>,
}

/// A ledger that disagrees with the physical world: a bug, reported with what disagrees.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("brick ledger at {time_secs:.3} s: {message}")]
pub struct LedgerError {
    pub time_secs: f64,
    pub message: String,
}

/// How many bricks are in each state.
pub fn count(bricks: &[Brick]) -> Balance {
    let mut balance = Balance::default();
    for brick in bricks {
        match brick.state {
            BrickState::InPile { .. } => balance.in_pile += 1,
            BrickState::Gripped { .. } => balance.gripped += 1,
            BrickState::OnDeck { .. } => balance.on_deck += 1,
            BrickState::Placed { .. } => balance.placed += 1,
            BrickState::Staged { .. } => balance.staged += 1,
            BrickState::Dropped { .. } => balance.dropped += 1,
        }
    }
    balance
}

/// Checks the ledger against the vehicles' grippers and decks and the bodies' poses.
pub fn check_ledger(
    bricks: &[Brick],
    poses: &[Frame],
    holdings: &Holdings,
    time_secs: f64,
) -> Result<Balance, LedgerError> {
    let fail = |message: String| Err(LedgerError { time_secs, message });
    let mut slots: BTreeMap<SlotId, BrickId> = BTreeMap::new();
    for (brick, pose) in bricks.iter().zip(poses) {
        if !pose.p_m.is_finite() || !pose.q.is_finite() {
            return fail(format!("{} has a non-finite pose {:?}", brick.id, pose));
        }
        if pose.p_m.z < -1.0 {
            return fail(format!(
                "{} fell through the ground to z = {:.2} m",
                brick.id, pose.p_m.z
            ));
        }
        match &brick.state {
            BrickState::InPile { .. } | BrickState::Staged { .. } | BrickState::Dropped { .. } => {}
            BrickState::Gripped { agent } => {
                if !holdings.gripped.iter().any(|(a, b)| a == agent && *b == brick.id) {
                    return fail(format!(
                        "{} is marked gripped by {agent}, whose gripper is not holding it",
                        brick.id
                    ));
                }
            }
            BrickState::OnDeck { agent, slot } => {
                if !holdings
                    .on_deck
                    .iter()
                    .any(|(a, s, b)| a == agent && s == slot && *b == brick.id)
                {
                    return fail(format!(
                        "{} is marked on {agent}'s deck slot {slot}, which does not hold it",
                        brick.id
                    ));
                }
            }
            BrickState::Placed { slot } => {
                if let Some(other) = slots.insert(*slot, brick.id) {
                    return fail(format!("{} and {} are both placed in {slot}", other, brick.id));
                }
            }
        }
    }
    for (agent, id) in &holdings.gripped {
        let state = bricks.get(id.0 as usize).map(|b| &b.state);
        if !matches!(state, Some(BrickState::Gripped { agent: a }) if a == agent) {
            return fail(format!(
                "{agent}'s gripper holds {id}, which the ledger has as {state:?}"
            ));
        }
    }
    for (agent, slot, id) in &holdings.on_deck {
        let state = bricks.get(id.0 as usize).map(|b| &b.state);
        if !matches!(state, Some(BrickState::OnDeck { agent: a, slot: s }) if a == agent && s == slot) {
            return fail(format!(
                "{agent}'s deck slot {slot} holds {id}, which the ledger has as {state:?}"
            ));
        }
    }
    Ok(count(bricks))
}

/// How far a pile brick may be nudged before it counts as knocked off its pile.
pub const PILE_TOLERANCE_M: f64 = 0.1;

/// The state of a free brick that has come to rest at `pose`: placed in the slot it sits in
/// (within the scoring tolerance, whatever its colour; scoring judges the colour), still in its
/// pile if it was there and has not moved, dropped otherwise.
pub fn classify_at_rest(
    brick: &Brick,
    pose: &Frame,
    layout: &Layout,
    rule: &ScoringRule,
    taken: &BTreeMap<SlotId, BrickId>,
) -> BrickState {
    if let BrickState::InPile { pile } = brick.state
        && pose.p_m.distance(brick.home.p_m) <= PILE_TOLERANCE_M
    {
        return BrickState::InPile { pile };
    }
    let yaw = brick_yaw(pose);
    let flat = lies_flat(pose, rule.tilt_tolerance_deg.to_radians());
    let slot = layout.slots.iter().find(|s| {
        // A brick is symmetric end for end: compare yaw modulo pi.
        let dyaw = wrap_angle(2.0 * (yaw - s.pose.yaw_rad)) / 2.0;
        s.pose.p_m.distance(pose.p_m) <= rule.position_tolerance_m
            && dyaw.abs() <= rule.yaw_tolerance_deg.to_radians()
            && flat
            && taken.get(&s.id).is_none_or(|b| *b == brick.id)
    });
    if let Some(s) = slot {
        return BrickState::Placed { slot: s.id };
    }
    let staged = layout
        .staging
        .iter()
        .find(|s| flat && s.pose.p_m.distance(pose.p_m.truncate()) <= PILE_TOLERANCE_M);
    match staged {
        Some(s) => BrickState::Staged { spot: s.id },
        None => BrickState::Dropped { at_m: pose.p_m },
    }
}

/// Whether a brick lies on one of its long faces, within `tolerance_rad`: its length level and
/// the face under it (any of the four, a brick's cross-section being square) facing down.
pub fn lies_flat(pose: &Frame, tolerance_rad: f64) -> bool {
    let up = |axis: DVec3| (pose.q * axis).z.abs();
    up(DVec3::Y).max(up(DVec3::Z)) >= tolerance_rad.cos()
}

/// Heading of a brick's length axis.
pub fn brick_yaw(pose: &Frame) -> f64 {
    let x = pose.q * DVec3::X;
    x.y.atan2(x.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::mission::Mission;

    fn brick(id: u32, state: BrickState) -> Brick {
        Brick {
            id: BrickId(id),
            colour: Colour::Red,
            size_m: DVec3::new(0.3, 0.2, 0.2),
            mass_kg: 1.0,
            plates: Vec::new(),
            body: RigidBodyHandle::invalid(),
            pile: WallKind::Uav,
            pile_brick: PileBrickId(id),
            home: Frame::IDENTITY,
            state,
        }
    }

    fn poses(n: usize) -> Vec<Frame> {
        vec![Frame::yaw(DVec3::new(1.0, 1.0, 0.1), 0.0); n]
    }

    #[test]
    fn a_consistent_ledger_balances() {
        let a = AgentId::new("uav1");
        let bricks = vec![
            brick(0, BrickState::InPile { pile: WallKind::Uav }),
            brick(1, BrickState::Gripped { agent: a.clone() }),
            brick(2, BrickState::Placed { slot: SlotId(3) }),
        ];
        let holdings = Holdings {
            gripped: vec![(a, BrickId(1))],
            on_deck: Vec::new(),
        };
        let b = check_ledger(&bricks, &poses(3), &holdings, 0.0).unwrap();
        assert_eq!((b.in_pile, b.gripped, b.placed, b.total()), (1, 1, 1, 3));
    }

    #[test]
    fn every_disagreement_is_caught() {
        let a = AgentId::new("uav1");
        // Marked gripped, but no gripper holds it.
        let bricks = vec![brick(0, BrickState::Gripped { agent: a.clone() })];
        let e = check_ledger(&bricks, &poses(1), &Holdings::default(), 1.5).unwrap_err();
        assert!(e.to_string().contains("not holding"), "{e}");
        // A gripper holds a brick the ledger has in the pile.
        let bricks = vec![brick(0, BrickState::InPile { pile: WallKind::Uav })];
        let holdings = Holdings {
            gripped: vec![(a.clone(), BrickId(0))],
            on_deck: Vec::new(),
        };
        assert!(check_ledger(&bricks, &poses(1), &holdings, 0.0).is_err());
        // Two bricks in one slot.
        let bricks = vec![
            brick(0, BrickState::Placed { slot: SlotId(1) }),
            brick(1, BrickState::Placed { slot: SlotId(1) }),
        ];
        assert!(check_ledger(&bricks, &poses(2), &Holdings::default(), 0.0).is_err());
        // A deck slot that disagrees.
        let bricks = vec![brick(
            0,
            BrickState::OnDeck {
                agent: a.clone(),
                slot: 1,
            },
        )];
        let holdings = Holdings {
            gripped: Vec::new(),
            on_deck: vec![(a, 0, BrickId(0))],
        };
        assert!(check_ledger(&bricks, &poses(1), &holdings, 0.0).is_err());
        // A brick through the floor.
        let bricks = vec![brick(0, BrickState::Dropped { at_m: DVec3::ZERO })];
        let deep = vec![Frame::yaw(DVec3::new(0.0, 0.0, -3.0), 0.0)];
        assert!(check_ledger(&bricks, &deep, &Holdings::default(), 0.0).is_err());
    }

    #[test]
    fn a_brick_at_rest_in_a_slot_is_placed_there_once() {
        let m = Mission::default();
        let layout = Layout::new(&m);
        let slot = &layout.slots[5];
        let mut b = brick(0, BrickState::Dropped { at_m: DVec3::ZERO });
        // Turned end for end: still the slot.
        let pose = Frame::yaw(
            slot.pose.p_m + DVec3::X * 0.01,
            slot.pose.yaw_rad + std::f64::consts::PI,
        );
        let rule = &m.rules.scoring;
        let mut taken = BTreeMap::new();
        assert_eq!(
            classify_at_rest(&b, &pose, &layout, rule, &taken),
            BrickState::Placed { slot: slot.id }
        );
        // Rolled a quarter turn about its length it lies flat on another face: still the slot.
        let rolled = Frame {
            p_m: pose.p_m,
            q: pose.q * glam::DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2 + 0.1),
        };
        assert_eq!(
            classify_at_rest(&b, &rolled, &layout, rule, &taken),
            BrickState::Placed { slot: slot.id }
        );
        // Propped up on a channel's edge, its centre as near: it does not sit in the slot, by
        // its length tipped or by a roll between faces.
        for tipped in [
            glam::DQuat::from_rotation_y(0.25),
            glam::DQuat::from_rotation_x(std::f64::consts::FRAC_PI_4),
        ] {
            let propped = Frame {
                p_m: pose.p_m,
                q: pose.q * tipped,
            };
            assert!(matches!(
                classify_at_rest(&b, &propped, &layout, rule, &taken),
                BrickState::Dropped { .. }
            ));
        }
        taken.insert(slot.id, BrickId(9));
        assert!(matches!(
            classify_at_rest(&b, &pose, &layout, rule, &taken),
            BrickState::Dropped { .. }
        ));
        // A pile brick nudged a little stays in its pile; moved far, it is dropped.
        b.state = BrickState::InPile { pile: WallKind::Uav };
        b.home = Frame::yaw(DVec3::new(3.0, 3.0, 0.1), 0.0);
        let nudged = Frame::yaw(DVec3::new(3.05, 3.0, 0.1), 0.0);
        assert_eq!(
            classify_at_rest(&b, &nudged, &layout, rule, &taken),
            BrickState::InPile { pile: WallKind::Uav }
        );
        let far = Frame::yaw(DVec3::new(4.0, 3.0, 0.1), 0.0);
        assert!(matches!(
            classify_at_rest(&b, &far, &layout, rule, &taken),
            BrickState::Dropped { .. }
        ));
    }
}
