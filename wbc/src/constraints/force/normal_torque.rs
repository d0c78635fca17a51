//! The moment about the normal that a rectangular surface contact can transmit.

use super::local_wrench_rows::{LocalRow, LocalWrenchRows};
use crate::checks::check_parameter;
use crate::contact::ContactPoint;
use crate::error::WbcError;

/// `τ_min ≤ τ_z ≤ τ_max` for a rectangle of half-sizes `X`, `Y` centred on the contact point
/// with friction coefficient `μ` (contact frame axes; Caron, Pham, Nakamura, "Stability of
/// surface contacts for humanoid robots", ICRA 2015):
///
/// ```text
/// τ_min = −μ(X+Y) f_z + |Y f_x − μ τ_x| + |X f_y − μ τ_y|
/// τ_max = +μ(X+Y) f_z − |Y f_x + μ τ_x| − |X f_y + μ τ_y|
/// ```
///
/// Each bound is four rows (one per sign of the two absolute values), eight rows in all on
/// the local wrench ([`LocalWrenchRows`]). Every wrench that four corner forces inside their
/// friction cones produce satisfies them.
pub struct NormalTorque;

impl NormalTorque {
    /// The kernel on the wrench of the surface contact `point` (variable `[f; τ]`, world axes),
    /// half-sizes `x`, `y` (> 0) and friction coefficient `mu` (> 0).
    pub fn kernel(
        point: ContactPoint,
        x: f64,
        y: f64,
        mu: f64,
    ) -> Result<LocalWrenchRows, WbcError> {
        LocalWrenchRows::new("NormalTorque", point, Self::rows(x, y, mu)?)
    }

    /// Change the half-sizes and friction coefficient of a NormalTorque kernel.
    pub fn set_parameters(
        kernel: &mut LocalWrenchRows,
        x: f64,
        y: f64,
        mu: f64,
    ) -> Result<(), WbcError> {
        kernel.set_coefficients(Self::rows(x, y, mu)?);
        Ok(())
    }

    fn rows(x: f64, y: f64, mu: f64) -> Result<Vec<LocalRow>, WbcError> {
        check_parameter("NormalTorque half-length X", x, false)?;
        check_parameter("NormalTorque half-width Y", y, false)?;
        check_parameter("NormalTorque friction coefficient mu", mu, false)?;
        let mut rows = Vec::with_capacity(8);
        for s1 in [1.0, -1.0] {
            for s2 in [1.0, -1.0] {
                let fz = -mu * (x + y);
                // −τ_z − μ(X+Y) f_z + s1 (Y f_x − μ τ_x) + s2 (X f_y − μ τ_y) ≤ 0
                rows.push([s1 * y, s2 * x, fz, -s1 * mu, -s2 * mu, -1.0]);
                // τ_z − μ(X+Y) f_z + s1 (Y f_x + μ τ_x) + s2 (X f_y + μ τ_y) ≤ 0
                rows.push([s1 * y, s2 * x, fz, s1 * mu, s2 * mu, 1.0]);
            }
        }
        Ok(rows)
    }
}
