//! The colours things are drawn in, shared by the renderer (which shades them) and the vision
//! detectors (which segment them). Albedos are 8-bit display values; the renderer writes them
//! to an `Rgba8Unorm` target scaled by its shading, with no sRGB conversion, so a face lit
//! head-on shows its albedo times [`LIT_MAX`] and a face in shade down to [`AMBIENT`].
//!
//! The choices keep the detectors' classes apart: the plate is the only bright, unsaturated
//! surface; the four brick colours are saturated with distinct hues; everything else (ground,
//! steel, vehicles, arm) is darker or duller than either.

use mason_planner::colour::Colour;

/// An albedo, 8-bit per channel.
pub type Rgb8 = [u8; 3];

/// Light that reaches every face.
pub const AMBIENT: f32 = 0.35;
/// Ambient plus the directional light on a face turned straight at it.
pub const LIT_MAX: f32 = 1.0;
/// Direction towards the sun in the world (z up), not normalised: high, from the south-east.
pub const SUN_DIR: [f32; 3] = [0.35, -0.25, 0.9];

/// The magnetic plate on a brick's top.
pub const PLATE: Rgb8 = [240, 240, 236];
pub const GROUND: Rgb8 = [96, 104, 88];
pub const GROUND_GRID: Rgb8 = [72, 78, 66];
pub const NET: Rgb8 = [45, 45, 48];
/// The U-channels the UAV bricks rest in at their pile.
pub const PILE_CHANNEL: Rgb8 = [85, 85, 95];
pub const FACADE: Rgb8 = [118, 108, 96];
/// The UAV wall's steel channels (floors and sides).
pub const CHANNEL_STEEL: Rgb8 = [55, 62, 78];
pub const UGV_BASE: Rgb8 = [104, 100, 108];
pub const UAV_BODY: Rgb8 = [40, 40, 44];
pub const UAV_ROTOR: Rgb8 = [20, 20, 20];
pub const GRIPPER: Rgb8 = [70, 70, 76];
pub const HUSKY_BODY: Rgb8 = [66, 66, 60];
pub const HUSKY_WHEEL: Rgb8 = [25, 25, 25];
pub const ARM_LINK: Rgb8 = [110, 120, 140];

/// A brick's body colour.
pub fn brick(c: Colour) -> Rgb8 {
    match c {
        Colour::Red => [200, 40, 40],
        Colour::Green => [40, 160, 60],
        Colour::Blue => [40, 80, 200],
        Colour::Orange => [240, 140, 20],
    }
}

/// Hue of an 8-bit colour in degrees [0, 360), saturation and value in [0, 1] (HSV).
pub fn hsv(rgb: [u8; 3]) -> (f32, f32, f32) {
    let [r, g, b] = rgb.map(|c| f32::from(c) / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let s = if max > 0.0 { d / max } else { 0.0 };
    let h = if d <= 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    (h, s, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hsv_of_primaries_and_grey() {
        assert_eq!(hsv([255, 0, 0]), (0.0, 1.0, 1.0));
        let (h, s, v) = hsv([0, 255, 0]);
        assert!((h - 120.0).abs() < 1e-4 && s == 1.0 && v == 1.0);
        let (h, _, _) = hsv([0, 0, 255]);
        assert!((h - 240.0).abs() < 1e-4);
        let (_, s, v) = hsv([128, 128, 128]);
        assert!(s == 0.0 && (v - 128.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn the_plate_is_the_only_bright_unsaturated_albedo() {
        let (_, s, v) = hsv(PLATE);
        assert!(s < 0.05 && v > 0.9);
        let others = [
            GROUND,
            GROUND_GRID,
            NET,
            PILE_CHANNEL,
            FACADE,
            CHANNEL_STEEL,
            UGV_BASE,
            UAV_BODY,
            UAV_ROTOR,
            GRIPPER,
            HUSKY_BODY,
            HUSKY_WHEEL,
            ARM_LINK,
        ];
        for o in others {
            let (_, _, v) = hsv(o);
            assert!(v < 0.6, "{o:?} is too bright: a plate detector would take it");
        }
    }
}
