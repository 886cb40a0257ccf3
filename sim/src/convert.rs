//! The planner speaks f64 (`glam::DVec3`); rapier speaks f32 (`glam::Vec3`). These are the only
//! crossings between the two.

use glam::{DQuat, DVec3, Quat, Vec3};
use rapier3d::math::Pose;

pub fn v32(v: DVec3) -> Vec3 {
    v.as_vec3()
}

pub fn v64(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

pub fn q64(q: Quat) -> DQuat {
    DQuat::from_xyzw(f64::from(q.x), f64::from(q.y), f64::from(q.z), f64::from(q.w))
}

pub fn q32(q: DQuat) -> Quat {
    Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize()
}

pub fn pose32(p: DVec3, q: DQuat) -> Pose {
    Pose::from_parts(v32(p), q32(q))
}

/// A world pose in f64: position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Frame {
    pub p_m: DVec3,
    pub q: DQuat,
}

impl Frame {
    pub const IDENTITY: Frame = Frame {
        p_m: DVec3::ZERO,
        q: DQuat::IDENTITY,
    };

    pub fn new(p_m: DVec3, q: DQuat) -> Self {
        Self { p_m, q }
    }

    pub fn from_pose(pose: &Pose) -> Self {
        Self {
            p_m: v64(pose.translation),
            q: q64(pose.rotation),
        }
    }

    pub fn to_pose(self) -> Pose {
        pose32(self.p_m, self.q)
    }

    pub fn yaw(p_m: DVec3, yaw_rad: f64) -> Self {
        Self::new(p_m, DQuat::from_rotation_z(yaw_rad))
    }

    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.p_m + self.q * p
    }

    pub fn inverse_transform_point(&self, p: DVec3) -> DVec3 {
        self.q.conjugate() * (p - self.p_m)
    }

    /// `self * other`: `other` is expressed in this frame.
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame::new(self.transform_point(other.p_m), (self.q * other.q).normalize())
    }

    pub fn inverse(&self) -> Frame {
        let q = self.q.conjugate();
        Frame::new(-(q * self.p_m), q)
    }

    pub fn from_mat4(m: &glam::DMat4) -> Frame {
        let (_, q, t) = m.to_scale_rotation_translation();
        Frame::new(t, q.normalize())
    }
}
