//! Where the UGV must stand to place a brick: candidate base poses beside a wall segment, each
//! checked with the arm's analytic inverse kinematics.

use glam::{DMat4, DVec2, DVec3};

use crate::geometry::{Pose2, Rect, wrap_angle};
use crate::kinematics;
use crate::layout::{Run, Slot};
use crate::mission::UgvModel;

/// Space kept between the chassis and the wall segment's edge.
pub const BASE_CLEARANCE_M: f64 = 0.1;

/// A chassis pose from which the arm reaches a slot, and the joint angles that do it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasePose {
    pub chassis: Pose2,
    pub q_rad: [f64; 6],
}

/// Whether the chassis at `chassis`, with [`BASE_CLEARANCE_M`] all round, keeps off every run in
/// `others`. Near a corner, a pose beside one run can stand on the next.
pub fn clear_of_runs<'a>(ugv: &UgvModel, chassis: &Pose2, others: impl IntoIterator<Item = &'a Run>) -> bool {
    let body = Rect::new(
        chassis.p_m,
        ugv.size_m.truncate() + DVec2::splat(2.0 * BASE_CLEARANCE_M),
        chassis.yaw_rad,
    );
    others.into_iter().all(|r| !body.overlaps(&r.footprint()))
}

/// The first base pose beside `run`, clear of the wall's `other_runs`, from which the arm places
/// the brick of `slot` (gripper face on the brick's top, pointing down, along the brick), trying
/// beside and facing the wall on both sides. `None` when no candidate is reachable.
pub fn base_pose_for(
    ugv: &UgvModel,
    run: &Run,
    other_runs: &[&Run],
    slot: &Slot,
    brick_height_m: f64,
) -> Option<BasePose> {
    let dh: [crate::mission::DhRow; 6] = ugv.arm.dh.clone().try_into().ok()?;
    let limit = ugv.arm.joint_limit_deg.to_radians();
    let top = slot.pose.p_m + DVec3::Z * (brick_height_m / 2.0);
    let along = (slot.start_m + slot.end_m) / 2.0;
    let side = run.dir.perp();
    let half_width = run.width_m / 2.0;
    let mount = ugv.arm.mount_xyz_m;
    let mut candidates = Vec::new();
    for sign in [1.0, -1.0] {
        // Facing the wall: the front bumper a clearance off the segment's edge.
        let standoff = half_width + BASE_CLEARANCE_M + ugv.size_m.x / 2.0;
        for shift in [0.0, -0.2, 0.2] {
            let p = run.start_m.truncate() + run.dir * (along + shift) + side * (sign * standoff);
            candidates.push(Pose2::new(p, (-side * sign).to_angle()));
        }
        // Alongside: the arm's mount beside the brick, either heading.
        let standoff = half_width + BASE_CLEARANCE_M + ugv.size_m.y / 2.0;
        for heading in [1.0, -1.0] {
            for shift in [0.0, -0.2, 0.2] {
                let p = run.start_m.truncate()
                    + run.dir * (along + shift - heading * mount.x)
                    + side * (sign * standoff);
                candidates.push(Pose2::new(p, (run.dir * heading).to_angle()));
            }
        }
    }
    candidates.into_iter().find_map(|chassis| {
        if !clear_of_runs(ugv, &chassis, other_runs.iter().copied()) {
            return None;
        }
        let q_rad = solve(&dh, ugv, &chassis, top, slot.pose.yaw_rad, limit)?;
        Some(BasePose { chassis, q_rad })
    })
}

/// Joint angles that put the gripper face at `target_in_world`, pointing down, along `yaw_rad`
/// (or its reverse: a brick is symmetric), with the chassis at `chassis`.
pub fn solve(
    dh: &[crate::mission::DhRow; 6],
    ugv: &UgvModel,
    chassis: &Pose2,
    target_in_world: DVec3,
    yaw_rad: f64,
    limit_rad: f64,
) -> Option<[f64; 6]> {
    let mount = ugv.arm.mount_xyz_m;
    let base = chassis.compose(&Pose2::new(mount.truncate(), ugv.arm.mount_yaw_deg.to_radians()));
    let rel = DVec2::from_angle(-base.yaw_rad).rotate(target_in_world.truncate() - base.p_m);
    let flange = DVec3::new(rel.x, rel.y, target_in_world.z - mount.z + ugv.arm.tool_length_m);
    for flip in [0.0, std::f64::consts::PI] {
        let pose: DMat4 = kinematics::flange_down_pose(flange, wrap_angle(yaw_rad - base.yaw_rad + flip));
        let solutions: Vec<[f64; 6]> = kinematics::inverse(dh, &pose)
            .into_iter()
            .filter(|q| kinematics::within_limits(q, limit_rad))
            .collect();
        if let Some(q) = kinematics::nearest(
            &solutions,
            &[0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0],
        ) {
            return Some(q);
        }
    }
    None
}
