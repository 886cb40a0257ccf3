//! Routes for the ground vehicle: A* on a grid over the arena, around the footprints of the
//! piles and walls grown by the chassis' radius, then shortened to the corners that matter.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use glam::DVec2;
use mason_planner::geometry::Rect;

/// Grid cell size.
pub const CELL_M: f64 = 0.25;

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

/// Distance from a point to a rectangle (0 inside).
pub fn rect_distance(r: &Rect, p: DVec2) -> f64 {
    let local = DVec2::from_angle(-r.yaw_rad).rotate(p - r.centre_m);
    let d = local.abs() - r.half_extents_m;
    d.max(DVec2::ZERO).length()
}

#[cfg(test)]
mod tests {
    use super::*;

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
