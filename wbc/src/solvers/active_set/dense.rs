//! The Gram matrix of a set of columns of column-major nalgebra storage, allocation-free (the
//! slice kernels it uses, `dot` and `axpy_slice`, are in `crate::matrix`, shared with iHQP).

use nalgebra::DMatrix;

use crate::matrix::dot;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
