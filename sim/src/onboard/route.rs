//! Routes for the ground vehicle: A* on a grid over the arena, around the footprints of the
//! piles and walls grown by the chassis' radius, then shortened to the corners that matter.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, VecDeque};

use glam::DVec2;
use mason_planner::geometry::{Rect, wrap_angle};
use mason_planner::mission::UgvLimits;

/// Grid cell size.
pub const CELL_M: f64 = 0.25;
/// A waypoint is passed this near it, and the next one steered for.
pub const WAYPOINT_PASS_M: f64 = 0.3;
/// The route's end is reached this near it.
pub const ARRIVE_M: f64 = 0.05;
/// A waypoint that turns the route by more than this is taken at rest, turning on the spot; a
/// heading error this large stops the chassis to turn on the spot.
pub const SHARP_TURN_RAD: f64 = 0.5;
/// A turn on the spot goes on until the heading is this near: setting off further off it
/// swings the chassis off the line it is to follow (by about a fifth of a metre from 0.5 rad).
pub const ALIGNED_RAD: f64 = 0.05;
/// The drive slows for a stop, and a turn on the spot for its heading, at this fraction of the
/// vehicle's acceleration limits, so that it arrives without braking hard.
pub const BRAKE_FRACTION: f64 = 1.0 / 3.0;
/// Gain of the yaw rate on the heading error while driving.
pub const STEER_GAIN: f64 = 2.5;

#[derive(Debug, Clone)]
pub struct Grid {
    min: DVec2,
    nx: i32,
    ny: i32,
    blocked: Vec<bool>,
}

impl Grid {
    /// A grid over `[min, max]` with every cell within `clearance_m` of an obstacle blocked.
    pub fn new(min: DVec2, max: DVec2, obstacles: &[Rect], clearance_m: f64) -> Self {
        let nx = ((max.x - min.x) / CELL_M).ceil() as i32;
        let ny = ((max.y - min.y) / CELL_M).ceil() as i32;
        let centre = |ix: i32, iy: i32| min + DVec2::new(f64::from(ix) + 0.5, f64::from(iy) + 0.5) * CELL_M;
        let mut blocked = vec![false; (nx * ny) as usize];
        for iy in 0..ny {
            for ix in 0..nx {
                let c = centre(ix, iy);
                blocked[(iy * nx + ix) as usize] = c.x - min.x < clearance_m
                    || c.y - min.y < clearance_m
                    || max.x - c.x < clearance_m
                    || max.y - c.y < clearance_m;
            }
        }
        // Each obstacle marks the cells near it: none outside the square round its bounding
        // circle grown by the clearance is within the clearance of it.
        for r in obstacles {
            let reach = r.half_extents_m.length() + clearance_m;
            let lo = ((r.centre_m - min - DVec2::splat(reach)) / CELL_M - DVec2::splat(0.5)).floor();
            let hi = ((r.centre_m - min + DVec2::splat(reach)) / CELL_M - DVec2::splat(0.5)).ceil();
            let (x0, x1) = ((lo.x as i32).max(0), (hi.x as i32).min(nx - 1));
            let (y0, y1) = ((lo.y as i32).max(0), (hi.y as i32).min(ny - 1));
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    let k = (iy * nx + ix) as usize;
                    if !blocked[k] && rect_distance(r, centre(ix, iy)) < clearance_m {
                        blocked[k] = true;
                    }
                }
            }
        }
        Self { min, nx, ny, blocked }
    }

    fn cell(&self, p: DVec2) -> (i32, i32) {
        let c = (p - self.min) / CELL_M;
        (
            (c.x.floor() as i32).clamp(0, self.nx - 1),
            (c.y.floor() as i32).clamp(0, self.ny - 1),
        )
    }

    fn centre(&self, c: (i32, i32)) -> DVec2 {
        self.min + DVec2::new(f64::from(c.0) + 0.5, f64::from(c.1) + 0.5) * CELL_M
    }

    fn free(&self, c: (i32, i32)) -> bool {
        c.0 >= 0
            && c.1 >= 0
            && c.0 < self.nx
            && c.1 < self.ny
            && !self.blocked[(c.1 * self.nx + c.0) as usize]
    }

    pub fn is_free(&self, p: DVec2) -> bool {
        self.free(self.cell(p))
    }

    /// Whether the straight segment stays in free cells.
    pub fn line_free(&self, a: DVec2, b: DVec2) -> bool {
        let n = (a.distance(b) / (CELL_M / 2.0)).ceil().max(1.0) as usize;
        (0..=n).all(|k| self.is_free(a.lerp(b, k as f64 / n as f64)))
    }

    /// A route from `from` to `to` (both should be free; a blocked start is left by the nearest
    /// free cell), or `None` when `to` cannot be reached.
    pub fn route(&self, from: DVec2, to: DVec2) -> Option<Vec<DVec2>> {
        let start = self.cell(from);
        let goal = self.cell(to);
        if !self.free(goal) {
            return None;
        }
        let h = |c: (i32, i32)| {
            let d = DVec2::new(f64::from((c.0 - goal.0).abs()), f64::from((c.1 - goal.1).abs()));
            ((d.x.max(d.y) + (std::f64::consts::SQRT_2 - 1.0) * d.x.min(d.y)) * 1000.0) as u64
        };
        let mut open = BinaryHeap::new();
        let mut cost: HashMap<(i32, i32), u64> = HashMap::new();
        let mut came: HashMap<(i32, i32), (i32, i32)> = HashMap::new();
        cost.insert(start, 0);
        open.push(Reverse((h(start), start)));
        while let Some(Reverse((_, c))) = open.pop() {
            if c == goal {
                let mut cells = vec![c];
                let mut k = c;
                while let Some(p) = came.get(&k) {
                    cells.push(*p);
                    k = *p;
                }
                cells.reverse();
                let mut pts: Vec<DVec2> = cells.iter().map(|c| self.centre(*c)).collect();
                pts[0] = from;
                if let Some(last) = pts.last_mut() {
                    *last = to;
                }
                return Some(self.shorten(pts));
            }
            let g = cost[&c];
            for (dx, dy) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let n = (c.0 + dx, c.1 + dy);
                // Leaving a blocked start is allowed, entering blocked cells is not.
                if !self.free(n) {
                    continue;
                }
                let step = if dx != 0 && dy != 0 { 1414 } else { 1000 };
                let ng = g + step;
                if cost.get(&n).is_none_or(|old| ng < *old) {
                    cost.insert(n, ng);
                    came.insert(n, c);
                    open.push(Reverse((ng + h(n), n)));
                }
            }
        }
        None
    }

    /// Drops waypoints that a straight line can skip.
    fn shorten(&self, pts: Vec<DVec2>) -> Vec<DVec2> {
        let mut out = vec![pts[0]];
        let mut i = 0;
        while i + 1 < pts.len() {
            let mut j = pts.len() - 1;
            while j > i + 1 && !self.line_free(pts[i], pts[j]) {
                j -= 1;
            }
            out.push(pts[j]);
            i = j;
        }
        out
    }
}

/// The speed and yaw rate that follow `path` (the waypoints ahead, nearest first) from `at`
/// facing `heading`, within `limits`. The chassis turns on the spot towards a waypoint more
/// than [`SHARP_TURN_RAD`] off its heading, until it faces it within [`ALIGNED_RAD`]
/// (`turning` holds that it is); otherwise it steers by the heading error and drives as fast
/// as it can while still able to stop, braking at [`BRAKE_FRACTION`] of its limit, where it
/// must: at the route's end or at the next waypoint that turns the route sharply. Gentle turns
/// are taken at speed. The route's end is braked to like a sharp corner: with the arm's swing
/// round its base axis, a place no longer needs the chassis stopped within a centimetre or two
/// of where a slower creep up to the end stopped it.
pub fn follow(
    path: &VecDeque<DVec2>,
    at: DVec2,
    heading: f64,
    limits: &UgvLimits,
    turning: &mut bool,
) -> (f64, f64) {
    let Some(&next) = path.front() else {
        return (0.0, 0.0);
    };
    let d = next - at;
    let err = wrap_angle(d.to_angle() - heading);
    let w = (STEER_GAIN * err).clamp(-limits.max_yaw_rate_rad_s, limits.max_yaw_rate_rad_s);
    if err.abs() > SHARP_TURN_RAD {
        *turning = true;
    } else if err.abs() < ALIGNED_RAD {
        *turning = false;
    }
    if *turning {
        return (0.0, turn_rate(err, limits));
    }
    // How far on the route to the next place it must stop.
    let mut to_stop = d.length();
    let mut before = at;
    for (&p, &after) in path.iter().zip(path.iter().skip(1)) {
        let (into, out) = (p - before, after - p);
        if into.length() > 1e-9 && out.length() > 1e-9 && into.angle_to(out).abs() > SHARP_TURN_RAD {
            break;
        }
        to_stop += out.length();
        before = p;
    }
    (braking_speed(to_stop, limits) * err.cos(), w)
}

/// The fastest the chassis may go `left_m` short of a stop and still brake to it, braking at
/// [`BRAKE_FRACTION`] of its limit.
pub fn braking_speed(left_m: f64, limits: &UgvLimits) -> f64 {
    let brake = BRAKE_FRACTION * limits.max_accel_mps2;
    limits.max_speed_mps.min((2.0 * brake * left_m.max(0.0)).sqrt())
}

/// The yaw rate that turns the chassis on the spot through `err`, as fast as its limits allow
/// while still able to stop at the heading, braking at [`BRAKE_FRACTION`] of its limit.
pub fn turn_rate(err: f64, limits: &UgvLimits) -> f64 {
    let brake = BRAKE_FRACTION * limits.max_yaw_accel_rad_s2;
    err.signum() * limits.max_yaw_rate_rad_s.min((2.0 * brake * err.abs()).sqrt())
}

/// Distance from a point to a rectangle (0 inside).
pub fn rect_distance(r: &Rect, p: DVec2) -> f64 {
    let local = DVec2::from_angle(-r.yaw_rad).rotate(p - r.centre_m);
    let d = local.abs() - r.half_extents_m;
    d.max(DVec2::ZERO).length()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ugv::Drive;
    use mason_planner::mission::husky_ur5;

    /// Drives the Husky's rate model along `route` from its first point, facing `heading`, as
    /// the UGV's drive stage does: each waypoint passed within [`WAYPOINT_PASS_M`], the end
    /// within [`ARRIVE_M`]. Returns the sim time taken, the farthest it strayed from the route
    /// and the slowest it went between leaving the start and nearing the end.
    fn drive(route: &[DVec2], heading: f64) -> (f64, f64, f64) {
        let limits = husky_ur5().limits;
        let dt = 0.005;
        let (mut at, mut yaw, mut t) = (route[0], heading, 0.0);
        let mut path: VecDeque<DVec2> = route[1..].iter().copied().collect();
        let mut rates = Drive::default();
        let mut turning = false;
        let (mut strayed, mut slowest) = (0.0_f64, f64::INFINITY);
        let end = route[route.len() - 1];
        while let Some(&next) = path.front() {
            let pass = if path.len() == 1 {
                ARRIVE_M
            } else {
                WAYPOINT_PASS_M
            };
            if next.distance(at) < pass {
                path.pop_front();
                continue;
            }
            (rates.cmd_v_mps, rates.cmd_w_rad_s) = follow(&path, at, yaw, &limits, &mut turning);
            rates.step(&limits, dt);
            at += DVec2::from_angle(yaw) * rates.v_mps * dt;
            yaw += rates.w_rad_s * dt;
            t += dt;
            let off = route
                .windows(2)
                .map(|w| {
                    let (a, b) = (w[0], w[1]);
                    let k = ((at - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                    at.distance(a.lerp(b, k))
                })
                .fold(f64::INFINITY, f64::min);
            strayed = strayed.max(off);
            if at.distance(route[0]) > 1.0 && at.distance(end) > 1.0 {
                slowest = slowest.min(rates.v_mps);
            }
            assert!(t < 120.0, "never arrived: at {at}, {} waypoints left", path.len());
        }
        (t, strayed, slowest)
    }

    #[test]
    fn a_gentle_bend_is_taken_at_speed_and_the_route_ends_within_reach_of_its_point() {
        let bend = 0.3_f64;
        let route = [
            DVec2::ZERO,
            DVec2::new(10.0, 0.0),
            DVec2::new(10.0, 0.0) + DVec2::from_angle(bend) * 10.0,
        ];
        let (t, strayed, slowest) = drive(&route, 0.0);
        // 20 m at 1 m/s, a third of a second to reach speed, and a second braking to the end
        // at a third of the Husky's 3 m/s² limit.
        assert!(t > 20.0 && t < 21.8, "{t} s");
        assert!(slowest > 0.9, "slowed to {slowest} m/s at the bend");
        assert!(strayed < 0.1, "strayed {strayed} m");
    }

    #[test]
    fn a_sharp_corner_is_taken_at_rest_turning_on_the_spot_near_it() {
        let route = [DVec2::ZERO, DVec2::new(8.0, 0.0), DVec2::new(8.0, 6.0)];
        let (t, strayed, _) = drive(&route, 0.0);
        // 14 m with two stops and a quarter turn between: under 14 s plus a second per start
        // and stop and two for the turn.
        assert!(t > 14.0 && t < 20.0, "{t} s");
        // It stops short of the corner, where it passes the waypoint, and heads for the end
        // from there: the corner is cut by less than the passing distance, never swung wide.
        assert!(strayed < WAYPOINT_PASS_M, "strayed {strayed} m");
    }

    #[test]
    fn a_turn_on_the_spot_settles_on_its_heading() {
        let limits = husky_ur5().limits;
        let (dt, target) = (0.005, 2.5_f64);
        let (mut yaw, mut t) = (0.0_f64, 0.0);
        let mut rates = Drive::default();
        while wrap_angle(target - yaw).abs() > 0.01 || rates.w_rad_s.abs() > 1e-9 {
            let err = wrap_angle(target - yaw);
            rates.cmd_w_rad_s = if err.abs() > 0.01 {
                turn_rate(err, &limits)
            } else {
                0.0
            };
            rates.step(&limits, dt);
            yaw += rates.w_rad_s * dt;
            t += dt;
            assert!(t < 10.0, "still turning at {yaw} rad");
        }
        assert!(wrap_angle(target - yaw).abs() < 0.015, "ended at {yaw} rad");
        // 2.5 rad at 2 rad/s, with a second to brake at a third of the 6 rad/s² limit.
        assert!(t < 2.5, "{t} s");
    }

    #[test]
    fn a_grid_blocks_exactly_the_cells_within_the_clearance_of_an_obstacle_or_the_edge() {
        let (min, max) = (DVec2::new(-2.0, 1.0), DVec2::new(18.0, 13.0));
        let obstacles: Vec<Rect> = (0..12)
            .map(|k| {
                let k = f64::from(k);
                Rect::new(
                    DVec2::new(1.3 * k - 1.0, 2.0 + (k * 0.7).sin() * 4.0 + 4.0),
                    DVec2::new(0.2 + 0.3 * k, 1.8 - 0.1 * k),
                    0.4 * k,
                )
            })
            .collect();
        for clearance in [0.3, 0.75, 1.52] {
            let grid = Grid::new(min, max, &obstacles, clearance);
            let mut blocked = 0;
            for iy in 0..grid.ny {
                for ix in 0..grid.nx {
                    let c = grid.centre((ix, iy));
                    let expected = c.x - min.x < clearance
                        || c.y - min.y < clearance
                        || max.x - c.x < clearance
                        || max.y - c.y < clearance
                        || obstacles.iter().any(|r| rect_distance(r, c) < clearance);
                    assert_eq!(grid.free((ix, iy)), !expected, "cell {ix}, {iy} at {clearance} m");
                    blocked += usize::from(expected);
                }
            }
            assert!(blocked > 0 && blocked < (grid.nx * grid.ny) as usize);
        }
    }

    #[test]
    fn routes_go_around_an_obstacle_and_keep_clear() {
        let wall = Rect::new(DVec2::new(10.0, 10.0), DVec2::new(0.4, 8.0), 0.0);
        let grid = Grid::new(
            DVec2::ZERO,
            DVec2::new(20.0, 20.0),
            std::slice::from_ref(&wall),
            0.7,
        );
        let path = grid.route(DVec2::new(5.0, 10.0), DVec2::new(15.0, 10.0)).unwrap();
        assert!(path.len() >= 3, "{path:?}");
        for w in path.windows(2) {
            let n = (w[0].distance(w[1]) / 0.05).ceil() as usize;
            for k in 0..=n {
                let p = w[0].lerp(w[1], k as f64 / n as f64);
                assert!(rect_distance(&wall, p) > 0.5, "{p} too near the wall");
            }
        }
        assert!(
            grid.route(DVec2::new(5.0, 10.0), DVec2::new(10.0, 10.0))
                .is_none()
        );
    }
}
