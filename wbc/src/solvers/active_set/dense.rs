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
    // Right-looking column Cholesky: each column update is a contiguous axpy (on slices:
    // nalgebra's column views would copy element by element).
    let data = a.as_mut_slice();
    for j in 0..n {
        let d = data[j * n + j];
        if d <= floor || !d.is_finite() {
            return false;
        }
        let ljj = d.sqrt();
        data[j * n + j] = ljj;
        let inv = 1.0 / ljj;
        for v in &mut data[j * n + j + 1..(j + 1) * n] {
            *v *= inv;
        }
        // Columns k > j lie after column j: split there to borrow both.
        let (left, right) = data.split_at_mut((j + 1) * n);
        let col_j = &left[j * n..];
        for k in j + 1..n {
            let lkj = col_j[k];
            if lkj == 0.0 {
                continue;
            }
            let dst = &mut right[(k - j - 1) * n + k..(k - j) * n];
            axpy_slice(-lkj, &col_j[k..], dst);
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
            axpy_slice(-bj, &col.as_slice()[j + 1..], &mut b[j + 1..n]);
        }
    }
}

/// `G[..c, ..c] = XᵀX` for the first `c` columns of `x`, in 4x4 register blocks: each pass
/// over the rows feeds 16 accumulators from 8 loads, instead of 2 loads per product for
/// separate dot products (gemm from matrixmultiply would allocate packing buffers).
pub fn gram_matrix(x: &DMatrix<f64>, c: usize, g: &mut DMatrix<f64>) {
    let n = x.nrows();
    let data = x.as_slice();
    let col = |j: usize| &data[j * n..(j + 1) * n];
    let mut jb = 0;
    while jb < c {
        let jw = 4.min(c - jb);
        let mut ib = jb;
        while ib < c {
            let iw = 4.min(c - ib);
            let mut acc = [[0.0_f64; 4]; 4];
            if iw == 4 && jw == 4 {
                let (a0, a1, a2, a3) = (col(ib), col(ib + 1), col(ib + 2), col(ib + 3));
                let (b0, b1, b2, b3) = (col(jb), col(jb + 1), col(jb + 2), col(jb + 3));
                for k in 0..n {
                    let a = [a0[k], a1[k], a2[k], a3[k]];
                    let b = [b0[k], b1[k], b2[k], b3[k]];
                    for (r, ar) in acc.iter_mut().zip(a) {
                        for (s, bs) in r.iter_mut().zip(b) {
                            *s += ar * bs;
                        }
                    }
                }
            } else {
                for (r, row) in acc.iter_mut().enumerate().take(iw) {
                    for (s, v) in row.iter_mut().enumerate().take(jw) {
                        *v = dot(col(ib + r), col(jb + s));
                    }
                }
            }
            for r in 0..iw {
                for s in 0..jw {
                    g[(ib + r, jb + s)] = acc[r][s];
                    g[(jb + s, ib + r)] = acc[r][s];
                }
            }
            ib += 4;
        }
        jb += 4;
    }
}

/// Solve `Lᵀ x = b` in place (`L` lower triangular, non-unit).
pub fn backward_solve_transposed(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    for j in (0..n).rev() {
        let col = l.column(j);
        let col = col.as_slice();
        let s = b[j] - dot(&col[j + 1..], &b.as_slice()[j + 1..n]);
        b[j] = s / col[j];
    }
}

/// Dot product of two equal-length slices: four independent accumulators so that LLVM
/// vectorises it without reassociating one long sum.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0_f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `y += alpha * x` on equal-length slices.
#[inline]
pub fn axpy_slice(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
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
    fn gram_matrix_matches_the_product() {
        for c in [0, 1, 3, 4, 7, 9] {
            let x = DMatrix::from_fn(11, 10, |i, k| (((i * 7 + k * 13) % 17) as f64 - 8.0) / 9.0);
            let mut g = DMatrix::zeros(10, 10);
            gram_matrix(&x, c, &mut g);
            let xc = x.columns(0, c);
            let want = xc.transpose() * xc;
            assert!((g.view((0, 0), (c, c)) - want).amax() < 1e-12);
        }
    }

    #[test]
    fn cholesky_reports_a_singular_matrix() {
        let mut h = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(!cholesky_in_place(&mut h, 0.0, 1e-12));
    }
}
