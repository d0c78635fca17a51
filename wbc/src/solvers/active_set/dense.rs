//! Small allocation-free dense kernels on column-major nalgebra storage: an in-place Cholesky
//! factorisation and the two triangular solves the dual active-set method needs.

use nalgebra::{DMatrix, DVector};

/// Overwrite the lower triangle of `a` with `L` such that `sym(a) = L Lᵀ`, where `sym(a)` is
/// built from the lower triangle of `a` plus `shift` on the diagonal.
///
/// Returns `false` (leaving `a` garbage) when a pivot falls below `rel_tol · max diag`: the
/// matrix is then treated as semidefinite by the caller.
pub fn cholesky_in_place(a: &mut DMatrix<f64>, shift: f64, rel_tol: f64) -> bool {
    let n = a.nrows();
    let mut max_diag = 0.0_f64;
    for j in 0..n {
        a[(j, j)] += shift;
        max_diag = max_diag.max(a[(j, j)].abs());
    }
    let floor = rel_tol * max_diag.max(f64::MIN_POSITIVE);
    // Right-looking column Cholesky: each column update is a contiguous axpy.
    for j in 0..n {
        let d = a[(j, j)];
        if d <= floor || !d.is_finite() {
            return false;
        }
        let ljj = d.sqrt();
        a[(j, j)] = ljj;
        let inv = 1.0 / ljj;
        for i in j + 1..n {
            a[(i, j)] *= inv;
        }
        for k in j + 1..n {
            let lkj = a[(k, j)];
            if lkj == 0.0 {
                continue;
            }
            let (left, mut right) = a.columns_range_pair_mut(j, k);
            let src = left.rows_range(k..n);
            let mut dst = right.rows_range_mut(k..n);
            dst.axpy(-lkj, &src, 1.0);
        }
    }
    true
}

/// Solve `L y = b` in place (`L` lower triangular, non-unit), starting at row `first`
/// (entries of `b` above `first` must be zero, as for a unit vector `e_first`).
pub fn forward_solve(l: &DMatrix<f64>, b: &mut [f64], first: usize) {
    let n = l.nrows();
    for j in first..n {
        let bj = b[j] / l[(j, j)];
        b[j] = bj;
        if bj != 0.0 {
            let col = l.column(j);
            let col = col.as_slice();
            for i in j + 1..n {
                b[i] -= bj * col[i];
            }
        }
    }
}

/// Solve `Lᵀ x = b` in place (`L` lower triangular, non-unit).
pub fn backward_solve_transposed(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    for j in (0..n).rev() {
        let col = l.column(j);
        let col = col.as_slice();
        let mut s = b[j];
        for i in j + 1..n {
            s -= col[i] * b[i];
        }
        b[j] = s / col[j];
    }
}

/// Dot product of two equal-length slices (kept simple so that LLVM vectorises it).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_and_solves_invert_a_spd_matrix() {
        let j = DMatrix::from_fn(5, 4, |i, k| ((i * 7 + k * 3) % 5) as f64 - 1.5);
        let h = j.transpose() * &j + DMatrix::identity(4, 4);
        let mut l = h.clone();
        assert!(cholesky_in_place(&mut l, 0.0, 1e-14));
        let b = DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0]);
        let mut x = b.clone();
        forward_solve(&l, x.as_mut_slice(), 0);
        backward_solve_transposed(&l, &mut x);
        assert!((&h * &x - &b).amax() < 1e-12);
    }

    #[test]
    fn cholesky_reports_a_singular_matrix() {
        let mut h = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(!cholesky_in_place(&mut h, 0.0, 1e-12));
    }
}
