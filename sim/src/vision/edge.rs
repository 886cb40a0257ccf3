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
    /// When given, only the blob's pixels within this distance of the line through `near_px`
    /// along the run count: the run's own corridor in the image, so that a channel joined to
    /// the next one at a corner, or a blob cut by the image border, does not pull the edge
    /// off the run. The axis is then the corridor's own major axis when that is elongated and
    /// within [`MAX_AXIS_TURN_DEG`] of the run direction, else the run direction.
    pub band_px: Option<f64>,
}

/// How far a corridor's measured axis may turn from the run direction of the pose estimate.
pub const MAX_AXIS_TURN_DEG: f64 = 20.0;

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
    let sign = match target.end {
        EdgeEnd::End => 1.0,
        EdgeEnd::Start => -1.0,
    };
    let (axis, origin, pixels): (DVec2, DVec2, Vec<DVec2>) = match target.band_px {
        None => {
            let px = seg.pixels(blob).map(centre).collect();
            (run_axis(blob, target.run_dir_px), blob.centre_px, px)
        }
        Some(band) => {
            let hint = target.run_dir_px.try_normalize()?;
            let px: Vec<DVec2> = seg
                .pixels(blob)
                .map(centre)
                .filter(|p| (*p - target.near_px).perp_dot(hint).abs() <= band)
                .collect();
            (corridor_axis(&px, hint), target.near_px, px)
        }
    };
    let dir = axis * sign;
    let (along, across) = end_point(&pixels, origin, dir)?;
    Some(EdgeFound {
        point_px: origin + dir * along + dir.perp() * across,
        angle_deg: direction_deg(axis),
        blob: blob.clone(),
    })
}

fn centre((x, y): (u32, u32)) -> DVec2 {
    DVec2::new(f64::from(x), f64::from(y)) + 0.5
}

/// The major axis of a corridor's pixels, turned along `hint`, if it is elongated and near the
/// hint; else the hint.
fn corridor_axis(px: &[DVec2], hint: DVec2) -> DVec2 {
    if px.len() < 3 {
        return hint;
    }
    let n = px.len() as f64;
    let mean = px.iter().copied().sum::<DVec2>() / n;
    let (mut xx, mut yy, mut xy) = (0.0, 0.0, 0.0);
    for p in px {
        let d = *p - mean;
        xx += d.x * d.x;
        yy += d.y * d.y;
        xy += d.x * d.y;
    }
    let angle = 0.5 * (2.0 * xy).atan2(xx - yy);
    let major = DVec2::from_angle(angle);
    let (c, s) = (xx + yy, ((xx - yy).powi(2) + 4.0 * xy * xy).sqrt());
    let elongation = ((c + s) / (c - s).max(1e-9)).sqrt();
    let major = if major.dot(hint) < 0.0 { -major } else { major };
    if elongation >= MIN_ELONGATION && major.dot(hint) >= MAX_AXIS_TURN_DEG.to_radians().cos() {
        major
    } else {
        hint
    }
}

/// The boundary's coordinate along `dir` from `origin` (the mean of the pixels within
/// [`END_BAND_PX`] of the extreme, moved out by [`END_OUTSET_PX`]) and the coordinate across it
/// (along `dir.perp()`) midway between those pixels' outermost two.
fn end_point(px: &[DVec2], origin: DVec2, dir: DVec2) -> Option<(f64, f64)> {
    let far = px
        .iter()
        .map(|p| (*p - origin).dot(dir))
        .fold(f64::NEG_INFINITY, f64::max);
    let band: Vec<&DVec2> = px
        .iter()
        .filter(|p| (**p - origin).dot(dir) >= far - END_BAND_PX)
        .collect();
    if band.is_empty() {
        return None;
    }
    let n = band.len() as f64;
    let along = band.iter().map(|p| (**p - origin).dot(dir)).sum::<f64>() / n + END_OUTSET_PX;
    // Across: midway between the band's outermost pixels. A run seen from one side shows one
    // inner face more than the other; its outer edges stay symmetric about the centreline.
    let (lo, hi) = band
        .iter()
        .map(|p| (**p - origin).dot(dir.perp()))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
            (lo.min(t), hi.max(t))
        });
    Some((along, (lo + hi) / 2.0))
}

/// The run's centreline where its end cannot be seen (a channel joined to the next one at a
/// zig-zag corner): the point of the centreline across from `near_px`, and its direction.
/// Only the corridor of `band_px` (required) counts, from `from_px` to `to_px` along the run
/// from `near_px`; in each one-pixel slice along the run the centre is midway between the
/// outermost pixels, and a straight line fitted through those centres gives the point (at
/// `near_px`'s along coordinate) and the angle.
pub fn detect_line(img: &RgbaImage, target: EdgeTarget, from_px: f64, to_px: f64) -> Option<EdgeFound> {
    let band = target.band_px?;
    let hint = target.run_dir_px.try_normalize()?;
    let seg = segment(img, target.class);
    let i = nearest(&seg, target.near_px + hint * (from_px + to_px) / 2.0)?;
    let blob = &seg.blobs[i];
    let mut slices: std::collections::BTreeMap<i64, (f64, f64)> = std::collections::BTreeMap::new();
    for p in seg.pixels(blob).map(centre) {
        let d = p - target.near_px;
        let (along, across) = (d.dot(hint), d.perp_dot(hint));
        if across.abs() > band || along < from_px || along > to_px {
            continue;
        }
        let e = slices
            .entry(along.floor() as i64)
            .or_insert((f64::INFINITY, f64::NEG_INFINITY));
        // perp_dot(hint) is minus the coordinate along hint.perp().
        *e = (e.0.min(-across), e.1.max(-across));
    }
    if slices.len() < 5 {
        return None;
    }
    // Least squares: across = a + b along.
    let pts: Vec<(f64, f64)> = slices
        .iter()
        .map(|(k, (lo, hi))| (*k as f64 + 0.5, (lo + hi) / 2.0))
        .collect();
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(x, y), p| (x + p.0, y + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (sxx, sxy) = pts.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mx).powi(2), b + (p.0 - mx) * (p.1 - my))
    });
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let intercept = my - slope * mx;
    let axis = (hint + hint.perp() * slope).normalize();
    Some(EdgeFound {
        point_px: target.near_px + hint.perp() * intercept,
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
