//! The Cholesky factor of the Hessian, stored with its column profile, and the triangular
//! solves the dual active-set method needs.
//!
//! A whole-body QP's Hessian is block structured: the contact forces (or wrenches) enter the
//! cost through their own small blocks (or only through the `ε‖x‖²` regularisation), never
//! coupled to the accelerations. Each column `j` of `L` has its nonzeros in rows
//! `j..=last[j]` (the *profile*, found as the factorisation goes), so the factorisation
//! and every solve skip the zero rows below it: for the G1 with two 6D wrenches (35 + 12
//! variables) the factorisation costs half of a dense one and each solve a third less.

use nalgebra::{DMatrix, DVector};

use crate::matrix::{axpy_slice, dot};

/// Columns per panel of the factorisation.
const PANEL: usize = 4;

/// Share of the largest diagonal entry added to a column's own diagonal entry in its pivot
/// test, so that a column whose entries are all negligible next to the rest of the matrix also
/// counts as dependent.
const WHOLE_MATRIX_SHARE: f64 = 1e-4;

/// `L` with `sym(H) = L Lᵀ` (lower triangle of `l`), `1 / L_jj`, and the profile of `L`.
#[derive(Clone, Debug)]
pub struct ProfileCholesky {
    l: DMatrix<f64>,
    inv_diag: Vec<f64>,
    /// The diagonal of the matrix being factored (before elimination), for the pivot tests.
    diag: Vec<f64>,
    /// Last nonzero row of column `j` of `L` (set by `factor`).
    last: Vec<usize>,
}

impl ProfileCholesky {
    /// Storage for an `n x n` factor.
    pub fn new(n: usize) -> Self {
        Self {
            l: DMatrix::zeros(n, n),
            inv_diag: vec![0.0; n],
            diag: vec![0.0; n],
            last: (0..n).collect(),
        }
    }

    /// Copy `(H + Hᵀ)/2` into the lower triangle; returns whether `H` is exactly symmetric.
    pub fn load_symmetric(&mut self, h: &DMatrix<f64>) -> bool {
        let n = self.l.nrows();
        let (hs, ls) = (h.as_slice(), self.l.as_mut_slice());
        let mut symmetric = true;
        for j in 0..n {
            // Column j below the diagonal (contiguous) and row j right of it (stride n).
            let col = &hs[j * n + j..(j + 1) * n];
            let out = &mut ls[j * n + j..(j + 1) * n];
            for (k, (o, &a)) in out.iter_mut().zip(col).enumerate() {
                let b = hs[(j + k) * n + j];
                symmetric &= a == b;
                *o = 0.5 * (a + b);
            }
        }
        symmetric
    }

    /// Factor the loaded matrix plus `shift` on the diagonal in place. Returns `false`
    /// (leaving the factor garbage) when a pivot falls below `rel_tol` times its column's
    /// diagonal entry plus [`WHOLE_MATRIX_SHARE`] of the largest one: the matrix is then
    /// treated as semidefinite by the caller. Judging a pivot against its own column finds
    /// columns that depend on the ones before it at any scale, and accepts a column that is
    /// merely small (force variables held only by a light regularisation next to a heavy task:
    /// a test against the largest entry alone would call that matrix semidefinite).
    ///
    /// Right-looking by panels of [`PANEL`] columns: a panel's columns are factored one by
    /// one, then every column after it is updated by the whole panel in one pass (at these
    /// sizes the loop and memory traffic per column pair, not the arithmetic, is the cost).
    /// A column is final when its turn comes; its last nonzero row, found from the bottom,
    /// bounds what it updates, and the entries below it stay exact zeros.
    pub fn factor(&mut self, shift: f64, rel_tol: f64) -> bool {
        let n = self.l.nrows();
        let mut max_diag = 0.0_f64;
        for j in 0..n {
            self.l[(j, j)] += shift;
            self.diag[j] = self.l[(j, j)].abs();
            max_diag = max_diag.max(self.diag[j]);
        }
        let global = WHOLE_MATRIX_SHARE * max_diag.max(f64::MIN_POSITIVE);
        let mut jb = 0;
        while jb < n {
            let width = PANEL.min(n - jb);
            let mut end = jb + width;
            for j in jb..jb + width {
                let floor = rel_tol * (self.diag[j] + global);
                if !self.factor_column(j, jb + width, floor) {
                    return false;
                }
                end = end.max(self.last[j] + 1);
            }
            // A narrower panel is the last one: nothing comes after it.
            if width == PANEL {
                self.update_by_panel(jb, end);
            }
            jb += width;
        }
        true
    }

    /// Finish column `j` (pivot check, profile, scaling) and apply it to the columns of its
    /// panel after it (those before `panel_end`).
    fn factor_column(&mut self, j: usize, panel_end: usize, floor: f64) -> bool {
        let n = self.l.nrows();
        let data = self.l.as_mut_slice();
        let d = data[j * n + j];
        if d <= floor || !d.is_finite() {
            return false;
        }
        let below = &data[j * n + j + 1..(j + 1) * n];
        let end = j + 1 + below.iter().rposition(|&v| v != 0.0).map_or(0, |i| i + 1);
        self.last[j] = end - 1;
        let ljj = d.sqrt();
        data[j * n + j] = ljj;
        let inv = 1.0 / ljj;
        self.inv_diag[j] = inv;
        for v in &mut data[j * n + j + 1..j * n + end] {
            *v *= inv;
        }
        // Columns k > j lie after column j: split there to borrow both.
        let (left, right) = data.split_at_mut((j + 1) * n);
        let col_j = &left[j * n..j * n + end];
        for k in j + 1..end.min(panel_end) {
            let lkj = col_j[k];
            if lkj != 0.0 {
                let dst = &mut right[(k - j - 1) * n + k..(k - j - 1) * n + end];
                axpy_slice(-lkj, &col_j[k..], dst);
            }
        }
        true
    }

    /// Update the columns `jb + PANEL..end` (rows up to `end`, the panel's reach) by the
    /// factored panel `jb..jb + PANEL`.
    fn update_by_panel(&mut self, jb: usize, end: usize) {
        let n = self.l.nrows();
        let (left, right) = self.l.as_mut_slice().split_at_mut((jb + PANEL) * n);
        let column = |t: usize| &left[(jb + t) * n..(jb + t) * n + end];
        let (p0, p1, p2, p3) = (column(0), column(1), column(2), column(3));
        for k in jb + PANEL..end {
            let c = [p0[k], p1[k], p2[k], p3[k]];
            if c == [0.0; PANEL] {
                continue;
            }
            let start = (k - jb - PANEL) * n;
            let rows = right[start + k..start + end]
                .iter_mut()
                .zip(&p0[k..])
                .zip(&p1[k..])
                .zip(&p2[k..])
                .zip(&p3[k..]);
            for ((((d, &a0), &a1), &a2), &a3) in rows {
                *d -= (c[0] * a0 + c[1] * a1) + (c[2] * a2 + c[3] * a3);
            }
        }
    }

    /// Solve `L y = b` in place, starting at row `first` (entries of `b` above `first` must
    /// be zero, as for a unit vector `e_first`).
    pub fn forward_solve(&self, b: &mut [f64], first: usize) {
        let n = self.l.nrows();
        let ld = self.l.as_slice();
        for j in first..n {
            let bj = b[j] * self.inv_diag[j];
            b[j] = bj;
            let end = self.last[j] + 1;
            if bj != 0.0 {
                axpy_slice(-bj, &ld[j * n + j + 1..j * n + end], &mut b[j + 1..end]);
            }
        }
    }

    /// [`ProfileCholesky::forward_solve`] of the first `c` columns of `b` (`n` rows each),
    /// four at a time: each entry of `L` loaded once serves four right-hand sides (the
    /// operations on each column are those of `forward_solve`, in the same order).
    pub fn forward_solve_columns(&self, b: &mut DMatrix<f64>, c: usize) {
        let n = self.l.nrows();
        if n == 0 {
            return; // nothing to solve (and no chunks of length 0)
        }
        let ld = self.l.as_slice();
        let data = &mut b.as_mut_slice()[..c * n];
        let mut blocks = data.chunks_exact_mut(4 * n);
        for block in &mut blocks {
            let (c0, rest) = block.split_at_mut(n);
            let (c1, rest) = rest.split_at_mut(n);
            let (c2, c3) = rest.split_at_mut(n);
            for j in 0..n {
                let inv = self.inv_diag[j];
                let y = [c0[j] * inv, c1[j] * inv, c2[j] * inv, c3[j] * inv];
                c0[j] = y[0];
                c1[j] = y[1];
                c2[j] = y[2];
                c3[j] = y[3];
                if y == [0.0; 4] {
                    continue;
                }
                let end = self.last[j] + 1;
                let col = &ld[j * n + j + 1..j * n + end];
                let rows = c0[j + 1..end]
                    .iter_mut()
                    .zip(c1[j + 1..end].iter_mut())
                    .zip(c2[j + 1..end].iter_mut())
                    .zip(c3[j + 1..end].iter_mut())
                    .zip(col);
                for ((((a0, a1), a2), a3), &lij) in rows {
                    *a0 += -y[0] * lij;
                    *a1 += -y[1] * lij;
                    *a2 += -y[2] * lij;
                    *a3 += -y[3] * lij;
                }
            }
        }
        for col in blocks.into_remainder().chunks_exact_mut(n) {
            self.forward_solve(col, 0);
        }
    }

    /// Solve `Lᵀ x = b` in place.
    pub fn backward_solve_transposed(&self, b: &mut DVector<f64>) {
        let n = self.l.nrows();
        let ld = self.l.as_slice();
        let b = b.as_mut_slice();
        for j in (0..n).rev() {
            let end = self.last[j] + 1;
            let s = b[j] - dot(&ld[j * n + j + 1..j * n + end], &b[j + 1..end]);
            b[j] = s * self.inv_diag[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric positive definite matrix with a dense leading block, a dense trailing
    /// block coupled to nothing, and a diagonal tail (the shape of a WBC Hessian).
    fn blocky() -> DMatrix<f64> {
        let n = 9;
        let j = DMatrix::from_fn(6, n, |i, k| {
            let inside = (k < 4 && i < 4) || ((4..6).contains(&k) && i >= 4);
            if inside {
                ((i * 7 + k * 3) % 5) as f64 - 1.5
            } else {
                0.0
            }
        });
        j.transpose() * &j + DMatrix::identity(n, n) * 1e-3
    }

    #[test]
    fn solves_invert_the_matrix_with_a_profile() {
        for h in [blocky(), {
            let j = DMatrix::from_fn(5, 4, |i, k| ((i * 7 + k * 3) % 5) as f64 - 1.5);
            j.transpose() * &j + DMatrix::identity(4, 4)
        }] {
            let n = h.nrows();
            let mut f = ProfileCholesky::new(n);
            assert!(f.load_symmetric(&h));
            assert!(f.factor(0.0, 1e-14));
            let b = DVector::from_fn(n, |i, _| i as f64 - 2.0);
            let mut x = b.clone();
            f.forward_solve(x.as_mut_slice(), 0);
            f.backward_solve_transposed(&mut x);
            assert!((&h * &x - &b).amax() < 1e-10, "{}", (&h * &x - &b).amax());
        }
    }

    #[test]
    fn pivots_are_judged_against_their_own_column() {
        // A heavy task block next to lightly regularised force variables (diagonal 2e-5, far
        // below 1e-10 of the largest entry) is positive definite and factors.
        let mut h = blocky() * 1e7;
        for j in 6..9 {
            h[(j, j)] = 2e-5;
        }
        let mut f = ProfileCholesky::new(9);
        f.load_symmetric(&h);
        assert!(f.factor(0.0, 1e-10));
        let b = DVector::from_fn(9, |i, _| i as f64 - 2.0);
        let mut x = b.clone();
        f.forward_solve(x.as_mut_slice(), 0);
        f.backward_solve_transposed(&mut x);
        assert!(
            (&h * &x - &b).amax() < 1e-9 * b.amax(),
            "{}",
            (&h * &x - &b).amax()
        );
        // A column that depends on the ones before it is refused, whatever its scale ...
        let j = DMatrix::from_fn(
            3,
            4,
            |i, k| if k == 3 { 2.0 } else { 0.0 } + ((i + 2 * k) % 3) as f64,
        );
        let mut g = j.transpose() * &j;
        g.column_mut(3).scale_mut(1e-3);
        g.row_mut(3).scale_mut(1e-3);
        let mut f = ProfileCholesky::new(4);
        f.load_symmetric(&g);
        assert!(!f.factor(0.0, 1e-10));
        // ... and so is a column negligible next to the whole matrix, or zero.
        let mut d = DMatrix::identity(3, 3);
        d[(2, 2)] = 1e-16;
        f = ProfileCholesky::new(3);
        f.load_symmetric(&d);
        assert!(!f.factor(0.0, 1e-10));
        d[(2, 2)] = 0.0;
        f.load_symmetric(&d);
        assert!(!f.factor(0.0, 1e-10));
    }

    #[test]
    fn the_factor_equals_a_dense_cholesky() {
        // An arrow pattern: column 0 couples to everything, so fill-in reaches every column.
        let mut h = blocky();
        for i in 1..h.nrows() {
            h[(i, 0)] = 0.1;
            h[(0, i)] = 0.1;
        }
        h += DMatrix::identity(h.nrows(), h.nrows()) * 0.5;
        h[(0, 0)] += 5.0;
        for m in [blocky(), h] {
            let mut f = ProfileCholesky::new(m.nrows());
            f.load_symmetric(&m);
            assert!(f.factor(0.0, 1e-14));
            let want = m.clone().cholesky().expect("positive definite").l();
            let got = f.l.lower_triangle();
            assert!((got - want).amax() < 1e-12);
        }
    }

    #[test]
    fn the_profile_of_a_blocky_hessian_skips_its_zero_rows() {
        let mut f = ProfileCholesky::new(9);
        f.load_symmetric(&blocky());
        assert!(f.factor(0.0, 1e-14));
        assert_eq!(f.last, vec![3, 3, 3, 3, 5, 5, 6, 7, 8]);
    }

    #[test]
    fn forward_solve_columns_equals_one_column_at_a_time() {
        let mut f = ProfileCholesky::new(9);
        f.load_symmetric(&blocky());
        assert!(f.factor(0.0, 1e-14));
        for c in [0, 1, 4, 6, 8] {
            let mut b = DMatrix::from_fn(9, 8, |i, k| ((i * 5 + k * 11) % 7) as f64 - 3.0);
            b[(0, 1)] = 0.0;
            let mut want = b.clone();
            for k in 0..c {
                f.forward_solve(want.column_mut(k).as_mut_slice(), 0);
            }
            f.forward_solve_columns(&mut b, c);
            assert_eq!(b, want, "c = {c}");
        }
    }

    #[test]
    fn a_singular_matrix_is_reported() {
        let h = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let mut f = ProfileCholesky::new(2);
        f.load_symmetric(&h);
        assert!(!f.factor(0.0, 1e-12));
    }

    #[test]
    fn an_asymmetric_matrix_is_symmetrised() {
        let h = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 0.0, 2.0]);
        let mut f = ProfileCholesky::new(2);
        assert!(!f.load_symmetric(&h));
        assert!(f.factor(0.0, 1e-12));
        let mut x = DVector::from_vec(vec![1.0, 1.0]);
        f.forward_solve(x.as_mut_slice(), 0);
        f.backward_solve_transposed(&mut x);
        let sym = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 2.0]);
        assert!((sym * x - DVector::from_vec(vec![1.0, 1.0])).amax() < 1e-14);
    }
}
