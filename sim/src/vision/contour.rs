//! The outer border of one labelled component, by Moore-neighbour tracing on the label image.

use super::label::Labels;

/// The 8 neighbours clockwise on screen (y down), from the west.
const AROUND: [[i32; 2]; 8] = [
    [-1, 0],
    [-1, -1],
    [0, -1],
    [1, -1],
    [1, 0],
    [1, 1],
    [0, 1],
    [-1, 1],
];

/// The border pixels of the component `label` whose first pixel in raster order is `start`,
/// clockwise on screen from `start`, each once per visit (a one-pixel-wide neck is visited from
/// both sides).
pub fn trace_outer(labels: &Labels, label: u32, start: [u32; 2]) -> Vec<[i32; 2]> {
    let inside = |p: [i32; 2]| {
        p[0] >= 0
            && p[1] >= 0
            && labels
                .get_pixel_checked(p[0] as u32, p[1] as u32)
                .is_some_and(|l| l.0[0] == label)
    };
    let s = [start[0] as i32, start[1] as i32];
    let mut out = vec![s];
    // The pixel west of the first one in raster order is outside; the search turns from it.
    let Some((first, mut from)) = next(s, 0, &inside) else {
        return out;
    };
    let mut p = first;
    // Each border pixel is entered at most from 4 sides; this bounds a trace gone wrong.
    let limit = 4 * (labels.width() as usize * labels.height() as usize) + 8;
    while out.len() < limit {
        out.push(p);
        let Some((q, back)) = next(p, from, &inside) else {
            break;
        };
        if p == s && q == first {
            out.pop();
            break;
        }
        (p, from) = (q, back);
    }
    out
}

/// Around `p`, clockwise starting after direction `from` (an outside neighbour), the first
/// neighbour inside, and the direction of the outside neighbour just before it, as seen from
/// that inside neighbour.
fn next(p: [i32; 2], from: usize, inside: &impl Fn([i32; 2]) -> bool) -> Option<([i32; 2], usize)> {
    (1..=8).map(|k| (from + k) % 8).find_map(|d| {
        let q = [p[0] + AROUND[d][0], p[1] + AROUND[d][1]];
        if !inside(q) {
            return None;
        }
        let prev = (d + 7) % 8;
        let b = [p[0] + AROUND[prev][0], p[1] + AROUND[prev][1]];
        Some((q, direction(q, b)))
    })
}

/// The direction from `q` to its neighbour `b`.
fn direction(q: [i32; 2], b: [i32; 2]) -> usize {
    let d = [b[0] - q[0], b[1] - q[1]];
    AROUND.iter().position(|a| *a == d).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::label::label;
    use image::{GrayImage, Luma};

    fn trace(rows: &[&str]) -> Vec<[i32; 2]> {
        let w = rows[0].len() as u32;
        let mask = GrayImage::from_fn(w, rows.len() as u32, |x, y| {
            Luma([if rows[y as usize].as_bytes()[x as usize] == b'#' {
                255
            } else {
                0
            }])
        });
        let (labels, sums) = label(&mask);
        let start = labels
            .enumerate_pixels()
            .find(|(_, _, l)| l.0[0] == 1)
            .map(|(x, y, _)| [x, y])
            .unwrap();
        assert!(sums.len() >= 2);
        trace_outer(&labels, 1, start)
    }

    #[test]
    fn a_single_pixel_and_a_bar() {
        assert_eq!(trace(&["...", ".#.", "..."]), vec![[1, 1]]);
        assert_eq!(trace(&["###"]), vec![[0, 0], [1, 0], [2, 0], [1, 0]]);
    }

    #[test]
    fn a_square_clockwise() {
        let c = trace(&["....", ".##.", ".##.", "...."]);
        assert_eq!(c, vec![[1, 1], [2, 1], [2, 2], [1, 2]]);
    }

    #[test]
    fn a_filled_rectangle_and_a_ring_give_their_outer_border_only() {
        let c = trace(&["#####", "#...#", "#####"]);
        assert_eq!(c.len(), 12);
        let c = trace(&["####", "####", "####"]);
        assert_eq!(c.len(), 10);
        assert!(!c.contains(&[1, 1]) && !c.contains(&[2, 1]));
    }

    #[test]
    fn a_diagonal_neck_is_crossed_both_ways() {
        let c = trace(&["#..", ".#.", "..#"]);
        assert_eq!(c, vec![[0, 0], [1, 1], [2, 2], [1, 1]]);
    }
}
