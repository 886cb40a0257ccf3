//! The simulated world: the site, every brick and the vehicles, stepped at a fixed rate with
//! time passed in. All randomness comes from one generator seeded by the run seed.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::{DQuat, DVec2, DVec3, Vec3};
use mason_planner::colour::WallKind;
use mason_planner::geometry::Rect;
use mason_planner::layout::{Layout, SlotId};
use mason_planner::mission::{AgentId, Mission, VehicleModel};
use mason_planner::rng::{RunRng, subsystem_rng};
use mason_planner::validate::{self, Diagnostic};
use rapier3d::prelude::*;
use serde::Serialize;

mod arm_path;
pub use arm_path::{ARM_DETOUR_RADIUS_M, ARM_HELD_CLEARANCE_M, ARM_SWEEP_RADIUS_M};
use arm_path::{
    ARM_LIFT_STEP_M, ARM_LIFTS, ARM_RAMP_STEP_M, ARM_VIA_RADIUS_M, HeldSweep, Obstacle, arc_round_axis,
    swing_way,
};
mod arm;
mod grip;

use crate::bricks::{self, Balance, Brick, BrickId, BrickState, Holdings, LedgerError};
use crate::convert::{Frame, v32, v64};
use crate::magnet::{Face, Magnet, MagnetStatus};
use crate::site::{SiteBox, site_boxes};
use crate::uav::{Uav, UavSetpoint};
use crate::ugv::{ArmError, Ugv};

/// A brick is at rest below these speeds.
pub const REST_SPEED_MPS: f64 = 0.02;
pub const REST_SPIN_RAD_S: f64 = 0.05;
/// How close the tool must bring a brick to a deck fixture for it to clamp.
pub const DECK_CAPTURE_M: f64 = 0.06;
pub const BRICK_FRICTION: f32 = 0.7;
/// Steps between full ledger checks when no brick changed hands (10 Hz at the default 200 Hz).
pub const LEDGER_CHECK_STEPS: u64 = 20;
/// Spacing of the joint-space steps of a straight-line arm move.
pub const ARM_LINE_STEP_M: f64 = 0.04;
pub use crate::ugv::arm::ARM_TIP_SPEED_MPS;
/// A gripped brick forced this far from where the magnet holds it has been torn off.
pub const MAGNET_TEAR_M: f64 = 0.03;

/// The frames a vehicle's cameras mount on: the body (UAV) or chassis (UGV), and a UGV's tool
/// mount frame (x along the flange's x, z back out of the gripper face).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountFrames {
    pub body: Frame,
    pub tool: Option<Frame>,
}

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("the mission has errors:\n{}", list(.0))]
    InvalidMission(Vec<Diagnostic>),
    #[error("no agent {0} in the roster")]
    NoSuchAgent(AgentId),
    #[error("{agent} is a {is}, not a {expected}")]
    WrongKind {
        agent: AgentId,
        is: &'static str,
        expected: &'static str,
    },
    #[error("{agent}: {source}")]
    Arm { agent: AgentId, source: ArmError },
    #[error("{agent} has no camera {camera:?} (it has: {available})")]
    NoSuchCamera {
        agent: AgentId,
        camera: String,
        available: String,
    },
    #[error("time step {0} s: expected a finite, non-negative number of seconds")]
    BadStep(f64),
    #[error(transparent)]
    Ledger(#[from] LedgerError),
    /// A camera sensor could not produce an image (the renderer's error, as text).
    #[error("camera sensor: {0}")]
    Sensor(String),
}

fn list(d: &[Diagnostic]) -> String {
    d.iter().map(|d| format!("  {d}")).collect::<Vec<_>>().join("\n")
}

/// A vehicle of the world.
#[derive(Debug, Clone)]
pub enum Vehicle {
    Uav(Box<Uav>),
    Ugv(Box<Ugv>),
}

impl Vehicle {
    pub fn agent(&self) -> &AgentId {
        match self {
            Vehicle::Uav(u) => &u.agent,
            Vehicle::Ugv(u) => &u.agent,
        }
    }

    fn magnet(&self) -> &Magnet {
        match self {
            Vehicle::Uav(u) => &u.magnet,
            Vehicle::Ugv(u) => &u.magnet,
        }
    }

    fn magnet_mut(&mut self) -> &mut Magnet {
        match self {
            Vehicle::Uav(u) => &mut u.magnet,
            Vehicle::Ugv(u) => &mut u.magnet,
        }
    }

    /// The body the magnet's joint attaches to.
    fn gripper_body(&self) -> RigidBodyHandle {
        match self {
            Vehicle::Uav(u) => u.body,
            Vehicle::Ugv(u) => u.tool,
        }
    }

    fn gripper_face(&self, bodies: &RigidBodySet) -> Face {
        match self {
            Vehicle::Uav(u) => u.gripper_face(bodies),
            Vehicle::Ugv(u) => u.gripper_face(bodies),
        }
    }

    fn kind(&self) -> &'static str {
        match self {
            Vehicle::Uav(_) => "UAV",
            Vehicle::Ugv(_) => "UGV",
        }
    }
}

/// Something that happened in the world, for the behaviours, the log and the tests.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorldEvent {
    pub time_secs: f64,
    #[serde(flatten)]
    pub kind: WorldEventKind,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum WorldEventKind {
    Attached {
        agent: AgentId,
        brick: BrickId,
        plate: usize,
    },
    AttachFailed {
        agent: AgentId,
        brick: BrickId,
    },
    Released {
        agent: AgentId,
        brick: BrickId,
    },
    /// The brick was forced off the magnet (jammed against something while held).
    TornOff {
        agent: AgentId,
        brick: BrickId,
    },
    Stowed {
        agent: AgentId,
        brick: BrickId,
        slot: u32,
    },
    Unstowed {
        agent: AgentId,
        brick: BrickId,
        slot: u32,
    },
    Settled {
        brick: BrickId,
        state: BrickState,
    },
}

pub struct World {
    mission: Mission,
    /// Shared so that the autonomy can read it while the world is borrowed mutably.
    layout: Arc<Layout>,
    physics: PhysicsWorld,
    step_secs: f64,
    time_secs: f64,
    steps: u64,
    /// Time passed in but not yet stepped (less than one step).
    pending_secs: f64,
    rng: RunRng,
    site: Vec<SiteBox>,
    bricks: Vec<Brick>,
    vehicles: Vec<Vehicle>,
    index: BTreeMap<AgentId, usize>,
    events: Vec<WorldEvent>,
    last_brick_change_secs: f64,
    /// Whether brick states or holdings changed since the ledger was last checked in full.
    ledger_stale: bool,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("time_secs", &self.time_secs)
            .field("bricks", &self.bricks.len())
            .field("vehicles", &self.vehicles.len())
            .finish_non_exhaustive()
    }
}

impl World {
    /// Builds the world of a valid mission: site, bricks in their piles, vehicles at their
    /// starts. A mission with validation errors is refused with the diagnostics.
    pub fn new(mission: &Mission) -> Result<World, SimError> {
        let diagnostics = validate::validate(mission);
        if validate::has_errors(&diagnostics) {
            return Err(SimError::InvalidMission(diagnostics));
        }
        let layout = Arc::new(Layout::new(mission));
        let step_secs = 1.0 / mission.simulation.step_hz;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vec3::new(0.0, 0.0, -mason_planner::mission::GRAVITY_MPS2 as f32);
        physics.integration_parameters.dt = step_secs as f32;
        physics.integration_parameters.num_solver_iterations = mission.simulation.solver_iterations as usize;

        let site = site_boxes(mission, &layout);
        let fixed = physics.bodies.insert(RigidBodyBuilder::fixed().build());
        for b in &site {
            let collider = ColliderBuilder::cuboid(b.half_m.x as f32, b.half_m.y as f32, b.half_m.z as f32)
                .position(b.frame.to_pose())
                .friction(0.8);
            physics
                .colliders
                .insert_with_parent(collider, fixed, &mut physics.bodies);
        }

        let mut bricks = Vec::with_capacity(layout.pile_bricks.len());
        for pb in &layout.pile_bricks {
            let t = mission.bricks.get(pb.colour);
            let home = Frame::yaw(pb.pose.p_m, pb.pose.yaw_rad);
            let body = physics.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(home.to_pose())
                    .ccd_enabled(true)
                    .build(),
            );
            let collider = ColliderBuilder::cuboid(
                (t.length_m / 2.0) as f32,
                (t.width_m / 2.0) as f32,
                (t.height_m / 2.0) as f32,
            )
            .mass(t.mass_kg as f32)
            .friction(BRICK_FRICTION);
            physics
                .colliders
                .insert_with_parent(collider, body, &mut physics.bodies);
            let pile = layout.spot(pb.spot).pile;
            bricks.push(Brick {
                id: BrickId(pb.id.0),
                colour: pb.colour,
                size_m: DVec3::new(t.length_m, t.width_m, t.height_m),
                mass_kg: t.mass_kg,
                plates: t.plates.clone(),
                body,
                pile,
                pile_brick: pb.id,
                home,
                state: BrickState::InPile { pile },
            });
        }

        let mut vehicles = Vec::new();
        let mut index = BTreeMap::new();
        for (agent, v) in &mission.vehicles {
            let start = Frame::yaw(v.start_m.extend(0.0), v.start_yaw_deg.to_radians());
            let vehicle = match mission.model(agent) {
                Some(VehicleModel::Uav(m)) => Vehicle::Uav(Box::new(Uav::spawn(
                    &mut physics,
                    agent.clone(),
                    m.clone(),
                    start,
                ))),
                Some(VehicleModel::Ugv(m)) => Vehicle::Ugv(Box::new(
                    Ugv::spawn(&mut physics, agent.clone(), m.clone(), start).map_err(|source| {
                        SimError::Arm {
                            agent: agent.clone(),
                            source,
                        }
                    })?,
                )),
                // validate() reports an unknown preset as an error.
                None => continue,
            };
            index.insert(agent.clone(), vehicles.len());
            vehicles.push(vehicle);
        }

        let world = World {
            rng: subsystem_rng(mission.seed, "world"),
            mission: mission.clone(),
            layout,
            physics,
            step_secs,
            time_secs: 0.0,
            steps: 0,
            pending_secs: 0.0,
            site,
            bricks,
            vehicles,
            index,
            events: Vec::new(),
            last_brick_change_secs: 0.0,
            ledger_stale: false,
        };
        world.check_ledger()?;
        Ok(world)
    }

    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The layout as a shared handle, for code that reads it while stepping the world.
    pub fn shared_layout(&self) -> Arc<Layout> {
        Arc::clone(&self.layout)
    }

    pub fn time_secs(&self) -> f64 {
        self.time_secs
    }

    pub fn step_secs(&self) -> f64 {
        self.step_secs
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn site(&self) -> &[SiteBox] {
        &self.site
    }

    pub fn bricks(&self) -> &[Brick] {
        &self.bricks
    }

    pub fn vehicles(&self) -> &[Vehicle] {
        &self.vehicles
    }

    /// How many bricks are in each state now (the ledger's counts; `check_ledger` checks them
    /// against grippers, decks and poses).
    pub fn balance(&self) -> Balance {
        bricks::count(&self.bricks)
    }

    pub fn bodies(&self) -> &RigidBodySet {
        &self.physics.bodies
    }

    /// Events since the last call.
    pub fn drain_events(&mut self) -> Vec<WorldEvent> {
        std::mem::take(&mut self.events)
    }

    /// The sim time a brick last changed hands or came to rest (taken by a magnet, let go,
    /// torn off, stowed, unstowed, settled): 0 before any did. An attach that failed moves
    /// nothing.
    pub fn last_brick_change_secs(&self) -> f64 {
        self.last_brick_change_secs
    }

    pub fn brick_frame(&self, id: BrickId) -> Frame {
        Frame::from_pose(self.physics.bodies[self.bricks[id.0 as usize].body].position())
    }

    /// The centre of a brick, without its attitude.
    pub fn brick_position(&self, id: BrickId) -> DVec3 {
        crate::convert::v64(self.physics.bodies[self.bricks[id.0 as usize].body].translation())
    }

    pub fn vehicle(&self, agent: &AgentId) -> Result<&Vehicle, SimError> {
        self.index
            .get(agent)
            .map(|i| &self.vehicles[*i])
            .ok_or_else(|| SimError::NoSuchAgent(agent.clone()))
    }

    fn vehicle_mut(&mut self, agent: &AgentId) -> Result<&mut Vehicle, SimError> {
        match self.index.get(agent) {
            Some(i) => Ok(&mut self.vehicles[*i]),
            None => Err(SimError::NoSuchAgent(agent.clone())),
        }
    }

    pub fn uav(&self, agent: &AgentId) -> Result<&Uav, SimError> {
        match self.vehicle(agent)? {
            Vehicle::Uav(u) => Ok(u),
            v => Err(wrong_kind(agent, v, "UAV")),
        }
    }

    pub fn ugv(&self, agent: &AgentId) -> Result<&Ugv, SimError> {
        match self.vehicle(agent)? {
            Vehicle::Ugv(u) => Ok(u),
            v => Err(wrong_kind(agent, v, "UGV")),
        }
    }

    fn uav_mut(&mut self, agent: &AgentId) -> Result<&mut Uav, SimError> {
        match self.vehicle_mut(agent)? {
            Vehicle::Uav(u) => Ok(u),
            v => Err(wrong_kind(agent, v, "UAV")),
        }
    }

    pub(crate) fn ugv_mut(&mut self, agent: &AgentId) -> Result<&mut Ugv, SimError> {
        match self.vehicle_mut(agent)? {
            Vehicle::Ugv(u) => Ok(u),
            v => Err(wrong_kind(agent, v, "UGV")),
        }
    }

    /// The vehicle's body (UAV) or chassis (UGV) frame.
    pub fn vehicle_frame(&self, agent: &AgentId) -> Result<Frame, SimError> {
        Ok(match self.vehicle(agent)? {
            Vehicle::Uav(u) => u.frame(&self.physics.bodies),
            Vehicle::Ugv(u) => u.chassis(&self.physics.bodies),
        })
    }

    pub fn vehicle_velocity(&self, agent: &AgentId) -> Result<DVec3, SimError> {
        let body = match self.vehicle(agent)? {
            Vehicle::Uav(u) => u.body,
            Vehicle::Ugv(u) => u.base,
        };
        Ok(v64(self.physics.bodies[body].linvel()))
    }

    /// A GPS-like fix: the true position plus a slowly drifting error.
    pub fn gps_fix(&self, agent: &AgentId) -> Result<DVec3, SimError> {
        let p = self.vehicle_frame(agent)?.p_m;
        Ok(match self.vehicle(agent)? {
            Vehicle::Uav(u) => p + u.gps.error_m,
            Vehicle::Ugv(u) => p + u.gps.error_m,
        })
    }

    pub fn magnet_status(&self, agent: &AgentId) -> Result<MagnetStatus, SimError> {
        Ok(self.vehicle(agent)?.magnet().status())
    }

    // Commands. They take effect at the next step.

    pub fn command_uav(&mut self, agent: &AgentId, setpoint: UavSetpoint) -> Result<(), SimError> {
        self.uav_mut(agent)?.setpoint = setpoint;
        Ok(())
    }

    /// Forward speed and yaw rate set points for the UGV's base.
    pub fn command_drive(&mut self, agent: &AgentId, v_mps: f64, w_rad_s: f64) -> Result<(), SimError> {
        let u = self.ugv_mut(agent)?;
        u.drive.cmd_v_mps = v_mps;
        u.drive.cmd_w_rad_s = w_rad_s;
        Ok(())
    }

    /// Puts a free brick at a pose, at rest (tests, the editor's "drop here"). It counts as
    /// dropped until it settles somewhere.
    pub fn teleport_brick(&mut self, id: BrickId, to: Frame) -> Result<(), SimError> {
        let brick = &mut self.bricks[id.0 as usize];
        if matches!(
            brick.state,
            BrickState::Gripped { .. } | BrickState::OnDeck { .. }
        ) {
            return Ok(());
        }
        brick.state = BrickState::Dropped { at_m: to.p_m };
        self.ledger_stale = true;
        let body = &mut self.physics.bodies[brick.body];
        body.set_position(to.to_pose(), true);
        body.set_linvel(Vec3::ZERO, true);
        body.set_angvel(Vec3::ZERO, true);
        Ok(())
    }

    /// Advances the world by `dt_secs` in fixed steps; a remainder shorter than a step waits
    /// for the next call, so the same total time gives the same steps however it is split.
    pub fn step(&mut self, dt_secs: f64) -> Result<(), SimError> {
        if !(dt_secs.is_finite() && dt_secs >= 0.0) {
            return Err(SimError::BadStep(dt_secs));
        }
        self.pending_secs += dt_secs;
        // A hair of slack so that 0.1 s at 200 Hz is 20 steps, not 19.
        while self.pending_secs >= self.step_secs * (1.0 - 1e-9) {
            self.pending_secs -= self.step_secs;
            self.single_step()?;
        }
        Ok(())
    }

    /// Steps until `time_secs`.
    pub fn run_until(&mut self, time_secs: f64) -> Result<(), SimError> {
        self.step((time_secs - self.time_secs - self.pending_secs).max(0.0))
    }

    fn single_step(&mut self) -> Result<(), SimError> {
        let dt = self.step_secs;
        let sim = &self.mission.simulation;
        let sigma = DVec3::new(sim.gps_sigma_xy_m, sim.gps_sigma_xy_m, sim.gps_sigma_z_m);
        for v in &mut self.vehicles {
            match v {
                Vehicle::Uav(u) => u.gps.step(&mut self.rng, sigma, dt),
                Vehicle::Ugv(u) => u.gps.step(&mut self.rng, sigma, dt),
            }
        }
        for i in 0..self.vehicles.len() {
            self.update_magnet(i);
        }
        for v in &mut self.vehicles {
            match v {
                Vehicle::Uav(u) => u.actuate(&mut self.physics.bodies, dt),
                Vehicle::Ugv(u) => u.actuate(&mut self.physics.bodies, &self.bricks, dt),
            }
        }
        self.physics.step();
        self.steps += 1;
        self.tear_off_jammed();
        self.time_secs = self.steps as f64 * dt;
        self.settle_bricks();
        // The full check reads every pose: at 10 Hz, and at once after a brick changes hands.
        if self.ledger_stale || self.steps.is_multiple_of(LEDGER_CHECK_STEPS) {
            self.check_ledger()?;
            self.ledger_stale = false;
        }
        Ok(())
    }

    /// Reclassifies free bricks that have come to rest.
    fn settle_bricks(&mut self) {
        // Built only once a brick has come to rest this step: most steps none has.
        let mut taken: Option<BTreeMap<SlotId, BrickId>> = None;
        let rule = &self.mission.rules.scoring;
        let mut changes = Vec::new();
        for b in &self.bricks {
            if matches!(b.state, BrickState::Gripped { .. } | BrickState::OnDeck { .. }) {
                continue;
            }
            let body = &self.physics.bodies[b.body];
            if body.is_sleeping()
                || f64::from(body.linvel().length()) > REST_SPEED_MPS
                || f64::from(body.angvel().length()) > REST_SPIN_RAD_S
            {
                continue;
            }
            let pose = Frame::from_pose(body.position());
            let taken = taken.get_or_insert_with(|| {
                self.bricks
                    .iter()
                    .filter_map(|b| match b.state {
                        BrickState::Placed { slot } => Some((slot, b.id)),
                        _ => None,
                    })
                    .collect()
            });
            let state = bricks::classify_at_rest(b, &pose, &self.layout, rule, taken);
            let moved = match (&state, &b.state) {
                (BrickState::Dropped { at_m: a }, BrickState::Dropped { at_m: b }) => a.distance(*b) > 0.05,
                (s, old) => s != old,
            };
            if moved {
                changes.push((b.id, state));
            }
        }
        for (id, state) in changes {
            self.bricks[id.0 as usize].state = state.clone();
            self.event(WorldEventKind::Settled { brick: id, state });
        }
    }

    fn event(&mut self, kind: WorldEventKind) {
        if !matches!(kind, WorldEventKind::AttachFailed { .. }) {
            self.last_brick_change_secs = self.time_secs;
        }
        self.ledger_stale = true;
        self.events.push(WorldEvent {
            time_secs: self.time_secs,
            kind,
        });
    }

    /// Checks the ledger against grippers, decks and poses.
    pub fn check_ledger(&self) -> Result<Balance, LedgerError> {
        let mut holdings = Holdings::default();
        for v in &self.vehicles {
            if let Some(h) = v.magnet().held {
                holdings.gripped.push((v.agent().clone(), h.brick));
            }
            if let Vehicle::Ugv(u) = v {
                for (slot, item) in u.deck.iter().enumerate() {
                    if let Some(item) = item {
                        holdings.on_deck.push((u.agent.clone(), slot as u32, item.brick));
                    }
                }
            }
        }
        let poses: Vec<Frame> = self.bricks.iter().map(|b| self.brick_frame(b.id)).collect();
        bricks::check_ledger(&self.bricks, &poses, &holdings, self.time_secs)
    }

    /// A hash of every body's pose and velocity: equal hashes mean identical states.
    pub fn state_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut mix = |x: f32| {
            for byte in x.to_bits().to_le_bytes() {
                h ^= u64::from(byte);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        for (_, body) in self.physics.bodies.iter() {
            let p = body.position();
            let v = body.linvel();
            for x in [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
                v.x,
                v.y,
                v.z,
            ] {
                mix(x);
            }
        }
        h
    }

    /// Bricks of a wall placed so far, by slot.
    pub fn placed(&self, wall: WallKind) -> BTreeMap<SlotId, BrickId> {
        self.bricks
            .iter()
            .filter_map(|b| match b.state {
                BrickState::Placed { slot } if self.layout.slot(slot).wall == wall => Some((slot, b.id)),
                _ => None,
            })
            .collect()
    }

    /// The frames cameras mount on ([`MountFrames`]).
    pub fn mount_frames(&self, agent: &AgentId) -> Result<MountFrames, SimError> {
        Ok(match self.vehicle(agent)? {
            Vehicle::Uav(u) => MountFrames {
                body: u.frame(&self.physics.bodies),
                tool: None,
            },
            Vehicle::Ugv(u) => {
                let chassis = u.chassis(&self.physics.bodies);
                let tool = Frame::from_pose(self.physics.bodies[u.tool].position());
                let mount = tool.compose(&Frame::new(
                    DVec3::ZERO,
                    DQuat::from_rotation_x(std::f64::consts::PI),
                ));
                MountFrames {
                    body: chassis,
                    tool: Some(mount),
                }
            }
        })
    }

    /// Gives a vehicle a sudden velocity change (a bump).
    pub fn push_vehicle(&mut self, agent: &AgentId, dv_mps: DVec3) -> Result<(), SimError> {
        if let Vehicle::Uav(u) = self.vehicle(agent)? {
            let handle = u.body;
            let body = &mut self.physics.bodies[handle];
            let v = body.linvel();
            body.set_linvel(v + v32(dv_mps), true);
        }
        Ok(())
    }

    /// Moves a vehicle's body (tests): keeps its velocity at zero.
    pub fn teleport_vehicle(&mut self, agent: &AgentId, to: Frame) -> Result<(), SimError> {
        let body = match self.vehicle(agent)? {
            Vehicle::Uav(u) => u.body,
            Vehicle::Ugv(u) => u.base,
        };
        let b = &mut self.physics.bodies[body];
        b.set_position(to.to_pose(), true);
        b.set_linvel(v32(DVec3::ZERO), true);
        b.set_angvel(Vec3::ZERO, true);
        Ok(())
    }
}

fn wrong_kind(agent: &AgentId, v: &Vehicle, expected: &'static str) -> SimError {
    SimError::WrongKind {
        agent: agent.clone(),
        is: v.kind(),
        expected,
    }
}
