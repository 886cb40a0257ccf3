//! The seed's pickup score matrix: one entry per colour and pile partition (4 x 3), all ones at
//! the start. Selecting a spot multiplies the matrix by a cross kernel centred on it (5 at the
//! spot, 3 on its row and column, 1 elsewhere); releasing it multiplies by the reciprocal kernel.
//! Entries near agents already picking grow, which steers the next agent to an unhindered spot.

use serde::Serialize;

/// The cross kernel's three values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Kernel {
    pub centre: f64,
    pub cross: f64,
    pub other: f64,
}

impl Kernel {
    /// The kernel's value at (row, col) for a selection at (sel_row, sel_col).
    pub fn at(&self, row: usize, col: usize, sel_row: usize, sel_col: usize) -> f64 {
        match (row == sel_row, col == sel_col) {
            (true, true) => self.centre,
            (true, false) | (false, true) => self.cross,
            (false, false) => self.other,
        }
    }
}

/// A release that had no matching selection.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("spot ({row}, {col}) released but not selected")]
pub struct NotSelected {
    pub row: usize,
    pub col: usize,
}

/// The matrix. It keeps the count of live selections per entry and forms each value as the
/// product of the kernels applied, so a release restores the matrix exactly (no floating-point
/// drift from multiplying by 1/3 and 1/5).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreMatrix {
    rows: usize,
    cols: usize,
    kernel: Kernel,
    selections: Vec<u32>,
}

impl ScoreMatrix {
    pub fn new(rows: usize, cols: usize, kernel: Kernel) -> Self {
        Self {
            rows,
            cols,
            kernel,
            selections: vec![0; rows * cols],
        }
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Multiplies by the kernel centred on (row, col).
    pub fn select(&mut self, row: usize, col: usize) {
        self.selections[row * self.cols + col] += 1;
    }

    /// Multiplies by the reciprocal kernel centred on (row, col).
    pub fn release(&mut self, row: usize, col: usize) -> Result<(), NotSelected> {
        let n = &mut self.selections[row * self.cols + col];
        if *n == 0 {
            return Err(NotSelected { row, col });
        }
        *n -= 1;
        Ok(())
    }

    /// Live selections at (row, col).
    pub fn selected(&self, row: usize, col: usize) -> u32 {
        self.selections[row * self.cols + col]
    }

    pub fn value(&self, row: usize, col: usize) -> f64 {
        let mut v = 1.0;
        for sr in 0..self.rows {
            for sc in 0..self.cols {
                let n = self.selections[sr * self.cols + sc];
                if n > 0 {
                    v *= self.kernel.at(row, col, sr, sc).powi(n as i32);
                }
            }
        }
        v
    }

    /// The whole matrix, row by row.
    pub fn values(&self) -> Vec<Vec<f64>> {
        (0..self.rows)
            .map(|r| (0..self.cols).map(|c| self.value(r, c)).collect())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const SEED: Kernel = Kernel {
        centre: 5.0,
        cross: 3.0,
        other: 1.0,
    };

    #[test]
    fn the_seeds_example_selection_at_2_2() {
        // The paper's example selects element (2, 2), 1-based: row 1, column 1 here.
        let mut m = ScoreMatrix::new(4, 3, SEED);
        assert!(m.values().iter().flatten().all(|v| *v == 1.0));
        m.select(1, 1);
        let expected = vec![
            vec![1.0, 3.0, 1.0],
            vec![3.0, 5.0, 3.0],
            vec![1.0, 3.0, 1.0],
            vec![1.0, 3.0, 1.0],
        ];
        assert_eq!(m.values(), expected);
        m.release(1, 1).unwrap();
        assert!(m.values().iter().flatten().all(|v| *v == 1.0));
    }

    #[test]
    fn selections_compound() {
        let mut m = ScoreMatrix::new(4, 3, SEED);
        m.select(0, 0);
        m.select(0, 2);
        assert_eq!(m.value(0, 0), 15.0);
        assert_eq!(m.value(0, 1), 9.0);
        assert_eq!(m.value(3, 1), 1.0);
    }

    #[test]
    fn releasing_an_unselected_spot_is_an_error() {
        let mut m = ScoreMatrix::new(4, 3, SEED);
        assert_eq!(m.release(2, 1), Err(NotSelected { row: 2, col: 1 }));
    }

    proptest! {
        #[test]
        fn select_then_release_restores_the_matrix(ops in prop::collection::vec((0usize..4, 0usize..3), 0..20)) {
            let mut m = ScoreMatrix::new(4, 3, SEED);
            m.select(3, 0);
            let before = m.values();
            for (r, c) in &ops {
                m.select(*r, *c);
            }
            for (r, c) in ops.iter().rev() {
                m.release(*r, *c).unwrap();
            }
            prop_assert_eq!(m.values(), before);
        }
    }
}
