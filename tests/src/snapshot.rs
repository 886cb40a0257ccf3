//! Image regression: compares a rendered image with its golden PNG in `assets/golden/`.
//!
//! Two images match when at most `max_differing_px` pixels differ by more than
//! `channel_tolerance` (out of 255) in any of R, G, B. On a mismatch it writes `NAME.new.png`
//! (what was rendered) and `NAME.diff.png` (differing pixels in magenta over a dimmed golden)
//! beside the golden, and fails saying how many pixels differed. `UPDATE_SNAPSHOTS=1` writes the
//! golden instead. Goldens are made on lavapipe, the CI renderer.

use std::path::{Path, PathBuf};

use image::{Rgba, RgbaImage};

/// How far two images may differ and still match.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tolerance {
    pub channel_tolerance: u8,
    pub max_differing_px: u32,
}

impl Tolerance {
    /// 8/255 per channel, and 0.1 % of the pixels (rasterisation differences between drivers
    /// fall on edges).
    pub fn default_for(img: &RgbaImage) -> Tolerance {
        Tolerance {
            channel_tolerance: 8,
            max_differing_px: (img.width() * img.height()).div_ceil(1000),
        }
    }
}

pub fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/golden")
}

/// The pixels of `a` that differ from `b` beyond the tolerance, or `None` if the sizes differ.
pub fn differing(a: &RgbaImage, b: &RgbaImage, channel_tolerance: u8) -> Option<Vec<(u32, u32)>> {
    if a.dimensions() != b.dimensions() {
        return None;
    }
    Some(
        a.enumerate_pixels()
            .filter(|(x, y, p)| {
                let q = b.get_pixel(*x, *y);
                (0..3).any(|c| p.0[c].abs_diff(q.0[c]) > channel_tolerance)
            })
            .map(|(x, y, _)| (x, y))
            .collect(),
    )
}

fn diff_image(golden: &RgbaImage, bad: &[(u32, u32)]) -> RgbaImage {
    let mut out = RgbaImage::from_fn(golden.width(), golden.height(), |x, y| {
        let p = golden.get_pixel(x, y).0;
        Rgba([p[0] / 3, p[1] / 3, p[2] / 3, 255])
    });
    for &(x, y) in bad {
        out.put_pixel(x, y, Rgba([255, 0, 255, 255]));
    }
    out
}

/// Asserts that `img` matches the golden `name` (without `.png`).
pub fn assert_matches(name: &str, img: &RgbaImage, tol: Tolerance) {
    let dir = golden_dir();
    let path = dir.join(format!("{name}.png"));
    let new_path = dir.join(format!("{name}.new.png"));
    let diff_path = dir.join(format!("{name}.diff.png"));
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(&dir).unwrap();
        img.save(&path).unwrap();
        let _ = std::fs::remove_file(&new_path);
        let _ = std::fs::remove_file(&diff_path);
        return;
    }
    let golden = match image::open(&path) {
        Ok(g) => g.to_rgba8(),
        Err(e) => {
            img.save(&new_path).unwrap();
            panic!(
                "{}: cannot read the golden ({e}); wrote {}; run with UPDATE_SNAPSHOTS=1 to make it",
                path.display(),
                new_path.display()
            );
        }
    };
    let Some(bad) = differing(img, &golden, tol.channel_tolerance) else {
        img.save(&new_path).unwrap();
        panic!(
            "{name}: rendered {:?} but the golden is {:?}; wrote {}",
            img.dimensions(),
            golden.dimensions(),
            new_path.display()
        );
    };
    if bad.len() as u32 > tol.max_differing_px {
        img.save(&new_path).unwrap();
        diff_image(&golden, &bad).save(&diff_path).unwrap();
        panic!(
            "{name}: {} pixels differ by more than {}/255 (at most {} may); wrote {} and {}; \
             UPDATE_SNAPSHOTS=1 accepts the new image",
            bad.len(),
            tol.channel_tolerance,
            tol.max_differing_px,
            new_path.display(),
            diff_path.display()
        );
    }
    let _ = std::fs::remove_file(&new_path);
    let _ = std::fs::remove_file(&diff_path);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differing_counts_pixels_beyond_the_tolerance_only() {
        let a = RgbaImage::from_pixel(4, 3, Rgba([100, 100, 100, 255]));
        let mut b = a.clone();
        b.put_pixel(0, 0, Rgba([108, 100, 100, 255]));
        b.put_pixel(1, 0, Rgba([100, 109, 100, 255]));
        b.put_pixel(2, 2, Rgba([0, 100, 100, 255]));
        assert_eq!(differing(&a, &b, 8).unwrap(), vec![(1, 0), (2, 2)]);
        assert!(differing(&a, &RgbaImage::new(3, 3), 8).is_none());
    }
}
