//! Lawn-mower exploration: the arena split into one strip per UAV, each swept with tracks as
//! wide as the down camera sees from the exploration altitude, less the overlap.

use glam::{DVec2, DVec3};

/// Track spacing from a camera's ground footprint width and the wanted overlap.
pub fn track_width_m(footprint_width_m: f64, overlap: f64) -> f64 {
    footprint_width_m * (1.0 - overlap.clamp(0.0, 0.9))
}

/// Splits `[0, size.x] x [0, size.y]` into `n` strips along x.
pub fn strips(size_m: DVec2, n: usize) -> Vec<(DVec2, DVec2)> {
    let n = n.max(1);
    let w = size_m.x / n as f64;
    (0..n)
        .map(|i| {
            (
                DVec2::new(w * i as f64, 0.0),
                DVec2::new(w * (i + 1) as f64, size_m.y),
            )
        })
        .collect()
}

/// Waypoints sweeping the region `[min, max]` with tracks along y, `track_m` apart, the first
/// and last half a track in from the edges so the footprint covers the region exactly.
pub fn lawnmower(min_m: DVec2, max_m: DVec2, track_m: f64, altitude_m: f64) -> Vec<DVec3> {
    let width = max_m.x - min_m.x;
    let tracks = (width / track_m.max(1e-3)).ceil().max(1.0) as usize;
    let spacing = width / tracks as f64;
    let margin_y = (track_m / 2.0).min((max_m.y - min_m.y) / 2.0);
    let mut points = Vec::with_capacity(tracks * 2);
    for k in 0..tracks {
        let x = min_m.x + spacing * (k as f64 + 0.5);
        let (y0, y1) = (min_m.y + margin_y, max_m.y - margin_y);
        let (a, b) = if k % 2 == 0 { (y0, y1) } else { (y1, y0) };
        points.push(DVec3::new(x, a, altitude_m));
        points.push(DVec3::new(x, b, altitude_m));
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracks_cover_the_whole_strip() {
        let (min, max) = (DVec2::new(0.0, 0.0), DVec2::new(50.0 / 3.0, 40.0));
        let footprint = 16.78; // an 80 degree camera at 10 m
        let track = track_width_m(footprint, 0.2);
        let points = lawnmower(min, max, track, 10.0);
        // Sample the strip and check every point is within half a footprint of a track.
        for i in 0..=100 {
            for j in 0..=100 {
                let p = DVec2::new(
                    min.x + (max.x - min.x) * i as f64 / 100.0,
                    max.y * j as f64 / 100.0,
                );
                let seen = points.chunks(2).any(|t| {
                    let (a, b) = (t[0].truncate(), t[1].truncate());
                    (p.x - a.x).abs() <= footprint / 2.0
                        && p.y >= a.y.min(b.y) - footprint / 2.0
                        && p.y <= a.y.max(b.y) + footprint / 2.0
                });
                assert!(seen, "{p} is not covered");
            }
        }
    }

    #[test]
    fn strips_tile_the_arena() {
        let s = strips(DVec2::new(50.0, 40.0), 3);
        assert_eq!(s.len(), 3);
        assert_eq!(s[0].0.x, 0.0);
        assert_eq!(s[2].1.x, 50.0);
        assert!((s[0].1.x - s[1].0.x).abs() < 1e-12);
    }
}
