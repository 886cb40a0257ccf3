//! 8-connected component labelling by runs: one pass over the mask to find each row's runs of
//! foreground and join them to the touching runs of the row above (union-find), one pass over
//! the runs to number the components and add up their moments in closed form, and a fill of
//! the label image.

use image::{GrayImage, ImageBuffer, Luma};

/// Labels per pixel: 0 for the background, components 1.. in raster order of their first pixel.
pub type Labels = ImageBuffer<Luma<u32>, Vec<u32>>;

/// A row's run of foreground pixels, `x0..x1`.
#[derive(Debug, Clone, Copy)]
struct Run {
    y: u32,
    x0: u32,
    x1: u32,
}

/// Exact integer sums over a component's pixel indices: count, first and second moments, box
/// (`max` exclusive), and its first pixel in raster order.
#[derive(Debug, Clone, Copy)]
pub struct Sums {
    pub n: u64,
    pub sx: u64,
    pub sy: u64,
    pub sxx: u64,
    pub syy: u64,
    pub sxy: u64,
    pub min: [u32; 2],
    pub max: [u32; 2],
    pub first: [u32; 2],
}

impl Default for Sums {
    fn default() -> Self {
        Sums {
            n: 0,
            sx: 0,
            sy: 0,
            sxx: 0,
            syy: 0,
            sxy: 0,
            min: [u32::MAX; 2],
            max: [0; 2],
            first: [0; 2],
        }
    }
}

/// Sum of k and of k^2 for k in 0..n.
fn power_sums(n: u64) -> (u64, u64) {
    let s1 = n * n.saturating_sub(1) / 2;
    let s2 = if n == 0 { 0 } else { (n - 1) * n * (2 * n - 1) / 6 };
    (s1, s2)
}

impl Sums {
    fn add(&mut self, r: Run) {
        let (x0, x1, y) = (u64::from(r.x0), u64::from(r.x1), u64::from(r.y));
        let len = x1 - x0;
        if self.n == 0 {
            self.first = [r.x0, r.y];
        }
        let (a1, a2) = power_sums(x1);
        let (b1, b2) = power_sums(x0);
        let (sx, sxx) = (a1 - b1, a2 - b2);
        self.n += len;
        self.sx += sx;
        self.sy += y * len;
        self.sxx += sxx;
        self.syy += y * y * len;
        self.sxy += y * sx;
        self.min = [self.min[0].min(r.x0), self.min[1].min(r.y)];
        self.max = [self.max[0].max(r.x1), self.max[1].max(r.y + 1)];
    }
}

/// The labels of `mask`'s non-zero pixels and the sums of each component (index 0, the
/// background, left empty).
pub fn label(mask: &GrayImage) -> (Labels, Vec<Sums>) {
    let runs = runs(mask);
    let roots = join(&runs);
    let mut labels = Labels::new(mask.width(), mask.height());
    let mut of_root = vec![0u32; runs.len()];
    let mut sums = vec![Sums::default()];
    let w = mask.width() as usize;
    for (i, r) in runs.iter().enumerate() {
        let root = roots[i];
        if of_root[root] == 0 {
            of_root[root] = sums.len() as u32;
            sums.push(Sums::default());
        }
        let l = of_root[root];
        sums[l as usize].add(*r);
        let row = r.y as usize * w;
        labels.as_mut()[row + r.x0 as usize..row + r.x1 as usize].fill(l);
    }
    (labels, sums)
}

/// Every row's runs, in raster order.
fn runs(mask: &GrayImage) -> Vec<Run> {
    let mut out = Vec::new();
    let w = mask.width() as usize;
    if w == 0 {
        return out;
    }
    for (y, row) in mask.as_raw().chunks_exact(w).enumerate() {
        let mut x = 0;
        while x < w {
            if row[x] == 0 {
                x += 1;
                continue;
            }
            let x0 = x;
            while x < w && row[x] != 0 {
                x += 1;
            }
            out.push(Run {
                y: y as u32,
                x0: x0 as u32,
                x1: x as u32,
            });
        }
    }
    out
}

/// The root run of each run's component: runs of consecutive rows join where they touch,
/// diagonals included.
fn join(runs: &[Run]) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..runs.len()).collect();
    let (mut prev, mut row_start) = (0..0, 0);
    for i in 0..runs.len() {
        if i == 0 || runs[i].y != runs[i - 1].y {
            prev = if i > 0 && runs[i - 1].y + 1 == runs[i].y {
                row_start..i
            } else {
                i..i
            };
            row_start = i;
        }
        let r = runs[i];
        // Runs of the row above that end before this one's left neighbour cannot touch it or
        // any run further right.
        while prev.start < prev.end && runs[prev.start].x1 < r.x0 {
            prev.start += 1;
        }
        let mut k = prev.start;
        while k < prev.end && runs[k].x0 <= r.x1 {
            union(&mut parent, k, i);
            k += 1;
        }
    }
    (0..runs.len()).map(|i| find(&mut parent, i)).collect()
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Joins two sets under the smaller root, so a component's root is its first run.
fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    parent[ra.max(rb)] = ra.min(rb);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(rows: &[&str]) -> GrayImage {
        let w = rows[0].len() as u32;
        GrayImage::from_fn(w, rows.len() as u32, |x, y| {
            Luma([if rows[y as usize].as_bytes()[x as usize] == b'#' {
                255
            } else {
                0
            }])
        })
    }

    fn labels_of(rows: &[&str]) -> Vec<u32> {
        label(&mask(rows)).0.into_raw()
    }

    #[test]
    fn diagonals_join_and_gaps_split() {
        assert_eq!(
            labels_of(&["#..#", ".#..", "..#."]),
            vec![1, 0, 0, 2, 0, 1, 0, 0, 0, 0, 1, 0]
        );
        assert_eq!(labels_of(&["#.#", "...", "#.#"]), vec![1, 0, 2, 0, 0, 0, 3, 0, 4]);
    }

    #[test]
    fn a_u_joins_at_its_bottom_and_keeps_its_first_label() {
        assert_eq!(
            labels_of(&["#.#.#", "#.#.#", "#####"]),
            vec![1, 0, 1, 0, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1, 1]
        );
        assert_eq!(labels_of(&["..#", ".#.", "#.#"]), vec![0, 0, 1, 0, 1, 0, 1, 0, 1]);
    }

    #[test]
    fn sums_match_pixel_by_pixel() {
        let rows = ["##..###", ".#####.", "...#..#"];
        let (labels, sums) = label(&mask(&rows));
        let mut want = vec![Sums::default(); sums.len()];
        for (x, y, l) in labels.enumerate_pixels() {
            if l.0[0] != 0 {
                let s = &mut want[l.0[0] as usize];
                let (xu, yu) = (u64::from(x), u64::from(y));
                s.n += 1;
                s.sx += xu;
                s.sy += yu;
                s.sxx += xu * xu;
                s.syy += yu * yu;
                s.sxy += xu * yu;
            }
        }
        for (a, b) in sums.iter().zip(&want) {
            assert_eq!(
                (a.n, a.sx, a.sy, a.sxx, a.syy, a.sxy),
                (b.n, b.sx, b.sy, b.sxx, b.syy, b.sxy)
            );
        }
        assert_eq!(sums.len(), 2, "one component, joined diagonally at its right");
        assert_eq!((sums[1].min, sums[1].max), ([0, 0], [7, 3]));
    }

    #[test]
    fn empty_and_one_pixel_masks() {
        assert_eq!(label(&GrayImage::new(0, 0)).1.len(), 1);
        assert_eq!(label(&GrayImage::new(0, 5)).1.len(), 1);
        let (l, s) = label(&mask(&["#"]));
        assert_eq!((l.into_raw(), s.len(), s[1].n), (vec![1], 2, 1));
    }
}
