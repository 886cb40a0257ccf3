//! Helpers both vehicles use: where the layout puts a placement's reference, which of a
//! symmetric brick's two headings to take, and whether a point is reached.

use glam::DVec3;
use mason_planner::colour::WallKind;
use mason_planner::geometry::wrap_angle;
use mason_planner::layout::Layout;
use mason_planner::messages::PlaceReference;

use crate::world::World;

/// Whether `p` lies within `tol_m` of `target`.
pub fn reached(p: DVec3, target: DVec3, tol_m: f64) -> bool {
    p.distance(target) <= tol_m
}

/// Of `yaw` and `yaw + pi` (a brick is symmetric), the heading nearer `current`.
pub fn nearest_heading(yaw: f64, current: f64) -> f64 {
    let a = wrap_angle(yaw);
    let b = wrap_angle(yaw + std::f64::consts::PI);
    if wrap_angle(a - current).abs() <= wrap_angle(b - current).abs() {
        a
    } else {
        b
    }
}

/// Where the layout puts the reference a placement is measured from: the start of the run at
/// the layer's base, or the top of the previous brick's far end.
pub fn nominal_reference(
    world: &World,
    layout: &Layout,
    wall: WallKind,
    run: u32,
    layer: u32,
    reference: PlaceReference,
) -> DVec3 {
    let Some(r) = layout.run(wall, run) else {
        return DVec3::ZERO;
    };
    let bricks = &world.mission().bricks;
    match reference {
        PlaceReference::LastBrick { slot } => {
            let prev = layout.slot(slot);
            r.point(prev.end_m, 0.0)
                .truncate()
                .extend(prev.pose.p_m.z + bricks.get(prev.colour).height_m / 2.0)
        }
        PlaceReference::Channel => {
            let base = layout
                .slots
                .iter()
                .find(|s| s.wall == wall && s.run == run && s.layer == layer)
                .map_or(r.start_m.z, |s| {
                    s.pose.p_m.z - bricks.get(s.colour).height_m / 2.0
                });
            r.point(0.0, 0.0).truncate().extend(base)
        }
    }
}
