//! Plane geometry the planner needs: poses on the ground, oriented rectangles (footprints) and
//! their overlap test. Metres and radians; x along the arena's long side, z up.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

/// A pose on the ground plane: position and yaw about z.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    pub p_m: DVec2,
    pub yaw_rad: f64,
}

impl Pose2 {
    pub fn new(p_m: DVec2, yaw_rad: f64) -> Self {
        Self { p_m, yaw_rad }
    }

    /// Maps a point given in this pose's frame into the parent frame.
    pub fn transform_point(&self, p_local: DVec2) -> DVec2 {
        self.p_m + DVec2::from_angle(self.yaw_rad).rotate(p_local)
    }

    /// `parent_from_self * self_from_other`: composes two poses.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        Pose2 {
            p_m: self.transform_point(other.p_m),
            yaw_rad: wrap_angle(self.yaw_rad + other.yaw_rad),
        }
    }
}

/// A pose in the world: position and yaw (bricks and vehicles stay level in the planner's view).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose3 {
    pub p_m: DVec3,
    pub yaw_rad: f64,
}

impl Pose3 {
    pub fn xy(&self) -> DVec2 {
        self.p_m.truncate()
    }
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a_rad: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = a_rad % two_pi;
    if a <= -std::f64::consts::PI {
        a += two_pi;
    } else if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

/// An oriented rectangle on the ground: a footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub centre_m: DVec2,
    pub half_extents_m: DVec2,
    pub yaw_rad: f64,
}

impl Rect {
    pub fn new(centre_m: DVec2, size_m: DVec2, yaw_rad: f64) -> Self {
        Self {
            centre_m,
            half_extents_m: size_m * 0.5,
            yaw_rad,
        }
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [DVec2; 4] {
        let rot = DVec2::from_angle(self.yaw_rad);
        let h = self.half_extents_m;
        [
            DVec2::new(-h.x, -h.y),
            DVec2::new(h.x, -h.y),
            DVec2::new(h.x, h.y),
            DVec2::new(-h.x, h.y),
        ]
        .map(|c| self.centre_m + rot.rotate(c))
    }

    /// True when the two rectangles share interior area (separating axis test; touching edges do
    /// not count).
    pub fn overlaps(&self, other: &Rect) -> bool {
        let axes = [
            DVec2::from_angle(self.yaw_rad),
            DVec2::from_angle(self.yaw_rad).perp(),
            DVec2::from_angle(other.yaw_rad),
            DVec2::from_angle(other.yaw_rad).perp(),
        ];
        let (a, b) = (self.corners(), other.corners());
        axes.iter().all(|axis| {
            let (a_min, a_max) = project(&a, *axis);
            let (b_min, b_max) = project(&b, *axis);
            a_min < b_max - 1e-9 && b_min < a_max - 1e-9
        })
    }

    /// True when `p_m` lies inside or on the rectangle.
    pub fn contains(&self, p_m: DVec2) -> bool {
        let local = DVec2::from_angle(-self.yaw_rad).rotate(p_m - self.centre_m);
        local.x.abs() <= self.half_extents_m.x + 1e-9 && local.y.abs() <= self.half_extents_m.y + 1e-9
    }

    /// True when every corner lies inside the axis-aligned box `[min, max]`.
    pub fn inside_box(&self, min_m: DVec2, max_m: DVec2) -> bool {
        self.corners().iter().all(|c| {
            c.x >= min_m.x - 1e-9 && c.y >= min_m.y - 1e-9 && c.x <= max_m.x + 1e-9 && c.y <= max_m.y + 1e-9
        })
    }
}

fn project(corners: &[DVec2; 4], axis: DVec2) -> (f64, f64) {
    corners
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
            let d = c.dot(axis);
            (lo.min(d), hi.max(d))
        })
}

/// Closest distance between two segments in the plane.
pub fn segment_distance(a0: DVec2, a1: DVec2, b0: DVec2, b1: DVec2) -> f64 {
    if segments_intersect(a0, a1, b0, b1) {
        return 0.0;
    }
    [
        point_segment_distance(a0, b0, b1),
        point_segment_distance(a1, b0, b1),
        point_segment_distance(b0, a0, a1),
        point_segment_distance(b1, a0, a1),
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min)
}

pub fn point_segment_distance(p: DVec2, s0: DVec2, s1: DVec2) -> f64 {
    let d = s1 - s0;
    let len2 = d.length_squared();
    if len2 < 1e-18 {
        return p.distance(s0);
    }
    let t = ((p - s0).dot(d) / len2).clamp(0.0, 1.0);
    p.distance(s0 + d * t)
}

fn segments_intersect(a0: DVec2, a1: DVec2, b0: DVec2, b1: DVec2) -> bool {
    let d1 = (a1 - a0).perp_dot(b0 - a0);
    let d2 = (a1 - a0).perp_dot(b1 - a0);
    let d3 = (b1 - b0).perp_dot(a0 - b0);
    let d4 = (b1 - b0).perp_dot(a1 - b0);
    (d1 * d2 < 0.0) && (d3 * d4 < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    #[test]
    fn rectangles_overlap_only_when_they_share_area() {
        let a = Rect::new(DVec2::ZERO, DVec2::new(2.0, 1.0), 0.0);
        assert!(a.overlaps(&Rect::new(DVec2::new(1.5, 0.0), DVec2::new(2.0, 1.0), 0.0)));
        assert!(!a.overlaps(&Rect::new(DVec2::new(2.0, 0.0), DVec2::new(2.0, 1.0), 0.0)));
        // A diamond whose bounding box overlaps but whose body does not.
        let diamond = Rect::new(
            DVec2::new(1.0 + 0.75, 0.5 + 0.75),
            DVec2::new(1.0, 1.0),
            FRAC_PI_4,
        );
        assert!(!a.overlaps(&diamond));
    }

    #[test]
    fn rotated_rect_leaves_box() {
        let r = Rect::new(DVec2::new(1.0, 1.0), DVec2::new(1.9, 0.1), 0.0);
        assert!(r.inside_box(DVec2::ZERO, DVec2::new(2.0, 2.0)));
        let r = Rect::new(DVec2::new(1.0, 1.0), DVec2::new(2.9, 0.1), FRAC_PI_4);
        assert!(!r.inside_box(DVec2::ZERO, DVec2::new(2.0, 2.0)));
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        for k in -20..20 {
            let a = wrap_angle(k as f64 * 0.7);
            assert!(a > -std::f64::consts::PI && a <= std::f64::consts::PI);
        }
    }

    #[test]
    fn segment_distance_of_crossing_and_parallel_segments() {
        let d = segment_distance(DVec2::ZERO, DVec2::X, DVec2::new(0.5, -1.0), DVec2::new(0.5, 1.0));
        assert_eq!(d, 0.0);
        let d = segment_distance(DVec2::ZERO, DVec2::X, DVec2::new(0.0, 2.0), DVec2::new(1.0, 2.0));
        assert!((d - 2.0).abs() < 1e-12);
    }
}
