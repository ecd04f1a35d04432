//! Banded `L D Lᵀ` factorisation of symmetric matrices of half-bandwidth 3 ([`SymBand`]), the
//! kernel of both modal solvers. `O(n)` storage and work; no pivoting (the matrices factored are
//! SPD, or — for the Sturm inertia check — factored only to count negative pivots).

use crate::fem::SymBand;
use std::cell::OnceCell;
use std::vec::Vec;

/// `a + shift·b` as band rows.
fn shifted_rows(a: &SymBand, shifted: Option<(f64, &SymBand)>) -> Vec<[f64; 4]> {
    let mut rows = a.rows.clone();
    if let Some((s, b)) = shifted {
        for (r, br) in rows.iter_mut().zip(&b.rows) {
            for (x, y) in r.iter_mut().zip(br) {
                *x += s * y;
            }
        }
    }
    rows
}

/// Eliminates rows `0..min(n, 3)` (partial bands) in place; returns the negative pivots.
fn head_rows(rows: &mut [[f64; 4]]) -> usize {
    let mut negatives = 0;
    for i in 0..rows.len().min(3) {
        // rows[i][3 − (i − j)] holds L[i][j] once computed.
        let lo = i.saturating_sub(3);
        for j in lo..i {
            let mut s = rows[i][3 - (i - j)];
            for k in lo..j {
                s -= rows[i][3 - (i - k)] * rows[k][3] * rows[j][3 - (j - k)];
            }
            rows[i][3 - (i - j)] = s / rows[j][3];
        }
        let mut d = rows[i][3];
        for k in lo..i {
            let l = rows[i][3 - (i - k)];
            d -= l * l * rows[k][3];
        }
        if d < 0.0 {
            negatives += 1;
        }
        if d == 0.0 {
            d = f64::MIN_POSITIVE;
        }
        rows[i][3] = d;
    }
    negatives
}

/// Eliminates row `i ≥ 3` (full band): the operations of [`head_rows`]'s general loop in the
/// same order, written out with the previous rows' entries read once (the general loop's bounds
/// and re-reads made it several times slower). Returns 1 for a negative pivot.
#[inline(always)]
fn full_row(rows: &mut [[f64; 4]], i: usize) -> usize {
    let (row, negative) = eliminate(&rows[i - 3], &rows[i - 2], &rows[i - 1], rows[i]);
    rows[i] = row;
    negative
}

/// The elimination of one full-band row `a` given the three factored rows before it (`r3` the
/// oldest): the new row `[L[i][i−3], L[i][i−2], L[i][i−1], D[i]]` and 1 for a negative pivot.
#[inline(always)]
fn eliminate(r3: &[f64; 4], r2: &[f64; 4], r1: &[f64; 4], a: [f64; 4]) -> ([f64; 4], usize) {
    let (d1, d2, d3) = (r1[3], r2[3], r3[3]);
    // j = i − 3 (no k), j = i − 2 (k = i − 3), j = i − 1 (k = i − 3, i − 2).
    let l0 = a[0] / d3;
    let l1 = (a[1] - l0 * d3 * r2[2]) / d2;
    let l2 = (a[2] - l0 * d3 * r1[1] - l1 * d2 * r1[2]) / d1;
    let mut d = a[3];
    d -= l0 * l0 * d3;
    d -= l1 * l1 * d2;
    d -= l2 * l2 * d1;
    let negative = usize::from(d < 0.0);
    if d == 0.0 {
        d = f64::MIN_POSITIVE;
    }
    ([l0, l1, l2, d], negative)
}

/// An elimination that keeps only its last three rows: the negative-pivot count (Sylvester
/// inertia) and the smallest pivot relative to the matrix's own diagonal, without storing the
/// factor. Rows are fed in order; each result equals [`BandLdlt::factor`]'s.
struct Streaming {
    /// The last three factored rows (oldest first); the raw head rows until three are in.
    last: [[f64; 4]; 3],
    i: usize,
    negatives: usize,
    min_ratio: (f64, usize),
}

impl Streaming {
    fn new() -> Self {
        Self {
            last: [[0.0; 4]; 3],
            i: 0,
            negatives: 0,
            min_ratio: (f64::INFINITY, 0),
        }
    }

    fn record(&mut self, i: usize, raw_diag: f64, row: &[f64; 4]) {
        let ratio = if raw_diag > 0.0 {
            row[3] / raw_diag
        } else {
            -1.0
        };
        if ratio < self.min_ratio.0 {
            self.min_ratio = (ratio, i);
        }
    }

    /// Factors the buffered head rows (`h ≤ 3` of them) by [`head_rows`].
    fn flush_head(&mut self, h: usize) {
        let raw = self.last;
        let mut head = raw;
        self.negatives += head_rows(&mut head[..h]);
        for i in 0..h {
            self.record(i, raw[i][3], &head[i]);
        }
        self.last = head;
    }

    #[inline(always)]
    fn push(&mut self, a: [f64; 4]) {
        if self.i < 3 {
            self.last[self.i] = a;
            self.i += 1;
            if self.i == 3 {
                self.flush_head(3);
            }
            return;
        }
        let (row, neg) = eliminate(&self.last[0], &self.last[1], &self.last[2], a);
        self.record(self.i, a[3], &row);
        self.negatives += neg;
        self.last = [self.last[1], self.last[2], row];
        self.i += 1;
    }

    /// Negative pivots and smallest pivot ratio once every row is in.
    fn finish(mut self) -> (usize, (f64, usize)) {
        if self.i < 3 {
            self.flush_head(self.i);
        }
        (self.negatives, self.min_ratio)
    }
}

/// The factor of `k + σ m` (stored, with its negative-pivot count) computed in one loop with
/// two streaming eliminations whose dependent chains overlap with it: of `m` (its smallest pivot
/// ratio and index, the mass-definiteness check) and, if `sturm = Some(s)`, of `k − s m` (its
/// negative-pivot count: the eigenvalues below `s`).
pub(crate) fn factor_with_checks(
    k: &SymBand,
    m: &SymBand,
    sigma: f64,
    sturm: Option<f64>,
) -> ((BandLdlt, usize), (f64, usize), Option<usize>) {
    let mut rows = shifted_rows(k, Some((sigma, m)));
    let n = rows.len();
    let mut negatives = head_rows(&mut rows);
    let mut mass = Streaming::new();
    let mut below = Streaming::new();
    let s = sturm.unwrap_or(0.0);
    let shifted = |i: usize| {
        let (kr, mr) = (&k.rows[i], &m.rows[i]);
        [
            kr[0] - s * mr[0],
            kr[1] - s * mr[1],
            kr[2] - s * mr[2],
            kr[3] - s * mr[3],
        ]
    };
    for i in 0..n.min(3) {
        mass.push(m.rows[i]);
        if sturm.is_some() {
            below.push(shifted(i));
        }
    }
    if sturm.is_some() {
        for i in 3..n {
            negatives += full_row(&mut rows, i);
            mass.push(m.rows[i]);
            below.push(shifted(i));
        }
    } else {
        for i in 3..n {
            negatives += full_row(&mut rows, i);
            mass.push(m.rows[i]);
        }
    }
    (
        (BandLdlt { rows }, negatives),
        mass.finish().1,
        sturm.map(|_| below.finish().0),
    )
}

/// `A = L D Lᵀ` with unit lower-triangular banded `L`: `rows[i][3 - d]` holds `L[i][i - d]`,
/// `rows[i][3]` holds `D[i]`.
#[derive(Clone, Debug)]
pub(crate) struct BandLdlt {
    pub(crate) rows: Vec<[f64; 4]>,
}

impl BandLdlt {
    /// Factors `a + shift·b` (`b` optional). Returns the factor and the number of negative
    /// pivots (Sylvester inertia). A zero pivot is replaced by a tiny positive one so the count
    /// stays defined; callers that need definiteness check the pivots.
    pub(crate) fn factor(a: &SymBand, shifted: Option<(f64, &SymBand)>) -> (Self, usize) {
        let mut rows = shifted_rows(a, shifted);
        let n = rows.len();
        let mut negatives = head_rows(&mut rows);
        for i in 3..n {
            negatives += full_row(&mut rows, i);
        }
        (Self { rows }, negatives)
    }

    /// Solves `A x = b` in place.
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        let rows = &self.rows;
        let n = rows.len();
        if n < 8 {
            self.solve_small(x);
            return;
        }
        // Forward: L y = b, carrying the last three values in registers (the recurrence is
        // latency-bound; this keeps one FMA chain per row).
        for i in 1..3 {
            let mut s = x[i];
            for d in 1..=i {
                s -= rows[i][3 - d] * x[i - d];
            }
            x[i] = s;
        }
        let (mut a, mut b, mut c) = (x[0], x[1], x[2]);
        for i in 3..n {
            let r = &rows[i];
            let v = x[i] - r[0] * a - r[1] * b - r[2] * c;
            x[i] = v;
            a = b;
            b = c;
            c = v;
        }
        for (xi, r) in x.iter_mut().zip(rows) {
            *xi /= r[3];
        }
        // Backward: Lᵀ x = y as a gather over rows i+1..=i+3.
        let mut p = x[n - 1];
        x[n - 2] -= rows[n - 1][2] * p;
        let mut q = p;
        p = x[n - 2];
        x[n - 3] -= rows[n - 2][2] * p + rows[n - 1][1] * q;
        let mut t = q;
        q = p;
        p = x[n - 3];
        for i in (0..n - 3).rev() {
            let v = x[i] - rows[i + 1][2] * p - rows[i + 2][1] * q - rows[i + 3][0] * t;
            x[i] = v;
            t = q;
            q = p;
            p = v;
        }
    }

    fn solve_small(&self, x: &mut [f64]) {
        let rows = &self.rows;
        let n = rows.len();
        for i in 1..n {
            let mut s = x[i];
            for d in 1..=i.min(3) {
                s -= rows[i][3 - d] * x[i - d];
            }
            x[i] = s;
        }
        for (xi, r) in x.iter_mut().zip(rows) {
            *xi /= r[3];
        }
        for i in (0..n).rev() {
            let xi = x[i];
            for d in 1..=i.min(3) {
                x[i - d] -= rows[i][3 - d] * xi;
            }
        }
    }

    /// `x ← D^{-1/2} L⁻¹ x`, the forward half with a symmetric split, starting at row `first`
    /// (entries before `first` must be zero).
    pub(crate) fn forward_half(&self, x: &mut [f64], first: usize) {
        let rows = &self.rows;
        let n = rows.len();
        for i in first..n {
            let lo = i.saturating_sub(3).max(first);
            let mut s = x[i];
            for k in lo..i {
                s -= rows[i][3 - (i - k)] * x[k];
            }
            x[i] = s;
        }
        for i in first..n {
            x[i] /= rows[i][3].sqrt();
        }
    }

    /// `x ← L⁻ᵀ D^{-1/2} x`, the backward half.
    pub(crate) fn backward_half(&self, x: &mut [f64]) {
        let rows = &self.rows;
        for (xi, r) in x.iter_mut().zip(rows) {
            *xi /= r[3].sqrt();
        }
        for i in (0..rows.len()).rev() {
            let xi = x[i];
            for d in 1..=i.min(3) {
                x[i - d] -= rows[i][3 - d] * xi;
            }
        }
    }
}

/// A [`SymBand`] stored by diagonals for repeated products: `diag[3 − d][i] = A[i][i − d]`,
/// `d = 0..=3` (the upper half is the same arrays shifted, `A[i][i + d] = diag[3 − d][i + d]`).
/// Row `i` of `A x` is then seven unit-stride products, which vectorise across rows; the row
/// layout of [`SymBand`] gathers the upper half from three other rows and stays scalar. The sum
/// runs in the same order as [`SymBand::mul_vec`], so both give identical results.
#[derive(Clone, Debug)]
pub(crate) struct BandMul {
    diag: [Vec<f64>; 4],
}

impl BandMul {
    pub(crate) fn new(a: &SymBand) -> Self {
        Self {
            diag: core::array::from_fn(|k| a.rows.iter().map(|r| r[k]).collect()),
        }
    }

    /// `y = A x`.
    pub(crate) fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let g = &self.diag;
        let n = g[3].len();
        debug_assert!(x.len() == n && y.len() == n);
        // Edge rows: the same sum as `SymBand::mul_vec`'s `entry` (centre, then ∓d pairs).
        let entry = |i: usize| {
            let mut acc = g[3][i] * x[i];
            for d in 1..=3 {
                if i >= d {
                    acc += g[3 - d][i] * x[i - d];
                }
                if i + d < n {
                    acc += g[3 - d][i + d] * x[i + d];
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
        for i in (0..3).chain(n - 3..n) {
            y[i] = entry(i);
        }
        // Rows 3..n−3 with windows of equal length m (no bounds checks in the loop).
        let m = n - 6;
        let xs: [&[f64]; 7] = core::array::from_fn(|k| &x[k..k + m]);
        let lo: [&[f64]; 4] = core::array::from_fn(|k| &g[k][3..3 + m]);
        let (u1, u2, u3) = (&g[2][4..4 + m], &g[1][5..5 + m], &g[0][6..6 + m]);
        for (i, yi) in y[3..3 + m].iter_mut().enumerate() {
            *yi = lo[0][i] * xs[0][i]
                + lo[1][i] * xs[1][i]
                + lo[2][i] * xs[2][i]
                + lo[3][i] * xs[3][i]
                + u1[i] * xs[4][i]
                + u2[i] * xs[5][i]
                + u3[i] * xs[6][i];
        }
    }
}

impl BandMul {
    /// `Y = A X` for a block of `B` vectors stored row-interleaved (`x[i][j]` is entry `i` of
    /// vector `j`): [`Self::mul_vec`] for each column up to round-off (the interior rows sum the
    /// centre first, then the ∓d pairs, as the edge rows of both do).
    pub(crate) fn mul_block<const B: usize>(&self, x: &[[f64; B]], y: &mut [[f64; B]]) {
        let g = &self.diag;
        let n = g[3].len();
        debug_assert!(x.len() == n && y.len() == n);
        let edge = |i: usize| {
            let mut acc = [0.0; B];
            for j in 0..B {
                acc[j] = g[3][i] * x[i][j];
            }
            for d in 1..=3 {
                if i >= d {
                    let (c, xr) = (g[3 - d][i], &x[i - d]);
                    for j in 0..B {
                        acc[j] += c * xr[j];
                    }
                }
                if i + d < n {
                    let (c, xr) = (g[3 - d][i + d], &x[i + d]);
                    for j in 0..B {
                        acc[j] += c * xr[j];
                    }
                }
            }
            acc
        };
        if n < 8 {
            for (i, yi) in y.iter_mut().enumerate() {
                *yi = edge(i);
            }
            return;
        }
        for i in (0..3).chain(n - 3..n) {
            y[i] = edge(i);
        }
        // Rows 3..n−3: the same sums (centre, then the ∓d pairs) without bounds tests.
        let m = n - 6;
        let (d0, l1, l2, l3) = (
            &g[3][3..3 + m],
            &g[2][3..3 + m],
            &g[1][3..3 + m],
            &g[0][3..3 + m],
        );
        let (u1, u2, u3) = (&g[2][4..4 + m], &g[1][5..5 + m], &g[0][6..6 + m]);
        let xw = x.windows(7);
        for (i, (yi, w)) in y[3..3 + m].iter_mut().zip(xw).enumerate() {
            let mut acc = [0.0; B];
            for j in 0..B {
                acc[j] = d0[i] * w[3][j];
                acc[j] += l1[i] * w[2][j];
                acc[j] += u1[i] * w[4][j];
                acc[j] += l2[i] * w[1][j];
                acc[j] += u2[i] * w[5][j];
                acc[j] += l3[i] * w[0][j];
                acc[j] += u3[i] * w[6][j];
            }
            *yi = acc;
        }
    }
}

/// Forward and backward pair coefficients of [`PairSolve`].
type PairTables = (Vec<[f64; 8]>, Vec<[f64; 8]>);

/// The solve of a [`BandLdlt`] rearranged two rows at a time, for the latency-bound single
/// right-hand-side solves of the Lanczos iteration.
///
/// The forward recurrence `v_i = x_i − a_i v_{i−3} − b_i v_{i−2} − c_i v_{i−1}` makes each row
/// wait for the one before it. Substituting `v_i` into row `i + 1` gives
/// `v_{i+1} = (x_{i+1} − c_{i+1} x_i) + c_{i+1} a_i v_{i−3} + (c_{i+1} b_i − a_{i+1}) v_{i−2}
/// + (c_{i+1} c_i − b_{i+1}) v_{i−1}`: both rows of a pair then depend only on the previous pair,
/// which halves the dependent chain. The backward recurrence is paired the same way. The
/// arithmetic differs from [`BandLdlt::solve_in_place`] only by round-off.
#[derive(Clone, Debug)]
pub(crate) struct PairSolve {
    /// `1 / D_i` (a multiplication, folded into the backward sweep, instead of a division pass).
    inv_d: Vec<f64>,
    /// The factor itself (its first and last rows are solved one at a time).
    pub(crate) f: BandLdlt,
    /// Forward pairs starting at row `3 + 2p`: `[a_i, b_i, c_i, c_{i+1}, c_{i+1} a_i,
    /// c_{i+1} b_i − a_{i+1}, c_{i+1} c_i − b_{i+1}, 0]`; then backward pairs ending at row
    /// `i − 1`, `i = n − 4 − 2p`, coefficients on `x_{i+1..=i+3}`:
    /// `[e, f, g, e', e' e − f', e' f − g', e' g, 0]` with `e = L[i+1][i]`, `f = L[i+2][i]`,
    /// `g = L[i+3][i]` and the primed ones for row `i − 1`.
    pairs: OnceCell<PairTables>,
}

impl PairSolve {
    pub(crate) fn new(f: BandLdlt) -> Self {
        let inv_d = f.rows.iter().map(|r| 1.0 / r[3]).collect();
        Self {
            inv_d,
            f,
            pairs: OnceCell::new(),
        }
    }

    /// The paired coefficients (built on the first single solve: the blocked solves of the
    /// nested iteration never need them).
    fn pairs(&self) -> &PairTables {
        self.pairs.get_or_init(|| {
            let rows = &self.f.rows;
            let n = rows.len();
            let mut fwd = Vec::new();
            let mut i = 3;
            while i + 1 < n {
                let (r, s) = (&rows[i], &rows[i + 1]);
                let (a, b, c) = (r[0], r[1], r[2]);
                let (a1, b1, c1) = (s[0], s[1], s[2]);
                fwd.push([a, b, c, c1, c1 * a, c1 * b - a1, c1 * c - b1, 0.0]);
                i += 2;
            }
            let mut bwd = Vec::new();
            if n >= 8 {
                // Pair (i, i − 1) for i = n − 4, n − 6, … ≥ 1; row 0 alone if left over.
                let mut i = n - 4;
                while i >= 1 {
                    let (e, f, g) = (rows[i + 1][2], rows[i + 2][1], rows[i + 3][0]);
                    let (e1, f1, g1) = (rows[i][2], rows[i + 1][1], rows[i + 2][0]);
                    bwd.push([e, f, g, e1, e1 * e - f1, e1 * f - g1, e1 * g, 0.0]);
                    if i < 3 {
                        break;
                    }
                    i -= 2;
                }
            }
            (fwd, bwd)
        })
    }

    /// Solves `A x = b` in place (`n ≥ 8`; smaller systems go through the row-by-row solve).
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        let rows = &self.f.rows;
        let n = rows.len();
        if n < 8 {
            self.f.solve_in_place(x);
            return;
        }
        for i in 1..3 {
            let mut s = x[i];
            for d in 1..=i {
                s -= rows[i][3 - d] * x[i - d];
            }
            x[i] = s;
        }
        // Forward, two rows per step; (p, q, r) = (v_{i−3}, v_{i−2}, v_{i−1}).
        let (mut p, mut q, mut r) = (x[0], x[1], x[2]);
        let mut i = 3;
        let (fwd, bwd) = self.pairs();
        for c in fwd {
            let (xi, xj) = (x[i], x[i + 1]);
            let vi = xi - c[0] * p - c[1] * q - c[2] * r;
            let vj = (xj - c[3] * xi) + c[4] * p + c[5] * q + c[6] * r;
            x[i] = vi;
            x[i + 1] = vj;
            p = r;
            q = vi;
            r = vj;
            i += 2;
        }
        if i < n {
            let rw = &rows[i];
            x[i] = x[i] - rw[0] * p - rw[1] * q - rw[2] * r;
        }
        // Backward (with the D⁻¹ scaling of each entry as it is read): rows n−1, n−2, n−3 one at a time, then pairs (i, i − 1) from i = n − 4;
        // (u, s, t) = (x_{i+1}, x_{i+2}, x_{i+3}).
        let id = &self.inv_d;
        let t0 = x[n - 1] * id[n - 1];
        x[n - 1] = t0;
        let s0 = x[n - 2] * id[n - 2] - rows[n - 1][2] * t0;
        x[n - 2] = s0;
        let u0 = x[n - 3] * id[n - 3] - (rows[n - 2][2] * s0 + rows[n - 1][1] * t0);
        x[n - 3] = u0;
        let (mut u, mut s, mut t) = (u0, s0, t0);
        let mut i = n - 4;
        for c in bwd {
            let (yi, yj) = (x[i] * id[i], x[i - 1] * id[i - 1]);
            let xi = yi - c[0] * u - c[1] * s - c[2] * t;
            let xj = (yj - c[3] * yi) + c[4] * u + c[5] * s + c[6] * t;
            x[i] = xi;
            x[i - 1] = xj;
            t = u;
            s = xi;
            u = xj;
            i = i.saturating_sub(2);
        }
        if n - 4 == 2 * bwd.len() {
            // Row 0 left over.
            x[0] = x[0] * id[0] - rows[1][2] * u - rows[2][1] * s - rows[3][0] * t;
        }
    }
}

impl PairSolve {
    /// Solves `A x = b` in place row by row (the recurrence of [`BandLdlt::solve_in_place`] with
    /// `D⁻¹` folded into the backward sweep as a multiplication): the reference that
    /// [`Self::solve_many`] reproduces bit for bit (used by the unit tests).
    #[cfg(test)]
    pub(crate) fn solve_rows(&self, x: &mut [f64]) {
        let (a, _) = x.as_chunks_mut::<1>();
        self.solve_interleaved::<1>(a);
    }

    /// Solves `A X = B` in place for `B` right-hand sides stored row-interleaved (`x[i][j]` is
    /// entry `i` of right-hand side `j`), each column by exactly the operations of
    /// [`Self::solve_rows`]; the interleaving turns the latency-bound recurrence of one solve
    /// into `B` independent chains that overlap.
    pub(crate) fn solve_interleaved<const B: usize>(&self, x: &mut [[f64; B]]) {
        let rows = &self.f.rows;
        let n = rows.len();
        debug_assert_eq!(x.len(), n);
        if n < 8 {
            let mut col = std::vec![0.0; n];
            for j in 0..B {
                for (c, xi) in col.iter_mut().zip(x.iter()) {
                    *c = xi[j];
                }
                self.f.solve_small(&mut col);
                for (c, xi) in col.iter().zip(x.iter_mut()) {
                    xi[j] = *c;
                }
            }
            return;
        }
        for i in 1..3 {
            let mut s = x[i];
            for d in 1..=i {
                for j in 0..B {
                    s[j] -= rows[i][3 - d] * x[i - d][j];
                }
            }
            x[i] = s;
        }
        let (mut a, mut b, mut c) = (x[0], x[1], x[2]);
        for i in 3..n {
            let r = &rows[i];
            let mut v = x[i];
            for j in 0..B {
                v[j] = v[j] - r[0] * a[j] - r[1] * b[j] - r[2] * c[j];
            }
            x[i] = v;
            a = b;
            b = c;
            c = v;
        }
        let id = &self.inv_d;
        let mut t = x[n - 1];
        for tj in t.iter_mut() {
            *tj *= id[n - 1];
        }
        x[n - 1] = t;
        let mut s = x[n - 2];
        for j in 0..B {
            s[j] = s[j] * id[n - 2] - rows[n - 1][2] * t[j];
        }
        x[n - 2] = s;
        let mut u = x[n - 3];
        for j in 0..B {
            u[j] = u[j] * id[n - 3] - (rows[n - 2][2] * s[j] + rows[n - 1][1] * t[j]);
        }
        x[n - 3] = u;
        for i in (0..n - 3).rev() {
            let mut v = x[i];
            for j in 0..B {
                v[j] = v[j] * id[i]
                    - rows[i + 1][2] * u[j]
                    - rows[i + 2][1] * s[j]
                    - rows[i + 3][0] * t[j];
            }
            x[i] = v;
            t = s;
            s = u;
            u = v;
        }
    }

    /// [`Self::solve_rows`] for several vectors at once (each result identical to its single
    /// solve), interleaved in groups of up to eight; `scratch` is reused between calls.
    pub(crate) fn solve_many(&self, xs: &mut [&mut [f64]], scratch: &mut Vec<f64>) {
        fn group<const B: usize>(f: &PairSolve, xs: &mut [&mut [f64]], scratch: &mut Vec<f64>) {
            let n = f.inv_d.len();
            scratch.clear();
            scratch.resize(n * B, 0.0);
            let (blocks, _) = scratch.as_chunks_mut::<B>();
            for (i, row) in blocks.iter_mut().enumerate() {
                for j in 0..B {
                    row[j] = xs[j][i];
                }
            }
            f.solve_interleaved(blocks);
            for (i, row) in blocks.iter().enumerate() {
                for j in 0..B {
                    xs[j][i] = row[j];
                }
            }
        }
        // One group for up to eight vectors: the recurrence's latency per row is the same for
        // one chain or eight, so a single group of all of them is fastest.
        let mut rest = xs;
        while !rest.is_empty() {
            let take = rest.len().min(8);
            let (now, later) = rest.split_at_mut(take);
            match take {
                1 => group::<1>(self, now, scratch),
                2 => group::<2>(self, now, scratch),
                3 => group::<3>(self, now, scratch),
                4 => group::<4>(self, now, scratch),
                5 => group::<5>(self, now, scratch),
                6 => group::<6>(self, now, scratch),
                7 => group::<7>(self, now, scratch),
                _ => group::<8>(self, now, scratch),
            }
            rest = later;
        }
    }
}
