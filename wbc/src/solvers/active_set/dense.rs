//! Small allocation-free dense kernels on column-major nalgebra storage: an in-place Cholesky
//! factorisation and the two triangular solves the dual active-set method needs.

use nalgebra::{DMatrix, DVector};

/// Overwrite the lower triangle of `a` with `L` such that `sym(a) = L Lᵀ`, where `sym(a)` is
/// built from the lower triangle of `a` plus `shift` on the diagonal.
///
/// `inv_diag` receives `1 / L_jj` (the triangular solves multiply by it: a division on their
/// critical path costs several multiplications).
///
/// Returns `false` (leaving `a` garbage) when a pivot falls below `rel_tol · max diag`: the
/// matrix is then treated as semidefinite by the caller.
pub fn cholesky_in_place(
    a: &mut DMatrix<f64>,
    shift: f64,
    rel_tol: f64,
    inv_diag: &mut [f64],
) -> bool {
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
        inv_diag[j] = inv;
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

/// Solve `L y = b` in place (`L` lower triangular, non-unit, `inv_diag` its inverse
/// diagonal), starting at row `first` (entries of `b` above `first` must be zero, as for a
/// unit vector `e_first`).
pub fn forward_solve(l: &DMatrix<f64>, inv_diag: &[f64], b: &mut [f64], first: usize) {
    let n = l.nrows();
    for j in first..n {
        let bj = b[j] * inv_diag[j];
        b[j] = bj;
        if bj != 0.0 {
            let col = l.column(j);
            axpy_slice(-bj, &col.as_slice()[j + 1..], &mut b[j + 1..n]);
        }
    }
}

/// [`forward_solve`] of the first `c` columns of `b` (`n` rows each), four at a time: each
/// entry of `L` loaded once serves four right-hand sides (the operations on each column are
/// those of `forward_solve`, in the same order).
pub fn forward_solve_columns(l: &DMatrix<f64>, inv_diag: &[f64], b: &mut DMatrix<f64>, c: usize) {
    let n = l.nrows();
    let ld = l.as_slice();
    let data = &mut b.as_mut_slice()[..c * n];
    let mut blocks = data.chunks_exact_mut(4 * n);
    for block in &mut blocks {
        let (c0, rest) = block.split_at_mut(n);
        let (c1, rest) = rest.split_at_mut(n);
        let (c2, c3) = rest.split_at_mut(n);
        for j in 0..n {
            let inv = inv_diag[j];
            let y = [c0[j] * inv, c1[j] * inv, c2[j] * inv, c3[j] * inv];
            c0[j] = y[0];
            c1[j] = y[1];
            c2[j] = y[2];
            c3[j] = y[3];
            if y == [0.0; 4] {
                continue;
            }
            let col = &ld[j * n + j + 1..(j + 1) * n];
            let rows = c0[j + 1..]
                .iter_mut()
                .zip(c1[j + 1..].iter_mut())
                .zip(c2[j + 1..].iter_mut())
                .zip(c3[j + 1..].iter_mut())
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
        forward_solve(l, inv_diag, col, 0);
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

/// Solve `Lᵀ x = b` in place (`L` lower triangular, non-unit, `inv_diag` its inverse
/// diagonal).
pub fn backward_solve_transposed(l: &DMatrix<f64>, inv_diag: &[f64], b: &mut DVector<f64>) {
    let n = l.nrows();
    for j in (0..n).rev() {
        let col = l.column(j);
        let col = col.as_slice();
        let s = b[j] - dot(&col[j + 1..], &b.as_slice()[j + 1..n]);
        b[j] = s * inv_diag[j];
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
        let mut inv = [0.0; 4];
        assert!(cholesky_in_place(&mut l, 0.0, 1e-14, &mut inv));
        let b = DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0]);
        let mut x = b.clone();
        forward_solve(&l, &inv, x.as_mut_slice(), 0);
        backward_solve_transposed(&l, &inv, &mut x);
        assert!((&h * &x - &b).amax() < 1e-12);
    }

    #[test]
    fn forward_solve_columns_equals_one_column_at_a_time() {
        let j = DMatrix::from_fn(9, 7, |i, k| ((i * 7 + k * 3) % 5) as f64 - 1.5);
        let mut l = j.transpose() * &j + DMatrix::identity(7, 7);
        let mut inv = [0.0; 7];
        assert!(cholesky_in_place(&mut l, 0.0, 1e-14, &mut inv));
        for c in [0, 1, 4, 6, 8] {
            let mut b = DMatrix::from_fn(7, 8, |i, k| ((i * 5 + k * 11) % 7) as f64 - 3.0);
            b[(0, 1)] = 0.0;
            let mut want = b.clone();
            for k in 0..c {
                forward_solve(&l, &inv, want.column_mut(k).as_mut_slice(), 0);
            }
            forward_solve_columns(&l, &inv, &mut b, c);
            assert_eq!(b, want, "c = {c}");
        }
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
        assert!(!cholesky_in_place(&mut h, 0.0, 1e-12, &mut [0.0; 2]));
    }
}
