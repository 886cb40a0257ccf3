//! Per-pixel classes in HSV, and binary masks of them (255 = in the class, 0 = not).
//!
//! The renderer scales an albedo by a shading factor in [`AMBIENT`](crate::palette::AMBIENT)
//! ..= 1.0, which keeps hue and saturation and scales value, so each class is a hue window and a
//! saturation range with a loose value floor, never an exact colour.

use image::{GrayImage, Luma, RgbaImage};
use mason_planner::colour::Colour;

/// A plate pixel has at most this saturation...
pub const PLATE_MAX_SATURATION: f32 = 0.18;
/// ...and at least this value: the plate shaded by 0.7 (0.66) passes, the brightest other
/// albedo lit head-on (0.55, the arm) does not.
pub const PLATE_MIN_VALUE: f32 = 0.62;

/// A brick pixel has at least this saturation (bricks 0.75-0.92, everything else under 0.3).
pub const BRICK_MIN_SATURATION: f32 = 0.45;
/// ...and at least this value (the darkest brick in shade, green at 0.35, is 0.22).
pub const BRICK_MIN_VALUE: f32 = 0.2;

/// Steel's hue window in degrees (the albedo's hue is 222).
pub const STEEL_HUE_DEG: (f32, f32) = (200.0, 245.0);
/// Steel's saturation range: its albedo has 0.30; the arm's bluish grey (0.21) stays below, the
/// blue brick (0.8) above.
pub const STEEL_SATURATION: (f32, f32) = (0.24, 0.45);
/// Steel's value range: the albedo lit head-on is 0.31, in shade 0.11.
pub const STEEL_VALUE: (f32, f32) = (0.06, 0.4);

/// Hue window `[lo, hi)` in degrees of a brick colour; red's wraps around 0. The windows are
/// disjoint: red 345-15, orange 18-50, green 90-170, blue 195-255 (albedos 0, 33, 130, 225).
pub const fn hue_window_deg(colour: Colour) -> (f32, f32) {
    match colour {
        Colour::Red => (345.0, 15.0),
        Colour::Orange => (18.0, 50.0),
        Colour::Green => (90.0, 170.0),
        Colour::Blue => (195.0, 255.0),
    }
}

fn in_window(h: f32, (lo, hi): (f32, f32)) -> bool {
    if lo <= hi {
        (lo..hi).contains(&h)
    } else {
        h >= lo || h < hi
    }
}

/// Whether a pixel is the white plate: bright and unsaturated.
pub fn is_plate(rgb: [u8; 3]) -> bool {
    let (s, v) = saturation_value(rgb);
    s <= PLATE_MAX_SATURATION && v >= PLATE_MIN_VALUE
}

/// The brick colour a pixel shows, if any: saturated, not too dark, in one hue window.
pub fn brick_colour_of(rgb: [u8; 3]) -> Option<Colour> {
    let (s, v) = saturation_value(rgb);
    if s < BRICK_MIN_SATURATION || v < BRICK_MIN_VALUE {
        return None;
    }
    let h = hue_deg(rgb);
    BRICK_WINDOWS
        .iter()
        .find(|(_, w)| in_window(h, *w))
        .map(|(c, _)| *c)
}

const BRICK_WINDOWS: [(Colour, (f32, f32)); 4] = [
    (Colour::Red, hue_window_deg(Colour::Red)),
    (Colour::Orange, hue_window_deg(Colour::Orange)),
    (Colour::Green, hue_window_deg(Colour::Green)),
    (Colour::Blue, hue_window_deg(Colour::Blue)),
];

/// Whether a pixel shows brick colour `colour` (as [`brick_colour_of`], without comparing
/// colours per pixel).
pub fn is_brick_colour(rgb: [u8; 3], colour: Colour) -> bool {
    is_brick_in(rgb, hue_window_deg(colour))
}

fn is_brick_in(rgb: [u8; 3], window: (f32, f32)) -> bool {
    let (s, v) = saturation_value(rgb);
    s >= BRICK_MIN_SATURATION && v >= BRICK_MIN_VALUE && in_window(hue_deg(rgb), window)
}

/// Hue as [`hsv`](crate::palette::hsv) has it (to float rounding), without its floating-point
/// remainder, which costs more than the rest of a pixel's classification.
fn hue_deg(rgb: [u8; 3]) -> f32 {
    let [r, g, b] = rgb.map(|c| f32::from(c) / 255.0);
    let max = r.max(g).max(b);
    let d = max - r.min(g).min(b);
    let sector = if d <= 0.0 {
        0.0
    } else if max == r {
        (g - b) / d
    } else if max == g {
        (b - r) / d + 2.0
    } else {
        (r - g) / d + 4.0
    };
    let h = 60.0 * sector;
    if h < 0.0 { h + 360.0 } else { h }
}

/// Saturation and value as [`hsv`](crate::palette::hsv) has them: most pixels of a frame fail
/// on these, before any hue is needed.
fn saturation_value(rgb: [u8; 3]) -> (f32, f32) {
    let [r, g, b] = rgb.map(|c| f32::from(c) / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    (if max > 0.0 { (max - min) / max } else { 0.0 }, max)
}

/// Whether a pixel is the wall's steel channel: a dull, dark blue-grey.
pub fn is_steel(rgb: [u8; 3]) -> bool {
    let (s, v) = saturation_value(rgb);
    (STEEL_SATURATION.0..STEEL_SATURATION.1).contains(&s)
        && (STEEL_VALUE.0..=STEEL_VALUE.1).contains(&v)
        && in_window(hue_deg(rgb), STEEL_HUE_DEG)
}

/// The mask of the pixels `class` accepts (alpha is ignored).
pub fn mask_where(img: &RgbaImage, class: impl Fn([u8; 3]) -> bool) -> GrayImage {
    let mut out = GrayImage::new(img.width(), img.height());
    for (o, p) in out.pixels_mut().zip(img.pixels()) {
        let [r, g, b, _] = p.0;
        *o = Luma([if class([r, g, b]) { 255 } else { 0 }]);
    }
    out
}

/// The white plates.
pub fn plate_mask(img: &RgbaImage) -> GrayImage {
    mask_where(img, is_plate)
}

/// The bodies of bricks of `colour`.
pub fn colour_mask(img: &RgbaImage, colour: Colour) -> GrayImage {
    let window = hue_window_deg(colour);
    mask_where(img, |rgb| is_brick_in(rgb, window))
}

/// The bodies of bricks of any colour.
pub fn any_brick_mask(img: &RgbaImage) -> GrayImage {
    mask_where(img, |rgb| brick_colour_of(rgb).is_some())
}

/// The steel channels.
pub fn steel_mask(img: &RgbaImage) -> GrayImage {
    mask_where(img, is_steel)
}

/// The union of two masks of the same size.
pub fn union(a: &GrayImage, b: &GrayImage) -> GrayImage {
    let mut out = a.clone();
    for (o, p) in out.pixels_mut().zip(b.pixels()) {
        o.0[0] = o.0[0].max(p.0[0]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::palette::{self, AMBIENT, hsv};

    fn shade(rgb: [u8; 3], f: f32) -> [u8; 3] {
        rgb.map(|c| (f32::from(c) * f).round() as u8)
    }

    fn shades(lo: f32) -> impl Iterator<Item = f32> {
        (0..=40).map(move |k| lo + (1.0 - lo) * k as f32 / 40.0)
    }

    const OTHERS: [[u8; 3]; 13] = [
        palette::GROUND,
        palette::GROUND_GRID,
        palette::NET,
        palette::PILE_CHANNEL,
        palette::FACADE,
        palette::CHANNEL_STEEL,
        palette::UGV_BASE,
        palette::UAV_BODY,
        palette::UAV_ROTOR,
        palette::GRIPPER,
        palette::HUSKY_BODY,
        palette::HUSKY_WHEEL,
        palette::ARM_LINK,
    ];

    #[test]
    fn a_shaded_plate_is_plate_and_nothing_else() {
        for f in shades(0.7) {
            let p = shade(palette::PLATE, f);
            assert!(is_plate(p), "{f}");
            assert!(brick_colour_of(p).is_none() && !is_steel(p), "{f}");
        }
    }

    #[test]
    fn no_other_albedo_is_a_plate_or_a_brick_at_any_shade() {
        for o in OTHERS {
            for f in shades(AMBIENT) {
                let p = shade(o, f);
                assert!(!is_plate(p), "{o:?} at {f} reads as a plate");
                assert_eq!(brick_colour_of(p), None, "{o:?} at {f} reads as a brick");
            }
        }
    }

    #[test]
    fn each_brick_colour_is_itself_only_at_any_shade() {
        for c in Colour::ALL {
            for f in shades(AMBIENT) {
                let p = shade(palette::brick(c), f);
                assert_eq!(brick_colour_of(p), Some(c), "{c:?} at {f}");
                for other in Colour::ALL {
                    assert_eq!(is_brick_colour(p, other), other == c, "{c:?} at {f}");
                }
                assert!(!is_plate(p) && !is_steel(p), "{c:?} at {f}");
            }
        }
    }

    #[test]
    fn steel_is_steel_and_no_other_albedo_is() {
        for f in shades(AMBIENT) {
            assert!(is_steel(shade(palette::CHANNEL_STEEL, f)), "{f}");
            for o in OTHERS.iter().filter(|o| **o != palette::CHANNEL_STEEL) {
                assert!(!is_steel(shade(*o, f)), "{o:?} at {f} reads as steel");
            }
        }
    }

    #[test]
    fn saturation_and_value_are_those_of_hsv() {
        for rgb in [
            [0, 0, 0],
            [255, 255, 255],
            [200, 40, 40],
            [55, 62, 78],
            [3, 250, 17],
        ] {
            let (_, s, v) = hsv(rgb);
            assert_eq!(saturation_value(rgb), (s, v), "{rgb:?}");
        }
    }

    #[test]
    fn hue_windows_do_not_overlap() {
        for h in 0..3600 {
            let h = h as f32 / 10.0;
            let n = Colour::ALL
                .into_iter()
                .filter(|c| in_window(h, hue_window_deg(*c)))
                .count();
            assert!(n <= 1, "{h}");
        }
    }

    #[test]
    fn masks_follow_the_classes() {
        let mut img = RgbaImage::new(3, 1);
        let [r, g, b] = palette::PLATE;
        img.put_pixel(0, 0, image::Rgba([r, g, b, 255]));
        let [r, g, b] = palette::brick(Colour::Blue);
        img.put_pixel(1, 0, image::Rgba([r, g, b, 255]));
        let [r, g, b] = palette::CHANNEL_STEEL;
        img.put_pixel(2, 0, image::Rgba([r, g, b, 255]));
        assert_eq!(plate_mask(&img).into_raw(), vec![255, 0, 0]);
        assert_eq!(colour_mask(&img, Colour::Blue).into_raw(), vec![0, 255, 0]);
        assert_eq!(colour_mask(&img, Colour::Red).into_raw(), vec![0, 0, 0]);
        assert_eq!(any_brick_mask(&img).into_raw(), vec![0, 255, 0]);
        assert_eq!(steel_mask(&img).into_raw(), vec![0, 0, 255]);
        assert_eq!(
            union(&plate_mask(&img), &steel_mask(&img)).into_raw(),
            vec![255, 0, 255]
        );
    }
}
