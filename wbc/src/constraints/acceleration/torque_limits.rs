//! Joint torque limits on the joint accelerations (and contact forces): `|M qddot + h − Σ Jᵢᵀ fᵢ| ≤ τ_max`.

use std::any::Any;

use nalgebra::{DMatrix, DVector};

use super::joint_limits::check_non_negative;
use crate::constraints::{Constraint, ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{bias_forces, frame_jacobian, mass_matrix, Data, FrameId, Model};
use crate::tasks::velocity::joint_v_indices;
use crate::variables::AffineHelper;

/// A contact force of the torque rows: a force (3, linear) or wrench (6, `[force; torque]`)
/// applied at the origin of a frame, in world axes.
#[derive(Clone, Copy, Debug)]
struct Contact {
    frame: FrameId,
    dim: usize,
}

/// `−τ_max − h ≤ M qddot − Σᵢ Jᵢᵀ fᵢ ≤ τ_max − h` on the rows of the movable joints: the
/// torques `τ = M qddot + h − Σ Jᵢᵀ fᵢ` that realise `qddot` stay within the effort limits.
///
/// General rows (one per movable joint) on the variable `y = [qddot; f₁; …; f_k]`, with `M`
/// (armature included) and `h = C v + g` at the current state and `Jᵢ` the Jacobian of the
/// origin of contact frame `i` (its linear rows for a 3D force, all six for a wrench). On a
/// floating base only the actuated rows are constrained: the base rows belong to the
/// dynamics (a `DynamicFeasibility` equality), not to the motors. Without contacts `y = qddot`
/// (size `nv`); build the constraint on `[qddot; forces]` with
/// [`TorqueLimits::constraint`]. Rows of joints without an effort limit have infinite bounds.
/// Joint damping and friction are not modelled (the environments zero them).
pub struct TorqueLimits {
    nv: usize,
    v_index: Vec<usize>,
    tau_max: DVector<f64>,
    contacts: Vec<Contact>,
    jacobian: DMatrix<f64>,
}

impl TorqueLimits {
    /// The URDF effort limits of `model`, no contact forces (`y = qddot`).
    pub fn new(model: &Model) -> Self {
        Self {
            nv: model.nv(),
            v_index: joint_v_indices(model),
            tau_max: model.effort_max().clone(),
            contacts: Vec::new(),
            jacobian: DMatrix::zeros(6, model.nv()),
        }
    }

    /// The URDF effort limits with contact forces at `contacts` (frame name, dimension 3 for
    /// a force or 6 for a wrench), in that order after `qddot` in `y`.
    pub fn with_contacts(model: &Model, contacts: &[(&str, usize)]) -> Result<Self, WbcError> {
        let mut limits = Self::new(model);
        for &(frame, dim) in contacts {
            if dim != 3 && dim != 6 {
                return Err(WbcError::InvalidArgument(format!(
                    "TorqueLimits: the contact force at '{frame}' must have dimension 3 \
                     (force) or 6 (wrench), got {dim}"
                )));
            }
            limits.contacts.push(Contact {
                frame: model.frame_id(frame)?,
                dim,
            });
        }
        Ok(limits)
    }

    /// The constraint named `name` on `qddot` and the contact forces `forces` (each an
    /// affine variable of size 3 or 6 and the frame where it acts): the kernel of
    /// [`TorqueLimits::with_contacts`] on `y = [qddot; f₁; …]`.
    pub fn constraint(
        name: &str,
        model: &Model,
        qddot: &AffineHelper,
        forces: &[(AffineHelper, &str)],
    ) -> Result<Constraint, WbcError> {
        let contacts: Vec<(&str, usize)> = forces
            .iter()
            .map(|(f, frame)| (*frame, f.output_size()))
            .collect();
        let kernel = Self::with_contacts(model, &contacts)?;
        let mut variable = qddot.clone();
        for (f, _) in forces {
            variable = variable.vstack(f)?;
        }
        Constraint::new(name, Box::new(kernel), variable)
    }

    /// Replace the effort limits (one per movable joint, each `≥ 0`, `+inf` for none).
    pub fn set_limits(&mut self, tau_max: &[f64]) -> Result<(), WbcError> {
        check_non_negative("TorqueLimits limits", tau_max, self.v_index.len())?;
        self.tau_max.copy_from_slice(tau_max);
        Ok(())
    }

    /// The effort limits.
    pub fn tau_max(&self) -> &DVector<f64> {
        &self.tau_max
    }
}

impl ConstraintKernel for TorqueLimits {
    fn kind(&self) -> &'static str {
        "TorqueLimits"
    }

    fn rows(&self) -> usize {
        self.v_index.len()
    }

    fn variable_size(&self) -> usize {
        self.nv + self.contacts.iter().map(|c| c.dim).sum::<usize>()
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        let m = mass_matrix(model, data);
        for (r, &vi) in self.v_index.iter().enumerate() {
            for c in 0..self.nv {
                rows.c[(r, c)] = m[(vi, c)];
            }
        }
        let h = bias_forces(model, data);
        for (r, &vi) in self.v_index.iter().enumerate() {
            rows.l[r] = -self.tau_max[r] - h[vi];
            rows.u[r] = self.tau_max[r] - h[vi];
        }
        let mut col = self.nv;
        for contact in &self.contacts {
            frame_jacobian(model, data, contact.frame, &mut self.jacobian);
            for (r, &vi) in self.v_index.iter().enumerate() {
                for k in 0..contact.dim {
                    rows.c[(r, col + k)] = -self.jacobian[(k, vi)];
                }
            }
            col += contact.dim;
        }
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
