//! Floating-base dynamics: the six un-actuated rows of `M qddot + h = Sᵀ τ + Σᵢ Jᵢᵀ wᵢ`.

use nalgebra::DVector;

use super::equations_of_motion::EquationsOfMotion;
use super::torque_limits::contact_variable;
use crate::constraints::{Constraint, ConstraintKernel, ConstraintRows};
use crate::contact::ContactPoint;
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::variables::AffineHelper;

/// `(M qddot + h − Σᵢ Jᵢᵀ wᵢ)[0..6] = 0`: the accelerations and contact wrenches that the
/// motors can realise (no actuator acts on the floating base, so only the contacts can
/// accelerate it). Six equality rows on `y = [qddot; w₁; …; w_k]`, the contact variables
/// `wᵢ` in world axes at their [`ContactPoint`]s.
///
/// With `y` satisfying these rows, [`DynamicFeasibility::computed_torque`] gives the joint
/// torques `τ = (M qddot + h − Σ Jᵢᵀ wᵢ)[joints]` that realise it: MuJoCo applying `τ` and
/// the contact forces `wᵢ` reproduces `qddot`. Only a floating-base model has these rows.
pub struct DynamicFeasibility {
    base: EquationsOfMotion,
    joints: EquationsOfMotion,
    offset: DVector<f64>,
}

impl DynamicFeasibility {
    /// The base rows of `model` with the contacts `contacts` (in that order after `qddot` in
    /// `y`). An error ([`WbcError::RequiresFloatingBase`]) on a fixed-base model.
    pub fn new(model: &Model, contacts: Vec<ContactPoint>) -> Result<Self, WbcError> {
        Ok(Self {
            base: EquationsOfMotion::floating_base(model, contacts.clone())?,
            joints: EquationsOfMotion::joints(model, contacts),
            offset: DVector::zeros(6),
        })
    }

    /// The constraint named `name` on `qddot` and the contact variables `forces` (each an
    /// affine variable and the contact where it acts; their sizes must agree).
    pub fn constraint(
        name: &str,
        model: &Model,
        qddot: &AffineHelper,
        forces: &[(AffineHelper, ContactPoint)],
    ) -> Result<Constraint, WbcError> {
        let (variable, points) = contact_variable(model, qddot, forces)?;
        Constraint::new(name, Box::new(Self::new(model, points)?), variable)
    }

    /// The contacts, in `y` order.
    pub fn contacts(&self) -> &[ContactPoint] {
        self.base.contacts()
    }

    /// The joint torques (`joint_names` order) realising `y = [qddot; w₁; …]` at the state of
    /// `data`: the joint rows of `M qddot + h − Σ Jᵢᵀ wᵢ`.
    pub fn computed_torque(
        &mut self,
        model: &Model,
        data: &mut Data,
        y: &[f64],
    ) -> Result<DVector<f64>, WbcError> {
        let mut tau = DVector::zeros(self.joints.rows());
        self.joints.evaluate(model, data, y, tau.as_mut_slice())?;
        Ok(tau)
    }

    /// The base rows `(M qddot + h − Σ Jᵢᵀ wᵢ)[0..6]` at `y` (zero when `y` is feasible).
    pub fn residual(
        &mut self,
        model: &Model,
        data: &mut Data,
        y: &[f64],
    ) -> Result<DVector<f64>, WbcError> {
        let mut r = DVector::zeros(6);
        self.base.evaluate(model, data, y, r.as_mut_slice())?;
        Ok(r)
    }
}

/// The joint torques realising the solution `x` of a stack holding the [`DynamicFeasibility`]
/// constraint `constraint` (its variable maps `x` to `[qddot; w₁; …]`). An error if the
/// constraint is of another kind.
pub fn computed_torque(
    constraint: &mut Constraint,
    model: &Model,
    data: &mut Data,
    x: &DVector<f64>,
) -> Result<DVector<f64>, WbcError> {
    let y = constraint.variable().value(x)?;
    let kind = constraint.kind();
    let kernel = constraint
        .kernel_as::<DynamicFeasibility>()
        .ok_or_else(|| WbcError::WrongKind {
            what: "computed_torque".into(),
            needs: "a DynamicFeasibility constraint".into(),
            got: format!("a {kind}"),
        })?;
    kernel.computed_torque(model, data, y.as_slice())
}

impl ConstraintKernel for DynamicFeasibility {
    fn kind(&self) -> &'static str {
        "DynamicFeasibility"
    }

    fn rows(&self) -> usize {
        6
    }

    fn variable_size(&self) -> usize {
        self.base.variable_size()
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        self.base.compute(model, data, rows.c, &mut self.offset);
        for r in 0..6 {
            rows.l[r] = -self.offset[r];
            rows.u[r] = -self.offset[r];
        }
        Ok(())
    }
}
