//! The UGV's front detector: a whole brick of one colour, plate included.

use image::{GrayImage, RgbaImage};
use mason_planner::colour::Colour;

use super::blob::{Blob, Labelled};
use super::masks::{colour_mask, plate_mask, union};
use super::pick::{choose, image_centre};

/// Bricks smaller than this are noise or too far to drive to.
pub const FRONT_MIN_AREA_PX: u32 = 30;
/// Share of a blob that must be brick colour rather than plate. A brick seen straight from
/// above is at least half colour (red: 0.06 m^2 of top, 0.03 m^2 of it plate), so a quarter
/// keeps every brick and drops a lone plate that touches a few coloured pixels.
pub const MIN_BODY_SHARE: f64 = 0.25;

/// The brick of `colour` in the image, as a whole silhouette: the white plate on top notches or
/// splits the colour blob, so the segmentation is the union of the colour and plate masks, kept
/// only where a component is at least [`MIN_BODY_SHARE`] colour; of those blobs of at least
/// [`FRONT_MIN_AREA_PX`], the one [`right_candidate`](crate::perception::right_candidate) picks
/// about the image centre. A plate of another brick that touches this one is taken with it.
pub fn detect_front(img: &RgbaImage, colour: Colour) -> Option<Blob> {
    let bodies = bodies_with_plates(img, &colour_mask(img, colour), FRONT_MIN_AREA_PX);
    choose(bodies.blobs, image_centre(img))
}

/// The blobs of `body | plate` of at least `min_area_px` that are at least [`MIN_BODY_SHARE`]
/// `body`.
pub(crate) fn bodies_with_plates(img: &RgbaImage, body: &GrayImage, min_area_px: u32) -> Labelled {
    let all = Labelled::of(&union(body, &plate_mask(img)), min_area_px);
    let (labels, counted) = all.with_counts_in(body);
    let blobs = counted
        .into_iter()
        .filter(|(b, n)| f64::from(*n) >= MIN_BODY_SHARE * b.area_px)
        .map(|(b, _)| b)
        .collect();
    Labelled { labels, blobs }
}
