//! The grippers' side of the world: switching magnets, attaching to a plate, letting go (onto a
//! UGV's deck fixture when one is under the brick), injected failures, and bricks torn off when
//! they jam.

use glam::DVec3;
use rand::Rng;
use rapier3d::prelude::*;

use super::{DECK_CAPTURE_M, MAGNET_TEAR_M, SimError, Vehicle, World, WorldEventKind};
use crate::bricks::{BrickId, BrickState};
use crate::convert::Frame;
use crate::magnet::{self, Held};
use crate::ugv::DeckItem;
use mason_planner::mission::AgentId;

impl World {
    /// Switches the magnet. Off releases what it holds (into a deck fixture only when stowed
    /// there: [`World::stow`]); on grips the next plate the face touches.
    pub fn set_magnet(&mut self, agent: &AgentId, on: bool) -> Result<(), SimError> {
        // A clamp opened for a stow closes again once the magnet is on for the next brick.
        if on && let Vehicle::Ugv(u) = self.vehicle_mut(agent)? {
            u.stow_into = None;
        }
        let m = self.vehicle_mut(agent)?.magnet_mut();
        if on && !m.on {
            m.failed_on = None;
        }
        m.on = on;
        Ok(())
    }

    /// Switches a UGV's magnet off over deck fixture `fixture` with its clamp open: the brick it
    /// lets go is clamped there if it lies within [`DECK_CAPTURE_M`] of the fixture and the
    /// fixture is free. A brick let go any other way is never clamped: over the wall beside the
    /// chassis, a brick laid where an empty outer fixture happened to stand rode off with the
    /// UGV and swept the run (test
    /// `a_brick_let_go_over_a_free_fixture_is_clamped_only_when_stowed_there`).
    pub fn stow(&mut self, agent: &AgentId, fixture: u32) -> Result<(), SimError> {
        self.ugv_mut(agent)?.stow_into = Some(fixture);
        self.set_magnet(agent, false)
    }

    /// Lets go of what the magnet holds now, without waiting for the next step (a crash, the
    /// crew taking a brick off); the brick then falls or can be moved. Returns it.
    pub fn release_now(&mut self, agent: &AgentId) -> Result<Option<BrickId>, SimError> {
        let i = *self
            .index
            .get(agent)
            .ok_or_else(|| SimError::NoSuchAgent(agent.clone()))?;
        let m = self.vehicles[i].magnet_mut();
        m.on = false;
        let Some(held) = m.held else { return Ok(None) };
        self.release(i, held);
        Ok(Some(held.brick))
    }

    /// Takes a brick out of a UGV's deck fixture (the crew unloading it); it counts as dropped
    /// until it is put somewhere.
    pub fn unclamp(&mut self, agent: &AgentId, brick: BrickId) -> Result<(), SimError> {
        let u = self.ugv_mut(agent)?;
        let Some(slot) = u.deck.iter().position(|d| d.is_some_and(|d| d.brick == brick)) else {
            return Ok(());
        };
        if let Some(item) = u.deck[slot].take() {
            let body = self.bricks[item.brick.0 as usize].body;
            self.physics.bodies[body].set_body_type(RigidBodyType::Dynamic, true);
        }
        let at = self.brick_frame(brick).p_m;
        self.bricks[brick.0 as usize].state = BrickState::Dropped { at_m: at };
        self.ledger_stale = true;
        Ok(())
    }

    /// Injects a fault: the magnet's next attach fails.
    pub fn fail_next_attach(&mut self, agent: &AgentId) -> Result<(), SimError> {
        self.vehicle_mut(agent)?.magnet_mut().fail_next = true;
        Ok(())
    }

    /// Whether an injected attach failure still waits for the magnet's next plate.
    pub fn attach_fail_armed(&self, agent: &AgentId) -> Result<bool, SimError> {
        Ok(self.vehicle(agent)?.magnet().fail_next)
    }

    pub(super) fn update_magnet(&mut self, i: usize) {
        let v = &self.vehicles[i];
        let agent = v.agent().clone();
        let m = v.magnet().clone();
        if !m.on {
            if let Some(held) = m.held {
                self.release(i, held);
            }
            return;
        }
        if m.held.is_some() || m.failed_on.is_some() {
            return;
        }
        let face = v.gripper_face(&self.physics.bodies);
        let reach = self.mission.simulation.magnet_reach_m;
        let found = self.bricks.iter().find_map(|b| {
            let frozen = matches!(&b.state, BrickState::Gripped { .. });
            let pose = Frame::from_pose(self.physics.bodies[b.body].position());
            if frozen || pose.p_m.distance(face.centre_m) > b.size_m.x {
                return None;
            }
            magnet::plate_under(&face, b, &pose, reach).map(|plate| (b.id, plate))
        });
        let Some((brick, plate)) = found else { return };
        let p_fail = self.mission.simulation.magnet_attach_fail_prob;
        let roll: f64 = self.rng.random();
        let magnet = self.vehicles[i].magnet_mut();
        if std::mem::take(&mut magnet.fail_next) || roll < p_fail {
            magnet.failed_on = Some(brick);
            self.event(WorldEventKind::AttachFailed { agent, brick });
            return;
        }
        // Off the deck first, if it was there.
        if let BrickState::OnDeck { agent: owner, slot } = self.bricks[brick.0 as usize].state.clone() {
            let item = match self.vehicle_mut(&owner) {
                Ok(Vehicle::Ugv(u)) => u.deck[slot as usize].take(),
                _ => None,
            };
            if let Some(item) = item {
                let body = self.bricks[item.brick.0 as usize].body;
                self.physics.bodies[body].set_body_type(RigidBodyType::Dynamic, true);
            }
            self.event(WorldEventKind::Unstowed {
                agent: owner,
                brick,
                slot,
            });
        }
        let (gripper, body) = (
            self.vehicles[i].gripper_body(),
            self.bricks[brick.0 as usize].body,
        );
        // The magnet pulls the plate the last of its reach up against the face: held, the
        // brick's top lies on the face, where the vehicles take it to be.
        let pose = Frame::from_pose(self.physics.bodies[body].position());
        let gap =
            pose.inverse_transform_point(face.centre_m).z - self.bricks[brick.0 as usize].size_m.z / 2.0;
        if gap > 0.0 {
            let flush = Frame::new(pose.p_m + pose.q * DVec3::Z * gap, pose.q);
            self.physics.bodies[body].set_position(flush.to_pose(), true);
        }
        let local = Frame::from_pose(self.physics.bodies[gripper].position())
            .inverse()
            .compose(&Frame::from_pose(self.physics.bodies[body].position()));
        let joint = self.fix(gripper, body);
        self.vehicles[i].magnet_mut().held = Some(Held {
            brick,
            plate,
            joint,
            local,
        });
        if let Vehicle::Uav(u) = &mut self.vehicles[i] {
            u.cascade.payload_estimate_kg = self.bricks[brick.0 as usize].mass_kg;
        }
        self.bricks[brick.0 as usize].state = BrickState::Gripped { agent: agent.clone() };
        self.event(WorldEventKind::Attached { agent, brick, plate });
    }

    /// A fixed joint holding `b` where it is now relative to `a`, without contacts between them.
    pub(super) fn fix(&mut self, a: RigidBodyHandle, b: RigidBodyHandle) -> ImpulseJointHandle {
        let fa = Frame::from_pose(self.physics.bodies[a].position());
        let fb = Frame::from_pose(self.physics.bodies[b].position());
        let joint = FixedJointBuilder::new()
            .local_frame1(fa.inverse().compose(&fb).to_pose())
            .local_frame2(Frame::IDENTITY.to_pose())
            .contacts_enabled(false);
        self.physics.insert_impulse_joint(a, b, joint)
    }

    pub(super) fn release(&mut self, i: usize, held: Held) {
        self.physics.remove_impulse_joint(held.joint);
        let agent = self.vehicles[i].agent().clone();
        self.vehicles[i].magnet_mut().held = None;
        if let Vehicle::Uav(u) = &mut self.vehicles[i] {
            u.cascade.payload_estimate_kg = 0.0;
        }
        let brick = held.brick;
        let frame = self.brick_frame(brick);
        self.bricks[brick.0 as usize].state = BrickState::Dropped { at_m: frame.p_m };
        self.event(WorldEventKind::Released {
            agent: agent.clone(),
            brick,
        });
        // A UGV stowing over a free deck fixture clamps the brick there ([`World::stow`]).
        let size = self.bricks[brick.0 as usize].size_m;
        let Vehicle::Ugv(u) = &mut self.vehicles[i] else {
            return;
        };
        let open = u.stow_into.take();
        let chassis = u.chassis(&self.physics.bodies);
        let slot = open.filter(|s| {
            u.deck.get(*s as usize).is_some_and(Option::is_none)
                && chassis
                    .compose(&u.deck_slot(*s, size.x, size.z))
                    .p_m
                    .distance(frame.p_m)
                    <= DECK_CAPTURE_M
        });
        let Some(slot) = slot else { return };
        let body = self.bricks[brick.0 as usize].body;
        let local = chassis.inverse().compose(&frame);
        self.physics.bodies[body].set_body_type(RigidBodyType::KinematicPositionBased, true);
        if let Vehicle::Ugv(u) = &mut self.vehicles[i] {
            u.deck[slot as usize] = Some(DeckItem { brick, local });
        }
        self.bricks[brick.0 as usize].state = BrickState::OnDeck {
            agent: agent.clone(),
            slot,
        };
        self.event(WorldEventKind::Stowed { agent, brick, slot });
    }

    /// A magnet holds with a finite force: a brick pushed well away from where it is held (the
    /// arm or the vehicle forcing it into something) comes off.
    pub(super) fn tear_off_jammed(&mut self) {
        // Held and clamped bricks move with their vehicle: never let them fall asleep.
        for b in &self.bricks {
            if matches!(b.state, BrickState::Gripped { .. } | BrickState::OnDeck { .. }) {
                self.physics.bodies[b.body].wake_up(true);
            }
        }
        for i in 0..self.vehicles.len() {
            let Some(held) = self.vehicles[i].magnet().held else {
                continue;
            };
            let gripper = Frame::from_pose(self.physics.bodies[self.vehicles[i].gripper_body()].position());
            let expected = gripper.compose(&held.local).p_m;
            let actual = self.brick_frame(held.brick).p_m;
            if expected.distance(actual) > MAGNET_TEAR_M {
                let agent = self.vehicles[i].agent().clone();
                self.vehicles[i].magnet_mut().on = false;
                self.release(i, held);
                self.event(WorldEventKind::TornOff {
                    agent,
                    brick: held.brick,
                });
            }
        }
    }
}
