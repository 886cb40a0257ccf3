//! Blobs of a binary mask: 8-connected components with their moments, box and outline.

use glam::DVec2;
use image::GrayImage;

use super::contour::trace_outer;
use super::label::{Labels, Sums, label};
use crate::perception::BlobDetection;
use crate::perception::polygon::normalise_axis_deg;

/// A pixel rectangle, `min` inclusive, `max` exclusive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelBox {
    pub min: [u32; 2],
    pub max: [u32; 2],
}

impl PixelBox {
    pub fn width(&self) -> u32 {
        self.max[0] - self.min[0]
    }

    pub fn height(&self) -> u32 {
        self.max[1] - self.min[1]
    }

    /// This box grown by `by` pixels on every side, clipped to a `w` x `h` image.
    pub fn grown(&self, by: u32, w: u32, h: u32) -> PixelBox {
        PixelBox {
            min: [self.min[0].saturating_sub(by), self.min[1].saturating_sub(by)],
            max: [(self.max[0] + by).min(w), (self.max[1] + by).min(h)],
        }
    }
}

/// One connected blob, in the conventions of `docs/reference/vehicles.md`: image x right, y down,
/// pixel (i, j)
/// centred at (i + 0.5, j + 0.5).
#[derive(Debug, Clone, PartialEq)]
pub struct Blob {
    /// Pixel count.
    pub area_px: f64,
    /// Mean of the pixel centres (first moments).
    pub centre_px: DVec2,
    /// Major axis, 0.5 atan2(2 mu11, mu20 - mu02), in (-90, 90] degrees.
    pub yaw_deg: f64,
    /// Central second moments per pixel (variances and covariance of the pixel centres), px^2,
    /// as [`Moments`](crate::perception::polygon::Moments) has them.
    pub mu20: f64,
    pub mu02: f64,
    pub mu11: f64,
    pub bbox: PixelBox,
    /// The outer border: the blob's own boundary pixels (integer pixel indices, so a pixel's
    /// centre is half a pixel further), clockwise on screen from its first pixel in raster order.
    pub contour: Vec<[i32; 2]>,
    /// Its label in the labelling it came from.
    pub(crate) label: u32,
}

impl Blob {
    fn of(s: &Sums, label: u32, labels: &Labels) -> Blob {
        let n = s.n as f64;
        let (mx, my) = (s.sx as f64 / n, s.sy as f64 / n);
        // Central moments do not change with the half-pixel shift to pixel centres.
        let mu20 = s.sxx as f64 / n - mx * mx;
        let mu02 = s.syy as f64 / n - my * my;
        let mu11 = s.sxy as f64 / n - mx * my;
        Blob {
            area_px: n,
            centre_px: DVec2::new(mx + 0.5, my + 0.5),
            yaw_deg: normalise_axis_deg((0.5 * (2.0 * mu11).atan2(mu20 - mu02)).to_degrees()),
            mu20,
            mu02,
            mu11,
            bbox: PixelBox {
                min: s.min,
                max: s.max,
            },
            contour: trace_outer(labels, label, s.first),
            label,
        }
    }

    /// Standard deviations along the major and minor axes, px.
    pub fn axes_px(&self) -> (f64, f64) {
        let mean = (self.mu20 + self.mu02) / 2.0;
        let r = (((self.mu20 - self.mu02) / 2.0).powi(2) + self.mu11 * self.mu11).sqrt();
        ((mean + r).max(0.0).sqrt(), (mean - r).max(0.0).sqrt())
    }

    /// Major over minor axis (infinite for a one-pixel-wide line).
    pub fn elongation(&self) -> f64 {
        let (major, minor) = self.axes_px();
        if minor > 0.0 { major / minor } else { f64::INFINITY }
    }

    /// Unit vector along the major axis, at `yaw_deg`.
    pub fn major_axis(&self) -> DVec2 {
        DVec2::from_angle(self.yaw_deg.to_radians())
    }

    pub fn detection(&self) -> BlobDetection {
        BlobDetection {
            centre_px: self.centre_px,
            yaw_deg: self.yaw_deg,
            area_px: self.area_px,
        }
    }
}

impl From<&Blob> for BlobDetection {
    fn from(b: &Blob) -> Self {
        b.detection()
    }
}

/// The blobs of `mask` (non-zero pixels) of at least `min_area_px` pixels, largest first (equal
/// areas in raster order of their first pixel).
pub fn blobs(mask: &GrayImage, min_area_px: u32) -> Vec<Blob> {
    Labelled::of(mask, min_area_px).blobs
}

/// A mask's labels (0 background, components 1..) and the blobs kept from them.
#[derive(Debug)]
pub(crate) struct Labelled {
    pub labels: Labels,
    pub blobs: Vec<Blob>,
}

impl Labelled {
    pub fn of(mask: &GrayImage, min_area_px: u32) -> Labelled {
        let (labels, sums) = label(mask);
        let mut blobs: Vec<Blob> = sums
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, s)| s.n >= u64::from(min_area_px.max(1)))
            .map(|(l, s)| Blob::of(s, l as u32, &labels))
            .collect();
        blobs.sort_by(|a, b| b.area_px.total_cmp(&a.area_px));
        Labelled { labels, blobs }
    }

    /// The pixels of `blob`, as (x, y) indices.
    pub fn pixels<'a>(&'a self, blob: &'a Blob) -> impl Iterator<Item = (u32, u32)> + 'a {
        let b = blob.bbox;
        (b.min[1]..b.max[1])
            .flat_map(move |y| (b.min[0]..b.max[0]).map(move |x| (x, y)))
            .filter(move |&(x, y)| self.labels.get_pixel(x, y).0[0] == blob.label)
    }

    /// The blobs, with how many of each one's pixels `mask` also holds.
    pub fn with_counts_in(self, mask: &GrayImage) -> (Labels, Vec<(Blob, u32)>) {
        let mut counts = vec![0u32; self.blobs.iter().map(|b| b.label as usize + 1).max().unwrap_or(0)];
        for (l, m) in self.labels.pixels().zip(mask.pixels()) {
            if let Some(c) = counts.get_mut(l.0[0] as usize)
                && m.0[0] != 0
            {
                *c += 1;
            }
        }
        let blobs = self
            .blobs
            .into_iter()
            .map(|b| {
                let n = counts.get(b.label as usize).copied().unwrap_or(0);
                (b, n)
            })
            .collect();
        (self.labels, blobs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    fn mask(w: u32, h: u32, on: impl Fn(u32, u32) -> bool) -> GrayImage {
        GrayImage::from_fn(w, h, |x, y| Luma([if on(x, y) { 255 } else { 0 }]))
    }

    #[test]
    fn moments_of_a_square_follow_the_pixel_centre_convention() {
        let m = mask(10, 10, |x, y| (2..5).contains(&x) && (3..7).contains(&y));
        let b = &blobs(&m, 1)[0];
        assert_eq!(b.area_px, 12.0);
        assert_eq!(b.centre_px, DVec2::new(3.5, 5.0));
        assert_eq!(
            b.bbox,
            PixelBox {
                min: [2, 3],
                max: [5, 7]
            }
        );
        // Discrete variances: (n^2 - 1) / 12.
        assert!((b.mu20 - 8.0 / 12.0).abs() < 1e-12 && (b.mu02 - 15.0 / 12.0).abs() < 1e-12);
        assert_eq!(b.yaw_deg, 90.0);
        assert_eq!(b.contour.len(), 10);
        assert!(b.contour.contains(&[2, 3]) && b.contour.contains(&[4, 6]));
    }

    #[test]
    fn a_horizontal_bar_has_yaw_zero_and_a_vertical_one_ninety() {
        let h = mask(20, 20, |x, y| (2..18).contains(&x) && (8..12).contains(&y));
        assert_eq!(blobs(&h, 1)[0].yaw_deg, 0.0);
        let v = mask(20, 20, |x, y| (8..12).contains(&x) && (2..18).contains(&y));
        assert_eq!(blobs(&v, 1)[0].yaw_deg, 90.0);
        assert!((blobs(&v, 1)[0].elongation() - (255.0f64 / 15.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn diagonal_neighbours_join_and_small_blobs_drop_largest_first() {
        let m = mask(10, 10, |x, y| (x == y && x < 4) || (x >= 7 && y <= 1));
        let all = blobs(&m, 1);
        assert_eq!(all.iter().map(|b| b.area_px).collect::<Vec<_>>(), vec![6.0, 4.0]);
        assert_eq!(all[1].yaw_deg, 45.0);
        assert!(all[1].elongation().is_infinite());
        assert_eq!(blobs(&m, 5).len(), 1);
    }

    #[test]
    fn non_binary_masks_and_degenerate_images() {
        let m = GrayImage::from_fn(4, 1, |x, _| Luma([[0, 1, 200, 0][x as usize]]));
        assert_eq!(blobs(&m, 1).len(), 1);
        assert!(blobs(&GrayImage::new(0, 0), 0).is_empty());
        assert!(blobs(&GrayImage::new(1, 1), 0).is_empty());
        let one = &blobs(&mask(1, 1, |_, _| true), 0)[0];
        assert_eq!(
            (one.area_px, one.centre_px, one.contour.clone()),
            (1.0, DVec2::splat(0.5), vec![[0, 0]])
        );
    }

    #[test]
    fn counts_in_another_mask() {
        let m = mask(6, 1, |x, _| x != 3);
        let other = mask(6, 1, |x, _| x == 0 || x == 5);
        let (_, with) = Labelled::of(&m, 1).with_counts_in(&other);
        assert_eq!(
            with.iter().map(|(b, n)| (b.area_px, *n)).collect::<Vec<_>>(),
            vec![(3.0, 1), (2.0, 1)]
        );
    }
}
