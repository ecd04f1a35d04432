//! The symmetric banded storage of the link matrices (half-bandwidth 3).

use std::vec::Vec;

use super::{FemError, check_dense};

/// Symmetric banded matrix of half-bandwidth 3, stored compactly by rows: `rows[i][3]` is the
/// diagonal entry `A[i][i]` and `rows[i][3 - d]` the sub-diagonal entry `A[i][i - d]`, `d = 1..=3`
/// (entries before column 0 are held as 0). Both link matrices have this shape in the
/// interleaved deflection/slope DOF order.
#[derive(Clone, Debug, PartialEq)]
pub struct SymBand {
    /// Band rows as described on the type.
    pub rows: Vec<[f64; 4]>,
}

/// Half-bandwidth of the link matrices in the interleaved DOF order.
pub const HALF_BANDWIDTH: usize = 3;

impl SymBand {
    /// A zero matrix of dimension `n`.
    pub fn zeros(n: usize) -> Self {
        Self {
            rows: std::vec![[0.0; 4]; n],
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.rows.len()
    }

    /// Entry `A[i][j]` (0 outside the band).
    ///
    /// # Panics
    /// If `i` or `j` is `≥ dim` (a programming error on this low-level type, not user input).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        let d = i - j;
        if d > HALF_BANDWIDTH {
            0.0
        } else {
            self.rows[i][HALF_BANDWIDTH - d]
        }
    }

    /// Adds `v` to `A[i][j]` and, by symmetry, `A[j][i]`.
    ///
    /// # Panics
    /// If an index is `≥ dim` or `|i − j| > 3`.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        self.rows[i][HALF_BANDWIDTH - (i - j)] += v;
    }

    /// `y = A x`.
    ///
    /// # Panics
    /// If `x` or `y` is shorter than `dim`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let r = &self.rows;
        let n = r.len();
        debug_assert!(x.len() == n && y.len() == n);
        // Row i gathers its lower part from row i and its upper part from rows i+1..=i+3.
        let entry = |i: usize| {
            let mut acc = r[i][3] * x[i];
            for d in 1..=3 {
                if i >= d {
                    acc += r[i][3 - d] * x[i - d];
                }
                if i + d < n {
                    acc += r[i + d][3 - d] * x[i + d];
                }
            }
            acc
        };
        if n < 8 {
            for (i, yi) in y.iter_mut().enumerate() {
                *yi = entry(i);
            }
            return;
        }
        for (i, yi) in y.iter_mut().enumerate().take(3) {
            *yi = entry(i);
        }
        for i in 3..n - 3 {
            let (a, b, c, d) = (&r[i], &r[i + 1], &r[i + 2], &r[i + 3]);
            y[i] = a[0] * x[i - 3]
                + a[1] * x[i - 2]
                + a[2] * x[i - 1]
                + a[3] * x[i]
                + b[2] * x[i + 1]
                + c[1] * x[i + 2]
                + d[0] * x[i + 3];
        }
        for (i, yi) in y.iter_mut().enumerate().skip(n - 3) {
            *yi = entry(i);
        }
    }

    /// Dense copy, row-major `dim × dim`, after [`check_dense`] (`what` names it in the error).
    pub fn try_to_dense(&self, what: &'static str) -> Result<Vec<f64>, FemError> {
        check_dense(what, self.dim(), 1)?;
        Ok(self.to_dense())
    }

    /// Dense copy, row-major `dim × dim` (unchecked size: see [`Self::try_to_dense`]).
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.dim();
        let mut a = std::vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(3)..=i {
                let v = self.get(i, j);
                a[i * n + j] = v;
                a[j * n + i] = v;
            }
        }
        a
    }
}
