//! Rows of the equations of motion `M qddot + h − Σᵢ Jᵢᵀ wᵢ = Sᵀ τ` on `y = [qddot; w₁; …; w_k]`.
//!
//! The floating-base rows (the first six of a floating base) are the ones no motor acts on:
//! `DynamicFeasibility` keeps them at zero. The joint rows are the motor torques:
//! `TorqueLimits` bounds them and `computed_torque` evaluates them. All three read the rows
//! through [`EquationsOfMotion`].

use nalgebra::{DMatrix, DVector};

use crate::contact::ContactPoint;
use crate::error::WbcError;
use crate::model::{bias_forces, mass_matrix, Data, Model};

/// `g(y) = (M qddot + h − Σᵢ Jᵢᵀ wᵢ)[rows] = C y + d`, with `M` (armature included) and
/// `h = C v + g` at the current state and `Jᵢ` the rows of contact `i`'s Jacobian its variable
/// has (see [`ContactPoint`]). `M`, `h` and the `Jᵢ` are the per-state ones of `Data`: every
/// reader of one state shares them.
#[derive(Clone, Debug)]
pub struct EquationsOfMotion {
    nv: usize,
    rows: Vec<usize>,
    /// The first of `rows` when they are consecutive (the base's, a tree's joints): M's
    /// entries are then copied as slices.
    first_row: Option<usize>,
    contacts: Vec<ContactPoint>,
}

impl EquationsOfMotion {
    /// The rows of the movable joints (`joint_names` order: the motor torques), with the
    /// contacts `contacts` (in that order after `qddot` in `y`).
    pub fn joints(model: &Model, contacts: Vec<ContactPoint>) -> Self {
        Self::with_rows(model, model.joint_v_indices(), contacts)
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
        let consecutive = rows.windows(2).all(|w| w[1] == w[0] + 1);
        Self {
            nv: model.nv(),
            first_row: rows.first().copied().filter(|_| consecutive),
            rows,
            contacts,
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
        &self,
        model: &Model,
        data: &mut Data,
        c: &mut DMatrix<f64>,
        d: &mut DVector<f64>,
    ) {
        let (nr, nv) = (self.rows.len(), self.nv);
        // Column by column, on the storage (column-major): C's first `nv` columns are M's
        // rows `rows`, i.e. (M symmetric) the entries `rows` of M's columns.
        // (`max(1)`: a model without joints or a row-less C has nothing to copy.)
        let m = mass_matrix(model, data).as_slice();
        let c_columns = c.as_mut_slice().chunks_exact_mut(nr.max(1));
        for (c_k, m_k) in c_columns.zip(m.chunks_exact(nv.max(1))) {
            match self.first_row {
                Some(first) => c_k.copy_from_slice(&m_k[first..first + nr]),
                None => {
                    for (c_rk, &vi) in c_k.iter_mut().zip(&self.rows) {
                        *c_rk = m_k[vi];
                    }
                }
            }
        }
        let h = bias_forces(model, data);
        for (d_r, &vi) in d.iter_mut().zip(&self.rows) {
            *d_r = h[vi];
        }
        let mut col = nv;
        for contact in &self.contacts {
            // Column `vi` of the 6 x nv Jacobian holds the entries `6 vi ..` of its storage.
            let jacobian = contact.jacobian(model, data).as_slice();
            for k in 0..contact.dim() {
                let c_k = &mut c.as_mut_slice()[(col + k) * nr..(col + k + 1) * nr];
                for (c_rk, &vi) in c_k.iter_mut().zip(&self.rows) {
                    *c_rk = -jacobian[6 * vi + k];
                }
            }
            col += contact.dim();
        }
    }

    /// `g(y)` at the current state into `out` (`rows` entries): `C y + d`, from the same
    /// per-state `M`, `h` and contact Jacobians as [`EquationsOfMotion::compute`] (after a
    /// stack update, no dynamics is computed again); `y` is checked for size and finiteness.
    pub fn evaluate(
        &self,
        model: &Model,
        data: &mut Data,
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), WbcError> {
        crate::checks::check_vector("[qddot; contact forces]", y, self.variable_size())?;
        if out.len() != self.rows() {
            return Err(WbcError::Dimension {
                what: "equations-of-motion output".into(),
                got: out.len().to_string(),
                expected: self.rows().to_string(),
            });
        }
        let nv = self.nv;
        let qddot = &y[..nv];
        // (M qddot)[vi] = M[:, vi] · qddot (M is symmetric; its columns are contiguous).
        let m = mass_matrix(model, data).as_slice();
        for (o, &vi) in out.iter_mut().zip(&self.rows) {
            let m_vi = &m[vi * nv..(vi + 1) * nv];
            *o = m_vi.iter().zip(qddot).map(|(a, b)| a * b).sum::<f64>();
        }
        let h = bias_forces(model, data);
        for (o, &vi) in out.iter_mut().zip(&self.rows) {
            *o += h[vi];
        }
        let mut col = nv;
        for contact in &self.contacts {
            let dim = contact.dim();
            let jacobian = contact.jacobian(model, data).as_slice();
            let w = &y[col..col + dim];
            for (o, &vi) in out.iter_mut().zip(&self.rows) {
                for (j, wk) in jacobian[6 * vi..6 * vi + dim].iter().zip(w) {
                    *o -= j * wk;
                }
            }
            col += dim;
        }
        Ok(())
    }
}
