//! A quadrotor as a rigid body: rotors with first-order motor lag, thrust and yaw moments from
//! rotor speed, rotor drag, and the PX4-like [`cascade`] that turns set points into rotor speeds.

pub mod cascade;

use glam::{DQuat, DVec3, Vec3};
use mason_planner::mission::{AgentId, Spin, UavModel};
use rapier3d::prelude::*;

use crate::convert::{Frame, q64, v32, v64};
use crate::magnet::{Face, Magnet};
use crate::noise::Drift;
pub use cascade::{Cascade, ControlTrace, UavSetpoint, UavState};

/// Gripper pad: square side and thickness; its lower face is the gripper face.
pub const PAD_SIDE_M: f64 = 0.12;
pub const PAD_THICKNESS_M: f64 = 0.02;
/// Clearance of the frame box beyond the rotor centres (the propellers).
pub const PROP_RADIUS_M: f64 = 0.12;
pub const FRAME_HALF_HEIGHT_M: f64 = 0.05;

#[derive(Debug, Clone)]
pub struct Uav {
    pub agent: AgentId,
    pub model: UavModel,
    pub body: RigidBodyHandle,
    /// Actual rotor speeds (rad/s), lagging their commands.
    pub rotor_rad_s: Vec<f64>,
    pub rotor_cmd_rad_s: Vec<f64>,
    pub cascade: Cascade,
    pub setpoint: UavSetpoint,
    pub trace: ControlTrace,
    pub magnet: Magnet,
    pub gps: Drift,
}

impl Uav {
    /// Puts the vehicle on the ground at `start`, resting on its gripper pad, motors off.
    pub fn spawn(physics: &mut PhysicsWorld, agent: AgentId, model: UavModel, start: Frame) -> Uav {
        let i = model.inertia_kg_m2;
        let body = RigidBodyBuilder::dynamic()
            .pose(Frame::new(start.p_m + DVec3::Z * model.gripper_offset_m, start.q).to_pose())
            .additional_mass_properties(MassProperties::new(
                Vec3::ZERO,
                model.mass_kg as f32,
                Vec3::new(i.x as f32, i.y as f32, i.z as f32),
            ))
            .can_sleep(false)
            .build();
        let span = model
            .rotors
            .iter()
            .fold(DVec3::ZERO, |m, r| m.max(r.position_flu_m.abs().extend(0.0)));
        let frame = ColliderBuilder::cuboid(
            (span.x + PROP_RADIUS_M) as f32,
            (span.y + PROP_RADIUS_M) as f32,
            FRAME_HALF_HEIGHT_M as f32,
        )
        .density(0.0)
        .friction(0.6);
        let pad = ColliderBuilder::cuboid(
            (PAD_SIDE_M / 2.0) as f32,
            (PAD_SIDE_M / 2.0) as f32,
            (PAD_THICKNESS_M / 2.0) as f32,
        )
        .translation(Vec3::new(
            0.0,
            0.0,
            (-model.gripper_offset_m + PAD_THICKNESS_M / 2.0) as f32,
        ))
        .density(0.0)
        .friction(0.8);
        let body = physics.bodies.insert(body);
        physics
            .colliders
            .insert_with_parent(frame, body, &mut physics.bodies);
        physics
            .colliders
            .insert_with_parent(pad, body, &mut physics.bodies);
        let n = model.rotors.len();
        Uav {
            agent,
            model,
            body,
            rotor_rad_s: vec![0.0; n],
            rotor_cmd_rad_s: vec![0.0; n],
            cascade: Cascade::new(),
            setpoint: UavSetpoint::Off,
            trace: ControlTrace::default(),
            magnet: Magnet::default(),
            gps: Drift::default(),
        }
    }

    pub fn frame(&self, bodies: &RigidBodySet) -> Frame {
        Frame::from_pose(bodies[self.body].position())
    }

    pub fn state(&self, bodies: &RigidBodySet) -> UavState {
        let b = &bodies[self.body];
        let attitude = q64(*b.rotation());
        UavState {
            p_m: v64(b.translation()),
            v_mps: v64(b.linvel()),
            attitude,
            rate_body_rad_s: attitude.conjugate() * v64(b.angvel()),
        }
    }

    pub fn gripper_face(&self, bodies: &RigidBodySet) -> Face {
        let f = self.frame(bodies);
        Face {
            centre_m: f.transform_point(DVec3::new(0.0, 0.0, -self.model.gripper_offset_m)),
            out: f.q * DVec3::NEG_Z,
        }
    }

    /// Fraction of full rotor speed, averaged over the rotors: what PX4 calls throttle when the
    /// thrust curve maps commands linearly to rotor speed.
    pub fn throttle(&self) -> f64 {
        self.rotor_rad_s.iter().sum::<f64>()
            / self.rotor_rad_s.len() as f64
            / self.model.max_rotor_speed_rad_s
    }

    /// Total rotor thrust now.
    pub fn thrust_n(&self) -> f64 {
        self.rotor_rad_s
            .iter()
            .map(|w| self.model.thrust_coef * w * w)
            .sum()
    }

    /// One control and actuation step: run the cascade, lag the motors, and put the rotor
    /// forces and moments on the body for the next physics step.
    pub fn actuate(&mut self, bodies: &mut RigidBodySet, dt: f64) {
        let state = self.state(bodies);
        // Position set points are in the vehicle's own (GPS) estimate, as its autonomy computes
        // them; attitude, rates and velocity come from the IMU and are taken as true.
        let estimated = UavState {
            p_m: state.p_m + self.gps.error_m,
            ..state
        };
        let (cmd, trace) = self.cascade.step(&self.model, &estimated, &self.setpoint, dt);
        self.rotor_cmd_rad_s = cmd;
        self.trace = trace;
        let m = &self.model;
        let (up, down) = (
            1.0 - (-dt / m.motor_tau_up_secs).exp(),
            1.0 - (-dt / m.motor_tau_down_secs).exp(),
        );
        for (w, c) in self.rotor_rad_s.iter_mut().zip(&self.rotor_cmd_rad_s) {
            *w += (c - *w) * if c > w { up } else { down };
        }
        let body = &mut bodies[self.body];
        body.reset_forces(true);
        body.reset_torques(true);
        let attitude: DQuat = state.attitude;
        let up = attitude * DVec3::Z;
        let origin = state.p_m;
        for (rotor, w) in m.rotors.iter().zip(&self.rotor_rad_s) {
            let thrust = m.thrust_coef * w * w;
            let at = origin + attitude * rotor.position_flu_m.extend(0.0);
            let v = v64(body.velocity_at_point(v32(at)));
            let v_perp = v - up * v.dot(up);
            let drag = -v_perp * (w.abs() * m.rotor_drag_coef);
            body.add_force_at_point(v32(up * thrust + drag), v32(at), true);
            let spin = match rotor.spin {
                Spin::Ccw => -1.0,
                Spin::Cw => 1.0,
            };
            body.add_torque(v32(up * (spin * m.moment_coef_m * thrust)), true);
        }
    }
}
