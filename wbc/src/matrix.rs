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
