//! Central finite differences of a scalar function of the joint positions, for the
//! gradient-based tasks ([`super::MinimumEffort`], [`super::Manipulability`]).

use nalgebra::DVector;

use crate::error::WbcError;
use crate::model::{set_state, Data, Model};

/// Default step of the central differences (radians or metres).
///
/// The truncation error is `O(h²)` and the round-off `O(ε/h)`: `1e-6` balances both to about
/// `1e-10` relative for the smooth functions of the model.
pub const DEFAULT_STEP: f64 = 1e-6;

/// `∂f/∂q_j ≈ (f(q + h e_j) − f(q − h e_j)) / 2h` for every movable joint `j`, evaluated on a
/// workspace of its own (the caller's [`Data`] is never touched).
///
/// The gradient is written at the joints' velocity indices; the floating-base entries are
/// zero (the functions used here do not depend on the base position, and one that depends on
/// its orientation is left to the joints).
pub struct JointGradient {
    data: Data,
    q: DVector<f64>,
    v: DVector<f64>,
    q_index: Vec<usize>,
    v_index: Vec<usize>,
    step: f64,
}

impl JointGradient {
    /// A gradient of functions of `model`'s joints with step `step` (finite, `> 0`).
    pub fn new(model: &Model, step: f64) -> Result<Self, WbcError> {
        crate::checks::check_positive("finite-difference step", step)?;
        Ok(Self {
            data: Data::new(model),
            q: model.neutral_configuration(),
            v: DVector::zeros(model.nv()),
            q_index: model.joint_q_indices(),
            v_index: model.joint_v_indices(),
            step,
        })
    }

    /// The step `h`.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Write the gradient of `f` at the configuration `q` into `grad` (size `nv`).
    ///
    /// `f` reads the state of the workspace it is given (at zero velocity).
    pub fn compute(
        &mut self,
        model: &Model,
        q: &DVector<f64>,
        mut f: impl FnMut(&Model, &mut Data) -> f64,
        grad: &mut DVector<f64>,
    ) -> Result<(), WbcError> {
        grad.fill(0.0);
        self.q.copy_from(q);
        let h = self.step;
        for (&qi, &vi) in self.q_index.iter().zip(&self.v_index) {
            let q0 = self.q[qi];
            self.q[qi] = q0 + h;
            set_state(model, &mut self.data, self.q.as_slice(), self.v.as_slice())?;
            let plus = f(model, &mut self.data);
            self.q[qi] = q0 - h;
            set_state(model, &mut self.data, self.q.as_slice(), self.v.as_slice())?;
            let minus = f(model, &mut self.data);
            self.q[qi] = q0;
            grad[vi] = (plus - minus) / (2.0 * h);
        }
        Ok(())
    }
}
