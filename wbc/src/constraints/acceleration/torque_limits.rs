//! Joint torque limits on the joint accelerations (and contact forces): `|M qddot + h − Σ Jᵢᵀ fᵢ| ≤ τ_max`.

use nalgebra::DVector;

use super::equations_of_motion::EquationsOfMotion;
use crate::checks::check_non_negative;
use crate::constraints::{Constraint, ConstraintKernel, ConstraintRows};
use crate::contact::ContactPoint;
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::variables::AffineHelper;

/// `−τ_max − h ≤ M qddot − Σᵢ Jᵢᵀ wᵢ ≤ τ_max − h` on the rows of the movable joints: the
/// torques `τ = M qddot + h − Σ Jᵢᵀ wᵢ` that realise `qddot` stay within the effort limits.
///
/// General rows (one per movable joint) on the variable `y = [qddot; w₁; …; w_k]`, with `M`
/// (armature included) and `h = C v + g` at the current state and `Jᵢ` the Jacobian of contact
/// `i` (a [`ContactPoint`]: its linear rows for a force, all six for a wrench). On a floating
/// base only the actuated rows are constrained: the base rows belong to the dynamics (a
/// [`DynamicFeasibility`](super::DynamicFeasibility) equality), not to the motors. Without
/// contacts `y = qddot` (size `nv`); build the constraint on `[qddot; forces]` with
/// [`TorqueLimits::constraint`] or [`TorqueLimits::constraint_at`]. Rows of joints without an
/// effort limit have infinite bounds. Joint damping and friction are not modelled (the
/// environments zero them).
pub struct TorqueLimits {
    dynamics: EquationsOfMotion,
    tau_max: DVector<f64>,
    offset: DVector<f64>,
}

impl TorqueLimits {
    /// The URDF effort limits of `model`, no contact forces (`y = qddot`).
    pub fn new(model: &Model) -> Self {
        Self::with_contact_points(model, Vec::new())
    }

    /// The URDF effort limits with contact forces at the origins of frames `contacts` (frame
    /// name, dimension 3 for a force or 6 for a wrench), in that order after `qddot` in `y`.
    pub fn with_contacts(model: &Model, contacts: &[(&str, usize)]) -> Result<Self, WbcError> {
        let points = contacts
            .iter()
            .map(|&(frame, dim)| ContactPoint::with_dim(model, frame, dim))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self::with_contact_points(model, points))
    }

    /// The URDF effort limits with the contacts `contacts`, in that order after `qddot` in `y`.
    pub fn with_contact_points(model: &Model, contacts: Vec<ContactPoint>) -> Self {
        let rows = model.joint_names().len();
        Self {
            dynamics: EquationsOfMotion::joints(model, contacts),
            tau_max: model.effort_max().clone(),
            offset: DVector::zeros(rows),
        }
    }

    /// The constraint named `name` on `qddot` and the contact forces `forces` (each an
    /// affine variable of size 3 or 6 and the frame at whose origin it acts): the kernel of
    /// [`TorqueLimits::with_contacts`] on `y = [qddot; f₁; …]`.
    pub fn constraint(
        name: &str,
        model: &Model,
        qddot: &AffineHelper,
        forces: &[(AffineHelper, &str)],
    ) -> Result<Constraint, WbcError> {
        let points = forces
            .iter()
            .map(|(f, frame)| {
                Ok((
                    f.clone(),
                    ContactPoint::with_dim(model, frame, f.output_size())?,
                ))
            })
            .collect::<Result<Vec<_>, WbcError>>()?;
        Self::constraint_at(name, model, qddot, &points)
    }

    /// The constraint named `name` on `qddot` and the contact variables `forces` (each an
    /// affine variable and the [`ContactPoint`] where it acts; sizes must match).
    pub fn constraint_at(
        name: &str,
        model: &Model,
        qddot: &AffineHelper,
        forces: &[(AffineHelper, ContactPoint)],
    ) -> Result<Constraint, WbcError> {
        let (variable, points) = contact_variable(model, qddot, forces)?;
        Constraint::new(
            name,
            Box::new(Self::with_contact_points(model, points)),
            variable,
        )
    }

    /// Replace the effort limits (one per movable joint, each `≥ 0`, `+inf` for none).
    pub fn set_limits(&mut self, tau_max: &[f64]) -> Result<(), WbcError> {
        check_non_negative("TorqueLimits limits", tau_max, self.tau_max.len())?;
        self.tau_max.copy_from_slice(tau_max);
        Ok(())
    }

    /// The effort limits.
    pub fn tau_max(&self) -> &DVector<f64> {
        &self.tau_max
    }
}

/// `y = [qddot; w₁; …]` and the contact points, from `qddot` (of size `model.nv`) and
/// `(variable, point)` pairs whose sizes agree.
pub(crate) fn contact_variable(
    model: &Model,
    qddot: &AffineHelper,
    forces: &[(AffineHelper, ContactPoint)],
) -> Result<(AffineHelper, Vec<ContactPoint>), WbcError> {
    if qddot.output_size() != model.nv() {
        return Err(WbcError::Dimension {
            what: "qddot variable".into(),
            got: qddot.output_size().to_string(),
            expected: format!("{} (the model's nv)", model.nv()),
        });
    }
    let mut variable = qddot.clone();
    let mut points = Vec::with_capacity(forces.len());
    for (i, (f, point)) in forces.iter().enumerate() {
        if f.output_size() != point.dim() {
            return Err(WbcError::Dimension {
                what: format!("contact variable {i}"),
                got: f.output_size().to_string(),
                expected: format!("{} (its contact's dimension)", point.dim()),
            });
        }
        variable = variable.vstack(f)?;
        points.push(*point);
    }
    Ok((variable, points))
}

impl ConstraintKernel for TorqueLimits {
    fn kind(&self) -> &'static str {
        "TorqueLimits"
    }

    fn rows(&self) -> usize {
        self.dynamics.rows()
    }

    fn variable_size(&self) -> usize {
        self.dynamics.variable_size()
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        self.dynamics.compute(model, data, rows.c, &mut self.offset);
        for (r, (t, h)) in self.tau_max.iter().zip(self.offset.iter()).enumerate() {
            rows.l[r] = -t - h;
            rows.u[r] = t - h;
        }
        Ok(())
    }
}
