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

/// A heading seen further than this from the layout's (in the chassis frame, whose heading the
/// vehicle knows to a degree or two) is of another line: the end of a channel, a brick lying
/// across a run, a plate's other side. The layout's heading is trusted there, as a reference
/// seen too far from its place is on a UAV. Seen, the UGV laid the first red bricks of a layer
/// turned 90 degrees on about one trial in three, and its look after the place, which judges
/// the position only, booked them laid. Test: `a_heading_seen_across_the_layout_s_is_not_trusted`.
pub const MAX_HEADING_OFF_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// The heading to take a brick along, in the chassis frame: `seen_rad`, as the arm camera
/// measured it, where it agrees with `layout_rad` to within [`MAX_HEADING_OFF_RAD`] (either way
/// along the brick), else `layout_rad`.
pub fn trusted_heading(seen_rad: f64, layout_rad: f64) -> f64 {
    let off_rad = wrap_angle(2.0 * (seen_rad - layout_rad)).abs() / 2.0;
    if off_rad > MAX_HEADING_OFF_RAD {
        layout_rad
    } else {
        seen_rad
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn a_heading_seen_across_the_layout_s_is_not_trusted() {
        let layout_rad = 0.4;
        // Seen a degree or two off, either way along the brick: what was seen.
        for seen in [layout_rad + 0.03, layout_rad - 0.03, layout_rad + PI - 0.02] {
            assert_eq!(trusted_heading(seen, layout_rad), seen);
        }
        // Across it, or well off it: the layout's.
        for seen in [
            layout_rad + FRAC_PI_2,
            layout_rad - FRAC_PI_2 + 0.05,
            layout_rad + 0.5,
        ] {
            assert_eq!(trusted_heading(seen, layout_rad), layout_rad);
        }
    }
}
