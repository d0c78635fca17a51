//! Rows `a·w_local ≤ 0` on a surface contact's wrench, written in the contact frame's axes.

use nalgebra::{Matrix3, Vector3};

use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::contact::{ContactKind, ContactPoint};
use crate::error::WbcError;
use crate::model::{Data, Model};

/// Coefficients of one row on the local wrench `[f_x, f_y, f_z, τ_x, τ_y, τ_z]`.
pub type LocalRow = [f64; 6];

/// The rows `aᵣ·[Rᵀ f; Rᵀ τ] ≤ 0` on a wrench `y = [f; τ]` (world axes, about the contact
/// point), `R` the contact frame's rotation at the current state: linear inequalities written
/// in the frame of the sole (z its normal). [`CoP`](super::CoP) and
/// [`NormalTorque`](super::NormalTorque) are such rows.
pub struct LocalWrenchRows {
    kind: &'static str,
    point: ContactPoint,
    coefficients: Vec<LocalRow>,
}

impl LocalWrenchRows {
    /// Rows `coefficients` of a constraint of kind `kind` on the surface contact `point`. An
    /// error unless the contact is a surface contact (a wrench).
    pub fn new(
        kind: &'static str,
        point: ContactPoint,
        coefficients: Vec<LocalRow>,
    ) -> Result<Self, WbcError> {
        if point.kind() != ContactKind::Surface {
            return Err(WbcError::ContactDimension {
                what: format!("the contact of {kind} (it needs a surface contact's wrench)"),
                got: point.dim(),
            });
        }
        Ok(Self {
            kind,
            point,
            coefficients,
        })
    }

    /// Replace the coefficients (same number of rows).
    pub(crate) fn set_coefficients(&mut self, coefficients: Vec<LocalRow>) {
        debug_assert_eq!(coefficients.len(), self.coefficients.len());
        self.coefficients = coefficients;
    }

    /// The contact.
    pub fn point(&self) -> &ContactPoint {
        &self.point
    }

    /// The local rows.
    pub fn coefficients(&self) -> &[LocalRow] {
        &self.coefficients
    }
}

/// `R a` for the three entries `a` of `row` starting at `from`.
fn rotate(r: &Matrix3<f64>, row: &LocalRow, from: usize) -> Vector3<f64> {
    r * Vector3::new(row[from], row[from + 1], row[from + 2])
}

impl ConstraintKernel for LocalWrenchRows {
    fn kind(&self) -> &'static str {
        self.kind
    }

    fn rows(&self) -> usize {
        self.coefficients.len()
    }

    fn variable_size(&self) -> usize {
        6
    }

    fn compute(
        &mut self,
        _model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        // aᵀ (Rᵀ f) = (R a)ᵀ f.
        let r = self.point.rotation(data);
        for (i, row) in self.coefficients.iter().enumerate() {
            let (af, at) = (rotate(&r, row, 0), rotate(&r, row, 3));
            for k in 0..3 {
                rows.c[(i, k)] = af[k];
                rows.c[(i, 3 + k)] = at[k];
            }
            rows.l[i] = f64::NEG_INFINITY;
            rows.u[i] = 0.0;
        }
        Ok(())
    }
}
