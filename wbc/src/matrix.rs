//! Small dense-matrix predicates shared by the tasks and the solvers.

use nalgebra::DMatrix;

/// Whether any entry of `values` is nonzero (NaN counts), without early exit so that it
/// vectorises.
pub(crate) fn any_nonzero(values: &[f64]) -> bool {
    values.iter().fold(false, |nz, &v| nz | (v != 0.0))
}

/// Whether the square matrix `w` is diagonal (a NaN off the diagonal counts as nonzero).
pub(crate) fn is_diagonal(w: &DMatrix<f64>) -> bool {
    w.as_slice()
        .chunks_exact(w.nrows().max(1))
        .enumerate()
        .all(|(j, col)| !any_nonzero(&col[..j]) && !any_nonzero(&col[j + 1..]))
}

/// Dot product of two equal-length slices: four independent accumulators so that LLVM
/// vectorises it without reassociating one long sum.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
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
pub(crate) fn axpy_slice(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Weights and gains take their diagonal fast paths only when nothing is off the diagonal.
    #[test]
    fn is_diagonal_sees_off_diagonal_entries() {
        let mut w = DMatrix::<f64>::identity(3, 3);
        assert!(is_diagonal(&w));
        assert!(is_diagonal(&DMatrix::zeros(0, 0)));
        w[(2, 0)] = 1e-300;
        assert!(!is_diagonal(&w));
        w[(2, 0)] = 0.0;
        w[(0, 1)] = f64::NAN;
        assert!(!is_diagonal(&w));
    }
}
