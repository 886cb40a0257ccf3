//! What there is to draw, as plain solids: the site's boxes, every brick with its white plates,
//! and the vehicles as simple procedural shapes (the quadrotor's frame, arms, rotors and
//! gripper; the Husky's body and wheels; the UR5's links posed by its joints). The renderer
//! turns these into instances; nothing here knows of GPUs.
//!
//! A camera does not see the vehicle it is mounted on, nor the brick that vehicle holds: the
//! mounts are taken to look past their own airframe, as the oracle assumes.

use glam::{DQuat, DVec3};
use mason_planner::mission::AgentId;

use crate::bricks::{BrickId, BrickState};
use crate::convert::Frame;
use crate::palette::{self, Rgb8};
use crate::site::SitePart;
use crate::uav::{FRAME_HALF_HEIGHT_M, PAD_SIDE_M, PAD_THICKNESS_M, PROP_RADIUS_M};
use crate::ugv::{CLEARANCE_M, TOOL_PAD_SIDE_M};
use crate::world::{Vehicle, World};

/// Plates stand this far proud of the brick's top, so they never fight it for depth.
pub const PLATE_PROUD_M: f64 = 0.002;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// The cube [-1, 1]^3, scaled by the half extents.
    Cube,
    /// A cylinder along z of radius 1 and half height 1, scaled by the half extents.
    Cylinder,
}

/// What a solid belongs to, for selecting it in a view and for hiding a camera's own vehicle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Owner {
    Site(SitePart),
    Brick(BrickId),
    Vehicle(AgentId),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    pub shape: Shape,
    pub frame: Frame,
    pub half_m: DVec3,
    pub rgb: Rgb8,
    pub owner: Owner,
}

/// Every solid of the world now, but the ground (the renderer draws it with its grid) and, when
/// `viewer` is given, that vehicle and the brick it holds.
pub fn solids(world: &World, viewer: Option<&AgentId>) -> Vec<Solid> {
    let mut out = Vec::with_capacity(world.site().len() + world.bricks().len() * 3 + 64);
    for b in world.site() {
        if b.part == SitePart::Ground {
            continue;
        }
        out.push(Solid {
            shape: Shape::Cube,
            frame: b.frame,
            half_m: b.half_m,
            rgb: site_colour(b.part),
            owner: Owner::Site(b.part),
        });
    }
    for b in world.bricks() {
        if let (Some(v), BrickState::Gripped { agent }) = (viewer, &b.state)
            && v == agent
        {
            continue;
        }
        let pose = world.brick_frame(b.id);
        let owner = Owner::Brick(b.id);
        out.push(Solid {
            shape: Shape::Cube,
            frame: pose,
            half_m: b.size_m / 2.0,
            rgb: palette::brick(b.colour),
            owner: owner.clone(),
        });
        for plate in &b.plates {
            let centre = DVec3::new(plate.offset_m, 0.0, b.size_m.z / 2.0 + PLATE_PROUD_M / 2.0);
            out.push(Solid {
                shape: Shape::Cube,
                frame: pose.compose(&Frame::new(centre, DQuat::IDENTITY)),
                half_m: DVec3::new(plate.length_m / 2.0, plate.width_m / 2.0, PLATE_PROUD_M / 2.0),
                rgb: palette::PLATE,
                owner: owner.clone(),
            });
        }
    }
    for v in world.vehicles() {
        if viewer == Some(v.agent()) {
            continue;
        }
        let Ok(frame) = world.vehicle_frame(v.agent()) else {
            continue;
        };
        match v {
            Vehicle::Uav(u) => uav_solids(&mut out, u, &frame),
            Vehicle::Ugv(u) => ugv_solids(&mut out, u, &frame),
        }
    }
    out
}

pub fn site_colour(part: SitePart) -> Rgb8 {
    match part {
        SitePart::Ground => palette::GROUND,
        SitePart::Net => palette::NET,
        SitePart::UavPileChannel => palette::PILE_CHANNEL,
        SitePart::UavWallFacade => palette::FACADE,
        SitePart::UavWallChannelFloor | SitePart::UavWallChannelSide => palette::CHANNEL_STEEL,
        SitePart::UgvWallBase => palette::UGV_BASE,
    }
}

fn push(out: &mut Vec<Solid>, owner: &Owner, shape: Shape, frame: Frame, half_m: DVec3, rgb: Rgb8) {
    out.push(Solid {
        shape,
        frame,
        half_m,
        rgb,
        owner: owner.clone(),
    });
}

fn uav_solids(out: &mut Vec<Solid>, u: &crate::uav::Uav, body: &Frame) {
    let owner = Owner::Vehicle(u.agent.clone());
    let at = |p: DVec3| body.compose(&Frame::new(p, DQuat::IDENTITY));
    let hub = DVec3::new(0.12, 0.12, FRAME_HALF_HEIGHT_M * 0.6);
    push(out, &owner, Shape::Cube, at(DVec3::ZERO), hub, palette::UAV_BODY);
    for r in &u.model.rotors {
        let tip = r.position_flu_m.extend(0.0);
        let len = tip.length();
        let yaw = tip.y.atan2(tip.x);
        let arm = body.compose(&Frame::new(tip / 2.0, DQuat::from_rotation_z(yaw)));
        push(
            out,
            &owner,
            Shape::Cube,
            arm,
            DVec3::new(len / 2.0, 0.015, 0.015),
            palette::UAV_BODY,
        );
        let rotor = at(tip + DVec3::Z * FRAME_HALF_HEIGHT_M * 0.6);
        push(
            out,
            &owner,
            Shape::Cylinder,
            rotor,
            DVec3::new(PROP_RADIUS_M, PROP_RADIUS_M, 0.005),
            palette::UAV_ROTOR,
        );
    }
    // The gripper: a rod down to the pad at the gripper face.
    let face = u.model.gripper_offset_m;
    push(
        out,
        &owner,
        Shape::Cube,
        at(DVec3::Z * (-face / 2.0)),
        DVec3::new(0.02, 0.02, face / 2.0),
        palette::GRIPPER,
    );
    push(
        out,
        &owner,
        Shape::Cube,
        at(DVec3::Z * (-face + PAD_THICKNESS_M / 2.0)),
        DVec3::new(PAD_SIDE_M / 2.0, PAD_SIDE_M / 2.0, PAD_THICKNESS_M / 2.0),
        palette::GRIPPER,
    );
}

fn ugv_solids(out: &mut Vec<Solid>, u: &crate::ugv::Ugv, chassis: &Frame) {
    let owner = Owner::Vehicle(u.agent.clone());
    let m = &u.model;
    let body_h = m.size_m.z - CLEARANCE_M;
    push(
        out,
        &owner,
        Shape::Cube,
        chassis.compose(&Frame::new(
            DVec3::Z * (CLEARANCE_M + body_h / 2.0),
            DQuat::IDENTITY,
        )),
        DVec3::new(m.size_m.x / 2.0 - 0.05, m.size_m.y / 2.0 - 0.08, body_h / 2.0),
        palette::HUSKY_BODY,
    );
    let r = m.wheel_radius_m;
    for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let wheel = chassis.compose(&Frame::new(
            DVec3::new(sx * m.wheelbase_m / 2.0, sy * m.track_m / 2.0, r),
            DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2),
        ));
        push(
            out,
            &owner,
            Shape::Cylinder,
            wheel,
            DVec3::new(r, r, 0.05),
            palette::HUSKY_WHEEL,
        );
    }
    // The UR5: a cylinder per link between successive DH frames, and the tool pad.
    let links = u.link_frames(chassis);
    for pair in links.windows(2) {
        let (a, b) = (pair[0].p_m, pair[1].p_m);
        let d = b - a;
        let len = d.length();
        if len < 1e-3 {
            continue;
        }
        let q = DQuat::from_rotation_arc(DVec3::Z, d / len);
        push(
            out,
            &owner,
            Shape::Cylinder,
            Frame::new((a + b) / 2.0, q),
            DVec3::new(0.045, 0.045, len / 2.0),
            palette::ARM_LINK,
        );
    }
    let tool = u.tool_frame(chassis);
    push(
        out,
        &owner,
        Shape::Cube,
        tool.compose(&Frame::new(DVec3::Z * -0.01, DQuat::IDENTITY)),
        DVec3::new(TOOL_PAD_SIDE_M / 2.0, TOOL_PAD_SIDE_M / 2.0, 0.01),
        palette::GRIPPER,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::mission::Mission;

    fn world() -> World {
        World::new(&Mission::embedded_default().unwrap()).unwrap()
    }

    #[test]
    fn every_brick_is_drawn_with_its_plates_and_the_ground_is_left_to_the_renderer() {
        let w = world();
        let s = solids(&w, None);
        let plates: usize = w.bricks().iter().map(|b| b.plates.len()).sum();
        let brick_solids = s.iter().filter(|s| matches!(s.owner, Owner::Brick(_))).count();
        assert_eq!(brick_solids, w.bricks().len() + plates);
        assert!(!s.iter().any(|s| s.owner == Owner::Site(SitePart::Ground)));
        let white = s.iter().filter(|s| s.rgb == palette::PLATE).count();
        assert_eq!(white, plates);
    }

    #[test]
    fn a_camera_does_not_see_its_own_vehicle() {
        let w = world();
        let me = w.vehicles()[0].agent().clone();
        let all = solids(&w, None);
        let mine = solids(&w, Some(&me));
        assert!(all.iter().any(|s| s.owner == Owner::Vehicle(me.clone())));
        assert!(!mine.iter().any(|s| s.owner == Owner::Vehicle(me.clone())));
        assert!(mine.len() < all.len());
    }
}
