//! Rows of the equations of motion `M qddot + h − Σᵢ Jᵢᵀ wᵢ = Sᵀ τ` on `y = [qddot; w₁; …; w_k]`.
//!
//! The floating-base rows (the first six of a floating base) are the ones no motor acts on:
//! `DynamicFeasibility` keeps them at zero. The joint rows are the motor torques:
//! `TorqueLimits` bounds them and `computed_torque` evaluates them. All three read the rows
//! through [`EquationsOfMotion`].

use nalgebra::{DMatrix, DVector};

use crate::contact::ContactPoint;
use crate::error::WbcError;
use crate::model::{bias_forces, inverse_dynamics, mass_matrix, Data, Model};
use crate::tasks::velocity::joint_v_indices;

/// `g(y) = (M qddot + h − Σᵢ Jᵢᵀ wᵢ)[rows] = C y + d`, with `M` (armature included) and
/// `h = C v + g` at the current state and `Jᵢ` the rows of contact `i`'s Jacobian its variable
/// has (see [`ContactPoint`]).
#[derive(Clone, Debug)]
pub struct EquationsOfMotion {
    nv: usize,
    rows: Vec<usize>,
    contacts: Vec<ContactPoint>,
    jacobian: DMatrix<f64>,
}

impl EquationsOfMotion {
    /// The rows of the movable joints (`joint_names` order: the motor torques), with the
    /// contacts `contacts` (in that order after `qddot` in `y`).
    pub fn joints(model: &Model, contacts: Vec<ContactPoint>) -> Self {
        Self::with_rows(model, joint_v_indices(model), contacts)
    }

    /// The six rows of the floating base (`v` indices `0..6`, no actuator there), with the
    /// contacts `contacts`. An error on a fixed-base model.
    pub fn floating_base(model: &Model, contacts: Vec<ContactPoint>) -> Result<Self, WbcError> {
        if !model.is_floating_base() {
            return Err(WbcError::RequiresFloatingBase {
                what: "the floating-base dynamics".into(),
            });
        }
        Ok(Self::with_rows(model, (0..6).collect(), contacts))
    }

    fn with_rows(model: &Model, rows: Vec<usize>, contacts: Vec<ContactPoint>) -> Self {
        Self {
            nv: model.nv(),
            rows,
            contacts,
            jacobian: DMatrix::zeros(6, model.nv()),
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows.len()
    }

    /// Size of `y = [qddot; w₁; …]`.
    pub fn variable_size(&self) -> usize {
        self.nv + self.contacts.iter().map(ContactPoint::dim).sum::<usize>()
    }

    /// The contacts, in `y` order.
    pub fn contacts(&self) -> &[ContactPoint] {
        &self.contacts
    }

    /// Write `C` (`rows x variable_size`) and `d` (`rows`) at the current state.
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        c: &mut DMatrix<f64>,
        d: &mut DVector<f64>,
    ) {
        let m = mass_matrix(model, data);
        for (r, &vi) in self.rows.iter().enumerate() {
            for k in 0..self.nv {
                c[(r, k)] = m[(vi, k)];
            }
        }
        let h = bias_forces(model, data);
        for (r, &vi) in self.rows.iter().enumerate() {
            d[r] = h[vi];
        }
        let mut col = self.nv;
        for contact in &self.contacts {
            contact.jacobian(model, data, &mut self.jacobian);
            for (r, &vi) in self.rows.iter().enumerate() {
                for k in 0..contact.dim() {
                    c[(r, col + k)] = -self.jacobian[(k, vi)];
                }
            }
            col += contact.dim();
        }
    }

    /// `g(y)` at the current state into `out` (`rows` entries), by inverse dynamics (RNEA)
    /// and the contacts' Jacobians; `y` is checked for size and finiteness.
    pub fn evaluate(
        &mut self,
        model: &Model,
        data: &mut Data,
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), WbcError> {
        crate::tasks::velocity::check_vector("[qddot; contact forces]", y, self.variable_size())?;
        if out.len() != self.rows() {
            return Err(WbcError::Dimension {
                what: "equations-of-motion output".into(),
                got: out.len().to_string(),
                expected: self.rows().to_string(),
            });
        }
        let generalised = inverse_dynamics(model, data, &y[..self.nv])?;
        for (o, &vi) in out.iter_mut().zip(&self.rows) {
            *o = generalised[vi];
        }
        let mut col = self.nv;
        for contact in &self.contacts {
            contact.jacobian(model, data, &mut self.jacobian);
            let w = &y[col..col + contact.dim()];
            for (o, &vi) in out.iter_mut().zip(&self.rows) {
                for (k, wk) in w.iter().enumerate() {
                    *o -= self.jacobian[(k, vi)] * wk;
                }
            }
            col += contact.dim();
        }
        Ok(())
    }
}
