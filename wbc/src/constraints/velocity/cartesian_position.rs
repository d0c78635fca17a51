//! Keep a point of a frame inside a convex polytope of half-spaces.

use nalgebra::{DMatrix, DVector, Point3, Vector3};

use crate::checks::check_finite;
use crate::checks::check_positive;
use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{frame_jacobian_at, Data, FrameId, Model};

/// `n_iᵀ J_p qdot ≤ gain (d_i − n_iᵀ p) / dt` for every half-space `{p : n_iᵀ p ≤ d_i}`
/// (world axes), `p` the point at `offset` in the frame and `J_p` its linear Jacobian.
///
/// This is the velocity damper of the distance to each plane: after one step `p + dt ṗ`
/// the point is at most on the plane (`gain = 1`) or covers that fraction of the remaining
/// distance (`gain < 1`). A point outside a half-space is pulled back at the same rate. The
/// normals need not be unit (`d` scales with them). One row per half-space.
pub struct CartesianPosition {
    frame: FrameId,
    offset: Vector3<f64>,
    nv: usize,
    normals: DMatrix<f64>,
    d: DVector<f64>,
    dt: f64,
    gain: f64,
    jacobian: DMatrix<f64>,
}

impl CartesianPosition {
    /// The origin of `frame` inside `{p : A p ≤ d}`, `A` is `k x 3` (one normal per row, none
    /// zero), control period `dt > 0`, gain 1.
    pub fn new(
        model: &Model,
        frame: &str,
        a: &DMatrix<f64>,
        d: &DVector<f64>,
        dt: f64,
    ) -> Result<Self, WbcError> {
        let frame = model.frame_id(frame)?;
        check_positive("CartesianPosition dt", dt)?;
        check_half_spaces(a, d, a.nrows())?;
        Ok(Self {
            frame,
            offset: Vector3::zeros(),
            nv: model.nv(),
            normals: a.clone(),
            d: d.clone(),
            dt,
            gain: 1.0,
            jacobian: DMatrix::zeros(6, model.nv()),
        })
    }

    /// Constrain the point at `offset` (frame axes) of the frame instead of its origin.
    pub fn set_offset(&mut self, offset: &Vector3<f64>) -> Result<(), WbcError> {
        check_finite("CartesianPosition offset", offset.as_slice())?;
        self.offset = *offset;
        Ok(())
    }

    /// Replace the half-spaces (as many as before).
    pub fn set_half_spaces(&mut self, a: &DMatrix<f64>, d: &DVector<f64>) -> Result<(), WbcError> {
        check_half_spaces(a, d, self.d.len())?;
        self.normals.copy_from(a);
        self.d.copy_from(d);
        Ok(())
    }

    /// Set the gain (`0 < gain ≤ 1`).
    pub fn set_gain(&mut self, gain: f64) -> Result<(), WbcError> {
        if !(gain > 0.0 && gain <= 1.0) {
            return Err(WbcError::InvalidParameter {
                what: "CartesianPosition gain".into(),
                value: gain,
                requirement: "in (0, 1]",
            });
        }
        self.gain = gain;
        Ok(())
    }

    /// Set the control period (`> 0`).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), WbcError> {
        check_positive("CartesianPosition dt", dt)?;
        self.dt = dt;
        Ok(())
    }

    /// `d − A p` (the slack of every half-space, negative outside) at the state of `data`.
    pub fn slack(&self, data: &Data) -> DVector<f64> {
        let p = self.point(data);
        DVector::from_iterator(
            self.d.len(),
            (0..self.d.len()).map(|i| self.d[i] - self.normal(i).dot(&p)),
        )
    }

    fn point(&self, data: &Data) -> Vector3<f64> {
        (data.frame_pose(self.frame) * Point3::from(self.offset)).coords
    }

    fn normal(&self, i: usize) -> Vector3<f64> {
        Vector3::new(
            self.normals[(i, 0)],
            self.normals[(i, 1)],
            self.normals[(i, 2)],
        )
    }
}

/// Error unless `a` is `k x 3` with non-zero finite rows and `d` has `k` finite entries.
fn check_half_spaces(a: &DMatrix<f64>, d: &DVector<f64>, k: usize) -> Result<(), WbcError> {
    if a.shape() != (k, 3) || d.len() != k {
        return Err(WbcError::Dimension {
            what: "CartesianPosition half-spaces A, d".into(),
            got: format!("{}x{}, {}", a.nrows(), a.ncols(), d.len()),
            expected: format!("{k}x3, {k}"),
        });
    }
    check_finite("CartesianPosition A", a.as_slice())?;
    check_finite("CartesianPosition d", d.as_slice())?;
    if let Some(i) = (0..k).find(|&i| a.row(i).norm() == 0.0) {
        return Err(WbcError::InvalidParameter {
            what: format!("CartesianPosition normal {i} (row {i} of A)"),
            value: 0.0,
            requirement: "a non-zero vector (its norm is given)",
        });
    }
    Ok(())
}

impl ConstraintKernel for CartesianPosition {
    fn kind(&self) -> &'static str {
        "CartesianPosition"
    }

    fn rows(&self) -> usize {
        self.d.len()
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        frame_jacobian_at(model, data, self.frame, &self.offset, &mut self.jacobian);
        let p = self.point(data);
        let scale = self.gain / self.dt;
        for i in 0..self.d.len() {
            let n = self.normal(i);
            for j in 0..self.nv {
                rows.c[(i, j)] = n.dot(&self.jacobian.fixed_view::<3, 1>(0, j));
            }
            rows.l[i] = f64::NEG_INFINITY;
            rows.u[i] = scale * (self.d[i] - n.dot(&p));
        }
        Ok(())
    }
}
