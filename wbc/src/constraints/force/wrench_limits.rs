//! Limits on a contact's normal force, and zero wrench for a contact that is switched off.

use nalgebra::{Unit, Vector3};

use super::{force_kind, unit_normal};
use crate::checks::check_parameter;
use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};

/// `f_min ≤ n·f ≤ f_max` on the force part `f` (first three entries) of a contact variable
/// (a force or a wrench, world axes), `n` the unit normal; a *released* contact (switched off)
/// has `y = 0` instead.
///
/// One row per entry of the variable, so that the row count does not change when the contact
/// is switched: while active, row 0 is the normal force and the others are inert; released,
/// every row is `yᵢ = 0`.
pub struct WrenchLimits {
    dim: usize,
    normal: Unit<Vector3<f64>>,
    f_min: f64,
    f_max: f64,
    released: bool,
}

impl WrenchLimits {
    /// Limits on a variable of `dim` entries (3 or 6) about `normal`, with
    /// `0 ≤ f_min ≤ f_max` (`f_max` may be `+inf`).
    pub fn new(
        dim: usize,
        normal: &Vector3<f64>,
        f_min: f64,
        f_max: f64,
    ) -> Result<Self, WbcError> {
        force_kind("WrenchLimits", dim)?;
        let mut limits = Self {
            dim,
            normal: unit_normal("WrenchLimits normal", normal)?,
            f_min: 0.0,
            f_max: f64::INFINITY,
            released: false,
        };
        limits.set_limits(f_min, f_max)?;
        Ok(limits)
    }

    /// Set the normal-force limits (`0 ≤ f_min ≤ f_max`, `f_min` finite).
    pub fn set_limits(&mut self, f_min: f64, f_max: f64) -> Result<(), WbcError> {
        check_parameter("WrenchLimits f_min", f_min, true)?;
        // f_max = +inf (no upper limit) is allowed, hence no finiteness check; NaN is not.
        if f_max.is_nan() {
            return Err(WbcError::InvalidParameter {
                what: "WrenchLimits f_max".into(),
                value: f_max,
                requirement: ">= f_min (+inf allowed, NaN not)",
            });
        }
        if f_min > f_max {
            return Err(WbcError::InvertedLimits {
                what: "WrenchLimits normal force [f_min, f_max]".into(),
                kind: "limit",
                lower: f_min,
                upper: f_max,
                at: "the contact normal".into(),
            });
        }
        self.f_min = f_min;
        self.f_max = f_max;
        Ok(())
    }

    /// Switch the contact off (`true`: zero wrench) or on again (`false`).
    pub fn set_released(&mut self, released: bool) {
        self.released = released;
    }

    /// Whether the contact is switched off.
    pub fn is_released(&self) -> bool {
        self.released
    }

    /// `(f_min, f_max)`.
    pub fn limits(&self) -> (f64, f64) {
        (self.f_min, self.f_max)
    }

    /// Set the normal (world axes, non-zero; normalised here).
    pub fn set_normal(&mut self, normal: &Vector3<f64>) -> Result<(), WbcError> {
        self.normal = unit_normal("WrenchLimits normal", normal)?;
        Ok(())
    }
}

impl ConstraintKernel for WrenchLimits {
    fn kind(&self) -> &'static str {
        "WrenchLimits"
    }

    fn rows(&self) -> usize {
        self.dim
    }

    fn variable_size(&self) -> usize {
        self.dim
    }

    fn compute(
        &mut self,
        _model: &Model,
        _data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        rows.c.fill(0.0);
        if self.released {
            rows.c.fill_with_identity();
            rows.l.fill(0.0);
            rows.u.fill(0.0);
            return Ok(());
        }
        for k in 0..3 {
            rows.c[(0, k)] = self.normal[k];
        }
        rows.l.fill(f64::NEG_INFINITY);
        rows.u.fill(f64::INFINITY);
        rows.l[0] = self.f_min;
        rows.u[0] = self.f_max;
        Ok(())
    }
}
