//! Synthetic test images: polygons filled in palette colours under a shading factor.

use glam::DVec2;
use image::{Rgba, RgbaImage};

use crate::palette::Rgb8;
use crate::perception::polygon::Moments;

/// An image of `w` x `h` filled with `rgb` shaded by `f`.
pub fn canvas(w: u32, h: u32, rgb: Rgb8, f: f32) -> RgbaImage {
    RgbaImage::from_pixel(w, h, shaded(rgb, f))
}

pub fn shaded(rgb: Rgb8, f: f32) -> Rgba<u8> {
    let [r, g, b] = rgb.map(|c| (f32::from(c) * f).round().clamp(0.0, 255.0) as u8);
    Rgba([r, g, b, 255])
}

/// Fills the pixels whose centres lie inside `poly` (even-odd rule).
pub fn fill(img: &mut RgbaImage, poly: &[DVec2], rgb: Rgb8, f: f32) {
    let colour = shaded(rgb, f);
    let (lo, hi) = poly
        .iter()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let x0 = lo.x.floor().max(0.0) as u32;
    let y0 = lo.y.floor().max(0.0) as u32;
    let x1 = (hi.x.ceil().max(0.0) as u32).min(img.width());
    let y1 = (hi.y.ceil().max(0.0) as u32).min(img.height());
    for y in y0..y1 {
        for x in x0..x1 {
            if inside(poly, DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5)) {
                img.put_pixel(x, y, colour);
            }
        }
    }
}

fn inside(poly: &[DVec2], p: DVec2) -> bool {
    let mut odd = false;
    for (i, a) in poly.iter().enumerate() {
        let b = poly[(i + 1) % poly.len()];
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                odd = !odd;
            }
        }
    }
    odd
}

/// A `length` x `width` rectangle centred on `c`, its length at `angle_deg` from image x
/// towards image y.
pub fn rect(c: DVec2, length: f64, width: f64, angle_deg: f64) -> Vec<DVec2> {
    let r = DVec2::from_angle(angle_deg.to_radians());
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|(x, y)| c + r.rotate(DVec2::new(x * length / 2.0, y * width / 2.0)))
        .collect()
}

pub fn moments(poly: &[DVec2]) -> Moments {
    Moments::of(poly).expect("a test polygon has area")
}
