//! The ground vehicle: a Husky skid-steer base (kinematic body driven within its speed and
//! acceleration limits), a UR5 whose gripper face is a kinematic body posed by forward
//! kinematics, a magnet at the flange, and a deck whose fixtures clamp bricks for the trip.

pub mod arm;
mod path_move;

use glam::{DMat4, DQuat, DVec3, Vec3};
use mason_planner::mission::{AgentId, UgvLimits, UgvModel};
use rapier3d::prelude::*;

use crate::bricks::{Brick, BrickId};
use crate::convert::{Frame, v32};
use crate::magnet::{Face, Magnet};
use crate::noise::Drift;
pub use arm::{Arm, ArmError, PathMove};

/// Ground clearance under the chassis box.
pub const CLEARANCE_M: f64 = 0.03;
/// Deck fixtures: four lanes along the chassis, either side of the arm's base (the outer two
/// overhang the sides), stacked in levels beyond that; a brick lies along the chassis with its
/// front end just behind the front bumper. Side by side, not stacked, so that no brick on the
/// deck is ever buried under another (the magnet takes the first plate it meets).
pub const DECK_LANES_Y_M: [f64; 4] = [-0.23, 0.23, -0.45, 0.45];
pub const DECK_FRONT_GAP_M: f64 = 0.02;
/// Tool body: a pad like the UAV's, its face at the tool frame's origin.
pub const TOOL_PAD_SIDE_M: f64 = 0.1;

/// Differential-drive wheel speeds (left, right) for a forward speed and yaw rate.
pub fn wheel_speeds(v_mps: f64, w_rad_s: f64, effective_track_m: f64) -> (f64, f64) {
    (
        v_mps - w_rad_s * effective_track_m / 2.0,
        v_mps + w_rad_s * effective_track_m / 2.0,
    )
}

/// Forward speed and yaw rate from wheel speeds: v = (vr + vl) / 2, w = (vr - vl) / W.
pub fn body_rates(left_mps: f64, right_mps: f64, effective_track_m: f64) -> (f64, f64) {
    (
        (right_mps + left_mps) / 2.0,
        (right_mps - left_mps) / effective_track_m,
    )
}

/// The base's commanded and actual forward speed and yaw rate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Drive {
    pub cmd_v_mps: f64,
    pub cmd_w_rad_s: f64,
    pub v_mps: f64,
    pub w_rad_s: f64,
}

impl Drive {
    /// Moves the actual rates towards the commands within the acceleration limits, and clamps
    /// them to the speed limits.
    pub fn step(&mut self, limits: &UgvLimits, dt: f64) {
        let toward = |x: f64, target: f64, rate: f64| x + (target - x).clamp(-rate * dt, rate * dt);
        let v_cmd = self.cmd_v_mps.clamp(-limits.max_speed_mps, limits.max_speed_mps);
        let w_cmd = self
            .cmd_w_rad_s
            .clamp(-limits.max_yaw_rate_rad_s, limits.max_yaw_rate_rad_s);
        self.v_mps = toward(self.v_mps, v_cmd, limits.max_accel_mps2);
        self.w_rad_s = toward(self.w_rad_s, w_cmd, limits.max_yaw_accel_rad_s2);
    }
}

/// Moves a kinematic body to `to` over the next step.
fn follow(bodies: &mut RigidBodySet, body: RigidBodyHandle, to: Frame) {
    let mut pose = to.to_pose();
    // The same rotation as -q: keep the sign of the present one, or rapier reads the flip as a
    // whole turn in one step and spins whatever the body holds.
    if pose.rotation.dot(*bodies[body].rotation()) < 0.0 {
        pose.rotation = -pose.rotation;
    }
    bodies[body].set_next_kinematic_position(pose);
}

/// A deck fixture and the brick clamped in it. A clamped brick is a kinematic body carried
/// rigidly at `local` in the chassis frame (a fixture does not give), and dynamic again once
/// it leaves the fixture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckItem {
    pub brick: BrickId,
    pub local: Frame,
}

#[derive(Debug, Clone)]
pub struct Ugv {
    pub agent: AgentId,
    pub model: UgvModel,
    pub base: RigidBodyHandle,
    pub tool: RigidBodyHandle,
    pub drive: Drive,
    pub arm: Arm,
    pub magnet: Magnet,
    pub deck: Vec<Option<DeckItem>>,
    /// The fixture whose clamp is open for the brick the magnet lets go next
    /// ([`World::stow`](crate::world::World::stow)).
    pub stow_into: Option<u32>,
    pub gps: Drift,
}

impl Ugv {
    pub fn spawn(
        physics: &mut PhysicsWorld,
        agent: AgentId,
        model: UgvModel,
        start: Frame,
    ) -> Result<Ugv, ArmError> {
        let arm = Arm::new(&model.arm)?;
        let base = physics.bodies.insert(
            RigidBodyBuilder::kinematic_velocity_based()
                .pose(start.to_pose())
                .build(),
        );
        let size = model.size_m;
        let chassis = ColliderBuilder::cuboid(
            (size.x / 2.0) as f32,
            (size.y / 2.0) as f32,
            ((size.z - CLEARANCE_M) / 2.0) as f32,
        )
        .translation(Vec3::new(0.0, 0.0, ((size.z + CLEARANCE_M) / 2.0) as f32))
        .friction(0.8);
        physics
            .colliders
            .insert_with_parent(chassis, base, &mut physics.bodies);
        let tool = physics.bodies.insert(
            RigidBodyBuilder::kinematic_position_based()
                .pose(start.to_pose())
                .build(),
        );
        let pad = ColliderBuilder::cuboid(
            (TOOL_PAD_SIDE_M / 2.0) as f32,
            (TOOL_PAD_SIDE_M / 2.0) as f32,
            0.01,
        )
        .translation(Vec3::new(0.0, 0.0, -0.01))
        // A sensor: the arm is position-controlled with unlimited force here, and a real one
        // would stop on contact, not shove bricks aside. What it holds still collides (and is
        // torn off when it jams).
        .sensor(true);
        physics
            .colliders
            .insert_with_parent(pad, tool, &mut physics.bodies);
        let ugv = Ugv {
            agent,
            deck: vec![None; model.deck_capacity as usize],
            model,
            base,
            tool,
            drive: Drive::default(),
            arm,
            magnet: Magnet::default(),
            stow_into: None,
            gps: Drift::default(),
        };
        let tool_frame = ugv.tool_frame(&start);
        physics.bodies[tool].set_position(tool_frame.to_pose(), true);
        Ok(ugv)
    }

    pub fn chassis(&self, bodies: &RigidBodySet) -> Frame {
        Frame::from_pose(bodies[self.base].position())
    }

    /// The arm's DH base frame in the world, for a chassis at `chassis`.
    pub fn arm_base(&self, chassis: &Frame) -> Frame {
        let m = &self.model.arm;
        chassis.compose(&Frame::new(
            m.mount_xyz_m,
            DQuat::from_rotation_z(m.mount_yaw_deg.to_radians()),
        ))
    }

    /// The gripper face frame (z along the flange's z, out of the face) in the world.
    pub fn tool_frame(&self, chassis: &Frame) -> Frame {
        self.arm_base(chassis)
            .compose(&Frame::from_mat4(&self.arm.tool()))
    }

    /// The tool frame turned so that z points back out of the face: the frame arm cameras are
    /// mounted in (x along the flange's x, z up when the tool points down).
    pub fn tool_mount_frame(&self, chassis: &Frame) -> Frame {
        self.tool_frame(chassis).compose(&Frame::new(
            DVec3::ZERO,
            DQuat::from_rotation_x(std::f64::consts::PI),
        ))
    }

    pub fn gripper_face(&self, bodies: &RigidBodySet) -> Face {
        let f = Frame::from_pose(bodies[self.tool].position());
        Face {
            centre_m: f.p_m,
            out: f.q * DVec3::Z,
        }
    }

    /// Where deck slot `slot` clamps a brick of `length_m` by `height_m`: its centre in the
    /// chassis frame, the brick along the chassis.
    pub fn deck_slot(&self, slot: u32, length_m: f64, height_m: f64) -> Frame {
        let lanes = DECK_LANES_Y_M.len() as u32;
        let (level, lane) = (slot / lanes, slot % lanes);
        let z = self.model.size_m.z + height_m * (f64::from(level) + 0.5);
        let x = self.model.size_m.x / 2.0 - DECK_FRONT_GAP_M - length_m / 2.0;
        Frame::yaw(DVec3::new(x, DECK_LANES_Y_M[lane as usize], z), 0.0)
    }

    /// Joint angles that put the gripper face at `face_world_m`, pointing down, along `yaw_rad`
    /// (world heading), with the chassis where it is now.
    pub fn solve_face_down(
        &self,
        chassis: &Frame,
        face_world_m: DVec3,
        yaw_rad: f64,
    ) -> Result<[f64; 6], ArmError> {
        let base = self.arm_base(chassis);
        let local = base.inverse_transform_point(face_world_m);
        let base_yaw = crate::bricks::brick_yaw(&base);
        self.arm.solve_face_down(local, yaw_rad - base_yaw)
    }

    /// One step: drive the base within its limits and move the arm along its trajectory; the
    /// tool body follows the arm.
    pub fn actuate(&mut self, bodies: &mut RigidBodySet, bricks: &[Brick], dt: f64) {
        self.drive.step(&self.model.limits, dt);
        self.arm.step(dt);
        let chassis = self.chassis(bodies);
        let heading = chassis.q * DVec3::X;
        let flat = DVec3::new(heading.x, heading.y, 0.0).normalize_or_zero();
        let base = &mut bodies[self.base];
        base.set_linvel(v32(flat * self.drive.v_mps), true);
        base.set_angvel(Vec3::new(0.0, 0.0, self.drive.w_rad_s as f32), true);
        // Where the chassis will be after this step, so the tool does not lag a step behind.
        let next = Frame::new(
            chassis.p_m + flat * self.drive.v_mps * dt,
            (DQuat::from_rotation_z(self.drive.w_rad_s * dt) * chassis.q).normalize(),
        );
        follow(bodies, self.tool, self.tool_frame(&next));
        for item in self.deck.iter().flatten() {
            follow(
                bodies,
                bricks[item.brick.0 as usize].body,
                next.compose(&item.local),
            );
        }
    }

    /// The DH base and every link frame (1 to 6, the last the flange) in the world, to draw the arm.
    pub fn link_frames(&self, chassis: &Frame) -> Vec<Frame> {
        let base = self.arm_base(chassis);
        let mut m = DMat4::IDENTITY;
        let mut frames = vec![base];
        for (row, q) in self.arm.dh.iter().zip(&self.arm.q_rad) {
            m *= dh_link(row, *q);
            frames.push(base.compose(&Frame::from_mat4(&m)));
        }
        frames
    }
}

fn dh_link(row: &mason_planner::kinematics::DhRow, theta: f64) -> DMat4 {
    DMat4::from_rotation_z(theta)
        * DMat4::from_translation(DVec3::new(row.a_m, 0.0, row.d_m))
        * DMat4::from_rotation_x(row.alpha_rad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::mission::husky_ur5;

    #[test]
    fn wheel_speeds_and_body_rates_invert_each_other() {
        let w = husky_ur5().effective_track_m;
        let (l, r) = wheel_speeds(0.8, 1.2, w);
        assert!((l - (0.8 - 1.2 * 0.555 / 2.0)).abs() < 1e-12);
        let (v, yaw) = body_rates(l, r, w);
        assert!((v - 0.8).abs() < 1e-12 && (yaw - 1.2).abs() < 1e-12);
        // Spinning in place: wheels opposite.
        let (l, r) = wheel_speeds(0.0, 2.0, w);
        assert!((l + r).abs() < 1e-12 && r > 0.0);
    }

    #[test]
    fn drive_obeys_acceleration_and_speed_limits() {
        let limits = husky_ur5().limits;
        let mut d = Drive {
            cmd_v_mps: 5.0,
            cmd_w_rad_s: -9.0,
            ..Drive::default()
        };
        let dt = 0.005;
        d.step(&limits, dt);
        assert!((d.v_mps - 3.0 * dt).abs() < 1e-12);
        assert!((d.w_rad_s + 6.0 * dt).abs() < 1e-12);
        for _ in 0..1000 {
            d.step(&limits, dt);
        }
        assert_eq!(d.v_mps, 1.0);
        assert_eq!(d.w_rad_s, -2.0);
    }

    #[test]
    fn dh_links_chain_to_the_forward_kinematics() {
        let arm = Arm::new(&husky_ur5().arm).unwrap();
        let mut m = DMat4::IDENTITY;
        for (row, q) in arm.dh.iter().zip(&arm.q_rad) {
            m *= dh_link(row, *q);
        }
        assert!((m.w_axis - arm.flange().w_axis).length() < 1e-12);
    }
}
