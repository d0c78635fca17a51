//! Centre of pressure of a surface contact inside a rectangle of the sole.

use super::local_wrench_rows::{LocalRow, LocalWrenchRows};
use crate::checks::check_finite;
use crate::contact::ContactPoint;
use crate::error::WbcError;

/// The rectangle `[x_min, x_max] × [y_min, y_max]` (contact frame axes, relative to the
/// contact point) that holds the centre of pressure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rectangle {
    /// Lower x.
    pub x_min: f64,
    /// Upper x.
    pub x_max: f64,
    /// Lower y.
    pub y_min: f64,
    /// Upper y.
    pub y_max: f64,
}

impl Rectangle {
    /// The rectangle `[−x, x] × [−y, y]` of half-sizes `x`, `y` centred on the contact point.
    pub fn centred(x: f64, y: f64) -> Self {
        Self {
            x_min: -x,
            x_max: x,
            y_min: -y,
            y_max: y,
        }
    }

    fn check(&self) -> Result<(), WbcError> {
        for (axis, lo, hi) in [("x", self.x_min, self.x_max), ("y", self.y_min, self.y_max)] {
            let what = format!("CoP rectangle [{axis}_min, {axis}_max]");
            check_finite(&what, &[lo, hi])?;
            if lo > hi {
                return Err(WbcError::InvertedLimits {
                    what,
                    kind: "limit",
                    lower: lo,
                    upper: hi,
                    at: format!("axis {axis}"),
                });
            }
            // An empty interval would leave no admissible centre of pressure: refuse it
            // here rather than as an infeasible QP.
            if lo == hi {
                return Err(WbcError::InvalidParameter {
                    what: format!("{what} width {axis}_max - {axis}_min ({axis}_min = {lo})"),
                    value: hi - lo,
                    requirement: "> 0",
                });
            }
        }
        Ok(())
    }
}

/// `x_min ≤ −τ_y / f_z ≤ x_max`, `y_min ≤ τ_x / f_z ≤ y_max` in the contact frame (the centre
/// of pressure of the surface contact's wrench inside the rectangle; `f_z ≥ 0` follows): the
/// four rows `x_min f_z + τ_y ≤ 0`, `−x_max f_z − τ_y ≤ 0`, `y_min f_z − τ_x ≤ 0`,
/// `−y_max f_z + τ_x ≤ 0` on the local wrench ([`LocalWrenchRows`]).
pub struct CoP;

impl CoP {
    /// The kernel on the wrench of the surface contact `point` (variable `[f; τ]`, world axes).
    pub fn kernel(point: ContactPoint, rectangle: Rectangle) -> Result<LocalWrenchRows, WbcError> {
        rectangle.check()?;
        LocalWrenchRows::new("CoP", point, Self::rows(&rectangle))
    }

    /// Move the rectangle of a CoP kernel.
    pub fn set_rectangle(
        kernel: &mut LocalWrenchRows,
        rectangle: Rectangle,
    ) -> Result<(), WbcError> {
        rectangle.check()?;
        kernel.set_coefficients(Self::rows(&rectangle));
        Ok(())
    }

    fn rows(r: &Rectangle) -> Vec<LocalRow> {
        vec![
            [0.0, 0.0, r.x_min, 0.0, 1.0, 0.0],
            [0.0, 0.0, -r.x_max, 0.0, -1.0, 0.0],
            [0.0, 0.0, r.y_min, -1.0, 0.0, 0.0],
            [0.0, 0.0, -r.y_max, 1.0, 0.0, 0.0],
        ]
    }
}
