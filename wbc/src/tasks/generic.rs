//! A task with constant rows `A_y y ≈ b_y`, set by the user (OpenSoT's `GenericTask`).
//!
//! `b_y` is used as given (`lambda` does not scale it): it is a plain least-squares objective,
//! e.g. to minimise a variable (`A_y = I`, `b_y = 0`) or to test the algebra.

use nalgebra::{DMatrix, DVector};

use super::{Law, TaskKernel};
use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{Data, Model};

/// Constant rows `A_y`, `b_y` and linear term `c_y`.
#[derive(Clone, Debug)]
pub struct GenericTask {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DVector<f64>,
}

impl GenericTask {
    /// `‖A y − b‖²`; errors on mismatched sizes or NaN/inf.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>) -> Result<Self, WbcError> {
        let c = DVector::zeros(a.ncols());
        let mut task = Self {
            a: DMatrix::zeros(a.nrows(), a.ncols()),
            b: DVector::zeros(a.nrows()),
            c,
        };
        task.set_a_b(&a, &b)?;
        Ok(task)
    }

    /// Replace `A_y` and `b_y` (same sizes as before).
    pub fn set_a_b(&mut self, a: &DMatrix<f64>, b: &DVector<f64>) -> Result<(), WbcError> {
        if a.shape() != self.a.shape() || b.len() != self.a.nrows() {
            return Err(WbcError::Dimension {
                what: "GenericTask A, b".into(),
                got: format!("{}x{}, {}", a.nrows(), a.ncols(), b.len()),
                expected: format!("{}x{}, {}", self.a.nrows(), self.a.ncols(), self.a.nrows()),
            });
        }
        check_finite("GenericTask A", a.as_slice())?;
        check_finite("GenericTask b", b.as_slice())?;
        self.a.copy_from(a);
        self.b.copy_from(b);
        Ok(())
    }

    /// Set the linear term `c_y`.
    pub fn set_c(&mut self, c: &DVector<f64>) -> Result<(), WbcError> {
        if c.len() != self.c.len() {
            return Err(WbcError::Dimension {
                what: "GenericTask c".into(),
                got: c.len().to_string(),
                expected: self.c.len().to_string(),
            });
        }
        check_finite("GenericTask c", c.as_slice())?;
        self.c.copy_from(c);
        Ok(())
    }
}

impl TaskKernel for GenericTask {
    fn kind(&self) -> &'static str {
        "GenericTask"
    }

    fn rows(&self) -> usize {
        self.a.nrows()
    }

    fn variable_size(&self) -> usize {
        self.a.ncols()
    }

    fn compute_error(
        &mut self,
        _model: &Model,
        _data: &mut Data,
        error: &mut DVector<f64>,
    ) -> Result<(), WbcError> {
        error.copy_from(&self.b);
        Ok(())
    }

    fn compute_jacobian(
        &mut self,
        _model: &Model,
        _data: &mut Data,
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), WbcError> {
        jacobian.copy_from(&self.a);
        Ok(())
    }

    fn law(&mut self, _model: &Model, _data: &mut Data) -> Result<Law<'_>, WbcError> {
        Ok(Law::Exact)
    }

    fn compute_linear(&mut self, c: &mut DVector<f64>) {
        c.copy_from(&self.c);
    }
}
