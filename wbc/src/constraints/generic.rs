//! Constraints with constant rows set by the user: general rows `l ≤ C_y y ≤ u`
//! ([`GenericConstraint`]) and bounds `l ≤ y ≤ u` ([`Bounds`]).

use nalgebra::{DMatrix, DVector};

use super::{ConstraintKernel, ConstraintRows};
use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{Data, Model};

/// Check `l ≤ u` entry-wise, no NaN, sizes `rows`.
fn check_interval(
    what: &str,
    l: &DVector<f64>,
    u: &DVector<f64>,
    rows: usize,
) -> Result<(), WbcError> {
    if l.len() != rows || u.len() != rows {
        return Err(WbcError::Dimension {
            what: format!("{what} bounds"),
            got: format!("{}, {}", l.len(), u.len()),
            expected: rows.to_string(),
        });
    }
    for (i, (lo, hi)) in l.iter().zip(u.iter()).enumerate() {
        if lo.is_nan() || hi.is_nan() {
            return Err(WbcError::NotFinite {
                what: format!("{what} bounds"),
                index: i,
                value: f64::NAN,
            });
        }
        if lo > hi {
            return Err(WbcError::InvertedLimits {
                what: what.into(),
                kind: "bound",
                lower: *lo,
                upper: *hi,
                at: format!("row {i}"),
            });
        }
    }
    Ok(())
}

/// Constant rows `l ≤ C_y y ≤ u`.
#[derive(Clone, Debug)]
pub struct GenericConstraint {
    c: DMatrix<f64>,
    l: DVector<f64>,
    u: DVector<f64>,
}

impl GenericConstraint {
    /// `l ≤ C y ≤ u`; errors on mismatched sizes, NaN, inf in `C`, or `l > u`.
    pub fn new(c: DMatrix<f64>, l: DVector<f64>, u: DVector<f64>) -> Result<Self, WbcError> {
        check_finite("GenericConstraint C", c.as_slice())?;
        check_interval("GenericConstraint", &l, &u, c.nrows())?;
        Ok(Self { c, l, u })
    }

    /// Replace the bounds (same sizes).
    pub fn set_bounds(&mut self, l: &DVector<f64>, u: &DVector<f64>) -> Result<(), WbcError> {
        check_interval("GenericConstraint", l, u, self.c.nrows())?;
        self.l.copy_from(l);
        self.u.copy_from(u);
        Ok(())
    }
}

impl ConstraintKernel for GenericConstraint {
    fn kind(&self) -> &'static str {
        "GenericConstraint"
    }

    fn rows(&self) -> usize {
        self.c.nrows()
    }

    fn variable_size(&self) -> usize {
        self.c.ncols()
    }

    fn compute(
        &mut self,
        _: &Model,
        _: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        rows.c.copy_from(&self.c);
        rows.l.copy_from(&self.l);
        rows.u.copy_from(&self.u);
        Ok(())
    }
}

/// Constant bounds `l ≤ y ≤ u`.
#[derive(Clone, Debug)]
pub struct Bounds {
    l: DVector<f64>,
    u: DVector<f64>,
}

impl Bounds {
    /// `l ≤ y ≤ u`; errors on mismatched sizes, NaN or `l > u`.
    pub fn new(l: DVector<f64>, u: DVector<f64>) -> Result<Self, WbcError> {
        check_interval("Bounds", &l, &u, l.len())?;
        Ok(Self { l, u })
    }

    /// Replace the bounds (same sizes).
    pub fn set_bounds(&mut self, l: &DVector<f64>, u: &DVector<f64>) -> Result<(), WbcError> {
        check_interval("Bounds", l, u, self.l.len())?;
        self.l.copy_from(l);
        self.u.copy_from(u);
        Ok(())
    }
}

impl ConstraintKernel for Bounds {
    fn kind(&self) -> &'static str {
        "Bounds"
    }

    fn rows(&self) -> usize {
        self.l.len()
    }

    fn variable_size(&self) -> usize {
        self.l.len()
    }

    fn is_bound(&self) -> bool {
        true
    }

    fn compute(
        &mut self,
        _: &Model,
        _: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        rows.l.copy_from(&self.l);
        rows.u.copy_from(&self.u);
        Ok(())
    }
}
