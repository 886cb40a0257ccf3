//! The place detector: where a run of bricks (or an empty channel) ends, along the run.

use glam::DVec2;
use image::RgbaImage;
use mason_planner::colour::Colour;

use super::blob::{Blob, Labelled};
use super::front::bodies_with_plates;
use super::masks::{any_brick_mask, colour_mask, steel_mask};

/// Edge blobs smaller than this are noise.
pub const EDGE_MIN_AREA_PX: u32 = 30;
/// A blob whose major axis is less than this times its minor one has no axis to trust; the run
/// direction from the pose estimate is used instead.
pub const MIN_ELONGATION: f64 = 1.5;
/// Depth of the band of pixels at the blob's extreme whose mean gives the edge.
pub const END_BAND_PX: f64 = 1.5;
/// How far beyond the band's mean the edge lies: half the band. The centres of an end tilted
/// to the pixel grid reach its boundary, so that is unbiased there; an end along the grid
/// reads up to 0.75 px short.
pub const END_OUTSET_PX: f64 = END_BAND_PX / 2.0;
/// Blobs whose nearest pixel is within this of the nearest blob's count as equally near.
pub const NEAR_TIE_PX: f64 = 1.0;

/// What to find the edge of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeClass {
    /// Bricks of one colour (their plates included).
    Brick(Colour),
    /// Bricks of any colour (their plates included): a run of laid bricks of mixed colours.
    AnyBrick,
    /// The steel channel.
    Steel,
}

/// Which end of the blob along the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeEnd {
    /// The blob's extreme against the run direction.
    Start,
    /// The blob's extreme along the run direction.
    End,
}

/// What the plan expects to see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeTarget {
    pub class: EdgeClass,
    pub end: EdgeEnd,
    /// Approximate unit direction of the run in the image, from the vehicle's pose estimate.
    pub run_dir_px: DVec2,
    /// Where the plan expects the edge.
    pub near_px: DVec2,
}

/// An edge found.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeFound {
    /// The edge's midpoint: on the blob's axis, at its end.
    pub point_px: DVec2,
    /// Direction of the run in the image, degrees from image x towards image y, atan2(dy, dx).
    pub angle_deg: f64,
    pub blob: Blob,
}

/// The edge of `target`: of the blobs of its class (of at least [`EDGE_MIN_AREA_PX`]), the one
/// with a pixel nearest `near_px` (the larger of two within [`NEAR_TIE_PX`] of each other). Its
/// axis is the major axis turned to point along `run_dir_px`, or `run_dir_px` itself if the blob
/// is elongated less than [`MIN_ELONGATION`]. The edge point's axis coordinate is the mean of
/// the pixels within [`END_BAND_PX`] of the blob's extreme along the axis (max for
/// [`EdgeEnd::End`], min for [`EdgeEnd::Start`]), moved [`END_OUTSET_PX`] outwards to the
/// boundary; its other coordinate is the centroid's, so the point lies on the axis line.
pub fn detect_edge(img: &RgbaImage, target: EdgeTarget) -> Option<EdgeFound> {
    let seg = segment(img, target.class);
    let i = nearest(&seg, target.near_px)?;
    let blob = &seg.blobs[i];
    let axis = run_axis(blob, target.run_dir_px);
    let sign = match target.end {
        EdgeEnd::End => 1.0,
        EdgeEnd::Start => -1.0,
    };
    let along = end_coordinate(&seg, blob, axis * sign)? * sign;
    Some(EdgeFound {
        point_px: blob.centre_px + axis * along,
        angle_deg: direction_deg(axis),
        blob: blob.clone(),
    })
}

/// The direction of `v` in (-180, 180] degrees from image x towards image y.
fn direction_deg(v: DVec2) -> f64 {
    let a = v.y.atan2(v.x).to_degrees();
    if a <= -180.0 { a + 360.0 } else { a }
}

fn segment(img: &RgbaImage, class: EdgeClass) -> Labelled {
    match class {
        EdgeClass::Brick(c) => bodies_with_plates(img, &colour_mask(img, c), EDGE_MIN_AREA_PX),
        EdgeClass::AnyBrick => bodies_with_plates(img, &any_brick_mask(img), EDGE_MIN_AREA_PX),
        EdgeClass::Steel => Labelled::of(&steel_mask(img), EDGE_MIN_AREA_PX),
    }
}

/// The index of the blob with a pixel nearest `p` (distance to the pixel's square, so 0 inside
/// it); of those within [`NEAR_TIE_PX`] of the nearest, the largest.
fn nearest(seg: &Labelled, p: DVec2) -> Option<usize> {
    let mut by_label = vec![f64::INFINITY; seg.blobs.iter().map(|b| b.label as usize + 1).max()?];
    for (x, y, l) in seg.labels.enumerate_pixels() {
        if l.0[0] == 0 {
            continue;
        }
        if let Some(d) = by_label.get_mut(l.0[0] as usize) {
            let (x, y) = (f64::from(x), f64::from(y));
            let off = DVec2::new((x - p.x).max(p.x - x - 1.0), (y - p.y).max(p.y - y - 1.0)).max(DVec2::ZERO);
            *d = d.min(off.length());
        }
    }
    let dist = |b: &Blob| by_label.get(b.label as usize).copied().unwrap_or(f64::INFINITY);
    let best = seg.blobs.iter().map(dist).fold(f64::INFINITY, f64::min);
    // Blobs are largest first, so the first within the tie is the largest.
    seg.blobs.iter().position(|b| dist(b) <= best + NEAR_TIE_PX)
}

/// The unit axis of the run through `blob`.
fn run_axis(blob: &Blob, run_dir_px: DVec2) -> DVec2 {
    let run = run_dir_px.try_normalize();
    let major = blob.major_axis();
    match run {
        Some(run) if blob.elongation() < MIN_ELONGATION => run,
        Some(run) if major.dot(run) < 0.0 => -major,
        _ => major,
    }
}

/// The coordinate along `dir` (from the centroid) of the blob's boundary in that direction.
fn end_coordinate(seg: &Labelled, blob: &Blob, dir: DVec2) -> Option<f64> {
    let coord = |(x, y): (u32, u32)| (DVec2::new(f64::from(x), f64::from(y)) + 0.5 - blob.centre_px).dot(dir);
    let far = seg.pixels(blob).map(coord).fold(f64::NEG_INFINITY, f64::max);
    let (n, sum) = seg
        .pixels(blob)
        .map(coord)
        .filter(|t| *t >= far - END_BAND_PX)
        .fold((0u32, 0.0), |(n, s), t| (n + 1, s + t));
    (n > 0).then(|| sum / f64::from(n) + END_OUTSET_PX)
}
