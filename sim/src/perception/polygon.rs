//! Image-plane polygons: clipping to the image, convex hulls and exact moments, so the oracle
//! reports the centre, area and yaw a pixel-counting detector would measure on a filled blob.

use glam::{DVec2, DVec3};

/// Clips a polygon in the optical frame to the half space z >= `near` (Sutherland-Hodgman).
pub fn clip_near(points: &[DVec3], near: f64) -> Vec<DVec3> {
    let mut out = Vec::new();
    for (i, a) in points.iter().enumerate() {
        let b = points[(i + 1) % points.len()];
        let (ina, inb) = (a.z >= near, b.z >= near);
        if ina {
            out.push(*a);
        }
        if ina != inb {
            let t = (near - a.z) / (b.z - a.z);
            out.push(*a + (b - *a) * t);
        }
    }
    out
}

/// Clips a polygon to the rectangle [0, w] x [0, h].
pub fn clip_rect(points: &[DVec2], w: f64, h: f64) -> Vec<DVec2> {
    let edges: [(DVec2, f64); 4] = [(DVec2::X, 0.0), (-DVec2::X, -w), (DVec2::Y, 0.0), (-DVec2::Y, -h)];
    let mut poly = points.to_vec();
    for (n, c) in edges {
        if poly.is_empty() {
            break;
        }
        let inside = |p: DVec2| p.dot(n) >= c;
        let mut out = Vec::new();
        for (i, a) in poly.iter().enumerate() {
            let b = poly[(i + 1) % poly.len()];
            if inside(*a) {
                out.push(*a);
            }
            if inside(*a) != inside(b) {
                let t = (c - a.dot(n)) / (b - *a).dot(n);
                out.push(*a + (b - *a) * t);
            }
        }
        poly = out;
    }
    poly
}

/// Convex hull (Andrew's monotone chain), counter-clockwise in a y-up sense.
pub fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(p.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for q in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], *q) <= 0.0 {
                hull.pop();
            }
            hull.push(*q);
        }
        hull.pop();
    }
    hull
}

/// Area, centroid and central second moments of a simple polygon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    pub area: f64,
    pub centroid: DVec2,
    pub mu20: f64,
    pub mu02: f64,
    pub mu11: f64,
}

impl Moments {
    pub fn of(poly: &[DVec2]) -> Option<Moments> {
        if poly.len() < 3 {
            return None;
        }
        let (mut a, mut cx, mut cy, mut ixx, mut iyy, mut ixy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for (i, p) in poly.iter().enumerate() {
            let q = poly[(i + 1) % poly.len()];
            let c = p.x * q.y - q.x * p.y;
            a += c;
            cx += (p.x + q.x) * c;
            cy += (p.y + q.y) * c;
            ixx += (p.x * p.x + p.x * q.x + q.x * q.x) * c;
            iyy += (p.y * p.y + p.y * q.y + q.y * q.y) * c;
            ixy += (p.x * q.y + 2.0 * p.x * p.y + 2.0 * q.x * q.y + q.x * p.y) * c;
        }
        a /= 2.0;
        if a.abs() < 1e-12 {
            return None;
        }
        let centroid = DVec2::new(cx / (6.0 * a), cy / (6.0 * a));
        Some(Moments {
            area: a.abs(),
            centroid,
            mu20: ixx / (12.0 * a) - centroid.x * centroid.x,
            mu02: iyy / (12.0 * a) - centroid.y * centroid.y,
            mu11: ixy / (24.0 * a) - centroid.x * centroid.y,
        })
    }

    /// Major-axis angle, 0.5 atan2(2 mu11, mu20 - mu02), in (-90, 90] degrees (image x right,
    /// y down), as `docs/reference/vehicles.md` fixes it.
    pub fn yaw_deg(&self) -> f64 {
        normalise_axis_deg((0.5 * (2.0 * self.mu11).atan2(self.mu20 - self.mu02)).to_degrees())
    }
}

/// An axis angle (defined modulo 180 degrees) in (-90, 90].
pub fn normalise_axis_deg(a: f64) -> f64 {
    let r = a.rem_euclid(180.0);
    if r > 90.0 { r - 180.0 } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(c: DVec2, w: f64, h: f64, angle_deg: f64) -> Vec<DVec2> {
        let r = DVec2::from_angle(angle_deg.to_radians());
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|(x, y)| c + r.rotate(DVec2::new(x * w / 2.0, y * h / 2.0)))
            .collect()
    }

    #[test]
    fn moments_of_a_rotated_rectangle() {
        for angle in [0.0, 30.0, -45.0, 89.0, 120.0] {
            let m = Moments::of(&rect(DVec2::new(100.0, 50.0), 40.0, 10.0, angle)).unwrap();
            assert!((m.area - 400.0).abs() < 1e-9);
            assert!((m.centroid - DVec2::new(100.0, 50.0)).length() < 1e-9);
            assert!(
                (m.yaw_deg() - normalise_axis_deg(angle)).abs() < 1e-9,
                "{angle}: {}",
                m.yaw_deg()
            );
            // Major axis variance of a uniform bar: L^2 / 12.
            let major =
                (m.mu20 + m.mu02) / 2.0 + (((m.mu20 - m.mu02) / 2.0).powi(2) + m.mu11 * m.mu11).sqrt();
            assert!((major - 40.0 * 40.0 / 12.0).abs() < 1e-9);
        }
    }

    #[test]
    fn clockwise_and_counter_clockwise_agree() {
        let mut p = rect(DVec2::new(3.0, 4.0), 2.0, 1.0, 20.0);
        let a = Moments::of(&p).unwrap();
        p.reverse();
        let b = Moments::of(&p).unwrap();
        assert!((a.area - b.area).abs() < 1e-12 && (a.yaw_deg() - b.yaw_deg()).abs() < 1e-9);
    }

    #[test]
    fn clipping_to_the_image_cuts_the_area() {
        let p = rect(DVec2::new(0.0, 50.0), 40.0, 20.0, 0.0);
        let clipped = clip_rect(&p, 640.0, 480.0);
        let m = Moments::of(&clipped).unwrap();
        assert!((m.area - 400.0).abs() < 1e-9);
        assert!((m.centroid.x - 10.0).abs() < 1e-9);
        assert!(clip_rect(&rect(DVec2::new(-100.0, 50.0), 10.0, 10.0, 0.0), 640.0, 480.0).is_empty());
    }

    #[test]
    fn hull_of_a_box_projection_is_its_outline() {
        let pts = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.5, 0.5),
        ];
        let hull = convex_hull(&pts);
        assert_eq!(hull.len(), 4);
        assert!((Moments::of(&hull).unwrap().area - 1.0).abs() < 1e-12);
    }

    #[test]
    fn near_clipping_keeps_the_front_part() {
        let quad = [
            DVec3::new(-1.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(-1.0, 0.0, 1.0),
        ];
        let c = clip_near(&quad, 0.5);
        assert_eq!(c.len(), 4);
        assert!(c.iter().all(|p| p.z >= 0.5 - 1e-12));
    }
}
