//! The electro-permanent magnet gripper: it holds a brick only when switched on with its face on
//! a white steel plate, through a fixed joint between gripper and brick.

use glam::DVec3;
use rapier3d::prelude::ImpulseJointHandle;
use serde::Serialize;

use crate::bricks::{Brick, BrickId};
use crate::convert::Frame;

/// Largest angle between the gripper face and a plate at which the magnet still closes on it.
pub const MAX_TILT_DEG: f64 = 20.0;
/// How far the face may sink into a plate (contact solver penetration) and still count as on it.
pub const PENETRATION_M: f64 = 0.01;

/// The gripper's face: its centre and the direction it grips towards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    pub centre_m: DVec3,
    pub out: DVec3,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Held {
    pub brick: BrickId,
    pub plate: usize,
    pub joint: ImpulseJointHandle,
    /// Where the brick sits in the gripper body's frame while held.
    pub local: Frame,
}

/// What the magnet is doing, as its driver reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum MagnetStatus {
    Off,
    /// On and waiting for a plate.
    On,
    /// On, touched a plate and did not hold it; switch off and on to try again.
    Failed {
        brick: BrickId,
    },
    Holding {
        brick: BrickId,
    },
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Magnet {
    pub on: bool,
    pub held: Option<Held>,
    /// The last attempt of this on-cycle failed on this brick.
    pub failed_on: Option<BrickId>,
    /// Injected fault: the next attach fails.
    pub fail_next: bool,
}

impl Magnet {
    pub fn status(&self) -> MagnetStatus {
        match (self.on, self.held, self.failed_on) {
            (_, Some(h), _) => MagnetStatus::Holding { brick: h.brick },
            (true, None, Some(brick)) => MagnetStatus::Failed { brick },
            (true, None, None) => MagnetStatus::On,
            (false, None, _) => MagnetStatus::Off,
        }
    }
}

/// The plate of `brick` (at `pose`) the face is on, if any: the face within `reach_m` of the
/// plate's surface, its centre over the plate, and facing it within [`MAX_TILT_DEG`].
pub fn plate_under(face: &Face, brick: &Brick, pose: &Frame, reach_m: f64) -> Option<usize> {
    let up = pose.q * DVec3::Z;
    if face.out.dot(-up) < MAX_TILT_DEG.to_radians().cos() {
        return None;
    }
    let local = pose.inverse_transform_point(face.centre_m);
    let gap = local.z - brick.size_m.z / 2.0;
    if !(-PENETRATION_M..=reach_m).contains(&gap) {
        return None;
    }
    brick
        .plates
        .iter()
        .position(|p| (local.x - p.offset_m).abs() <= p.length_m / 2.0 && local.y.abs() <= p.width_m / 2.0)
}
