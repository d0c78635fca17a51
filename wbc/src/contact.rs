//! Contacts: where a contact force (point contact) or wrench (surface contact) acts on the robot.
//!
//! A [`ContactPoint`] is a point fixed in a frame of the model (the frame's origin plus an
//! offset in the frame's axes). Its contact variable is, in world axes,
//!
//! - a **point** contact: the force `f` (3 entries) applied at the point;
//! - a **surface** contact: the wrench `[f; τ]` (6 entries), the force and the moment about the
//!   point (the point is then the centre of the contact surface, e.g. of a sole).
//!
//! Either way the contact's generalised force is `Jᵀ w` with `J` the rows of the point's
//! Jacobian the variable has (linear rows for a force, all six for a wrench), and the
//! contact's "no motion" condition is `J qddot + J̇ v = 0` on the same rows. Every contact task,
//! the dynamics and the torque limits read contacts through this one type.

use nalgebra::{DMatrix, Matrix3, UnitQuaternion, Vector3, Vector6};

use crate::checks::check_finite;
use crate::error::WbcError;
use crate::model::{frame_jdot_v_at, frame_velocity_at, point_jacobian, Data, FrameId, Model};

/// What a contact transmits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactKind {
    /// A force at the point (3 entries, world axes).
    Point,
    /// A wrench `[force; moment about the point]` (6 entries, world axes).
    Surface,
}

impl ContactKind {
    /// Number of entries of the contact variable: 3 or 6.
    pub fn dim(self) -> usize {
        match self {
            ContactKind::Point => 3,
            ContactKind::Surface => 6,
        }
    }

    /// The kind whose variable has `dim` entries (3 → point, 6 → surface).
    pub fn from_dim(dim: usize, what: &str) -> Result<Self, WbcError> {
        match dim {
            3 => Ok(ContactKind::Point),
            6 => Ok(ContactKind::Surface),
            got => Err(WbcError::ContactDimension {
                what: what.into(),
                got,
            }),
        }
    }
}

/// A contact at a point fixed in a frame of the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPoint {
    frame: FrameId,
    offset: Vector3<f64>,
    kind: ContactKind,
}

impl ContactPoint {
    /// A contact of `kind` at `offset` (frame axes) from the origin of frame `frame`. Errors on
    /// an unknown frame (naming the closest ones) or a non-finite offset.
    pub fn new(
        model: &Model,
        frame: &str,
        offset: Vector3<f64>,
        kind: ContactKind,
    ) -> Result<Self, WbcError> {
        check_finite(
            &format!("offset of contact at '{frame}'"),
            offset.as_slice(),
        )?;
        Ok(Self {
            frame: model.frame_id(frame)?,
            offset,
            kind,
        })
    }

    /// A point contact (a force) at the origin of `frame`.
    pub fn point(model: &Model, frame: &str) -> Result<Self, WbcError> {
        Self::new(model, frame, Vector3::zeros(), ContactKind::Point)
    }

    /// A surface contact (a wrench) at the origin of `frame`.
    pub fn surface(model: &Model, frame: &str) -> Result<Self, WbcError> {
        Self::new(model, frame, Vector3::zeros(), ContactKind::Surface)
    }

    /// A contact at the origin of `frame` whose variable has `dim` entries (3 or 6).
    pub fn with_dim(model: &Model, frame: &str, dim: usize) -> Result<Self, WbcError> {
        let kind = ContactKind::from_dim(dim, &format!("contact variable at '{frame}'"))?;
        Self::new(model, frame, Vector3::zeros(), kind)
    }

    /// The frame the point is fixed in.
    pub fn frame(&self) -> FrameId {
        self.frame
    }

    /// The point in the frame's axes.
    pub fn offset(&self) -> &Vector3<f64> {
        &self.offset
    }

    /// Point or surface.
    pub fn kind(&self) -> ContactKind {
        self.kind
    }

    /// Entries of the contact variable (3 or 6).
    pub fn dim(&self) -> usize {
        self.kind.dim()
    }

    /// World position of the point.
    pub fn position(&self, data: &Data) -> Vector3<f64> {
        let pose = data.frame_pose(self.frame);
        pose.translation.vector + pose.rotation * self.offset
    }

    /// World orientation of the frame, as the model stores it (no conversion).
    pub fn orientation(&self, data: &Data) -> UnitQuaternion<f64> {
        data.frame_pose(self.frame).rotation
    }

    /// World rotation of the frame (its columns are the frame's axes; for a surface contact the
    /// third one is the surface normal).
    pub fn rotation(&self, data: &Data) -> Matrix3<f64> {
        data.frame_pose(self.frame)
            .rotation
            .to_rotation_matrix()
            .into_inner()
    }

    /// The point's full Jacobian (6 x nv, `[linear; angular]`, world axes) at the state of
    /// `data`; the contact uses its first [`ContactPoint::dim`] rows. Computed once per state
    /// (see [`point_jacobian`]): the dynamics, the torque limits and the contact tasks of one
    /// update share it.
    pub fn jacobian<'a>(&self, model: &Model, data: &'a mut Data) -> &'a DMatrix<f64> {
        point_jacobian(model, data, self.frame, &self.offset)
    }

    /// The point's velocity `J v` (`[linear; angular]`, world axes).
    pub fn velocity(&self, model: &Model, data: &Data) -> Vector6<f64> {
        frame_velocity_at(model, data, self.frame, &self.offset)
    }

    /// `J̇ v` of the point (`[linear; angular]`, world axes).
    pub fn jdot_v(&self, model: &Model, data: &Data) -> Vector6<f64> {
        frame_jdot_v_at(model, data, self.frame, &self.offset)
    }
}
