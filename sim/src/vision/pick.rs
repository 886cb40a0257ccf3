//! The pick detector: a brick's white plate seen from above.

use glam::DVec2;
use image::{GrayImage, Luma, RgbaImage};
use imageproc::distance_transform::Norm;
use imageproc::morphology::dilate;
use mason_planner::colour::Colour;

use super::blob::{Blob, Labelled};
use super::label::Labels;
use super::masks::{is_brick_colour, plate_mask};
use crate::perception::right_candidate;

/// Plates smaller than this are noise or too far to aim at.
pub const PICK_MIN_AREA_PX: u32 = 30;
/// Width of the ring around a plate whose colour says which brick it is on. A plate leaves
/// 2.5 cm of brick on either side of its width, which is 3 px or more below about 6 m for the
/// seed's cameras.
pub const RING_PX: u8 = 3;
/// Share of the ring's pixels that must be the asked-for colour.
pub const RING_MIN_SHARE: f64 = 0.5;

/// The plate to pick: the plate blobs of at least [`PICK_MIN_AREA_PX`]; if `colour` is given,
/// only those whose ring (the pixels within [`RING_PX`] of the blob, L-infinity, that are not
/// plate) is at least [`RING_MIN_SHARE`] of that brick colour; then the one
/// [`right_candidate`] picks about the image centre.
pub fn detect_pick(img: &RgbaImage, colour: Option<Colour>) -> Option<Blob> {
    let Labelled { labels, mut blobs } = Labelled::of(&plate_mask(img), PICK_MIN_AREA_PX);
    if let Some(c) = colour {
        blobs.retain(|b| ring_share(img, &labels, b, c) >= RING_MIN_SHARE);
    }
    choose(blobs, image_centre(img))
}

/// The centre of an image in pixel coordinates (pixel (i, j) centred at (i + 0.5, j + 0.5)).
pub fn image_centre(img: &RgbaImage) -> DVec2 {
    DVec2::new(f64::from(img.width()), f64::from(img.height())) / 2.0
}

/// The blob [`right_candidate`] picks among `blobs`.
pub(crate) fn choose(mut blobs: Vec<Blob>, centre: DVec2) -> Option<Blob> {
    let detections: Vec<_> = blobs.iter().map(Blob::detection).collect();
    let picked = right_candidate(detections.clone(), centre)?;
    let i = detections.iter().position(|d| *d == picked)?;
    Some(blobs.swap_remove(i))
}

/// The share of the ring around `plate` that shows brick colour `colour`.
fn ring_share(img: &RgbaImage, plates: &Labels, plate: &Blob, colour: Colour) -> f64 {
    let region = plate.bbox.grown(u32::from(RING_PX), img.width(), img.height());
    let own = GrayImage::from_fn(region.width(), region.height(), |x, y| {
        let l = plates.get_pixel(region.min[0] + x, region.min[1] + y).0[0];
        Luma([if l == plate.label { 255 } else { 0 }])
    });
    let near = dilate(&own, Norm::LInf, RING_PX);
    let (mut ring, mut coloured) = (0u32, 0u32);
    for (x, y, p) in near.enumerate_pixels() {
        let (gx, gy) = (region.min[0] + x, region.min[1] + y);
        if p.0[0] == 0 || plates.get_pixel(gx, gy).0[0] != 0 {
            continue;
        }
        ring += 1;
        let [r, g, b, _] = img.get_pixel(gx, gy).0;
        coloured += u32::from(is_brick_colour([r, g, b], colour));
    }
    if ring == 0 {
        0.0
    } else {
        f64::from(coloured) / f64::from(ring)
    }
}
