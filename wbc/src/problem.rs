//! Problem pieces shared by the constraints that write them and the solvers that read them.

use nalgebra::{DMatrix, DVector};

/// `‖y₁..ₖ‖ ≤ μ·y₀` on the affine map `y = F x + f` (`F` is `(k+1) x n`; row 0 is `y₀`).
#[derive(Clone, Debug)]
pub struct SecondOrderCone {
    /// Map from the variables, `(k+1) x n`.
    pub f: DMatrix<f64>,
    /// Offset, length `k+1`.
    pub f0: DVector<f64>,
    /// Aperture `μ > 0` (a friction coefficient for friction cones).
    pub mu: f64,
}
