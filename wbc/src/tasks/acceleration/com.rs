//! Centre-of-mass task at acceleration level.

use std::any::Any;

use nalgebra::{DMatrix, Vector3};

use super::gains::{Gains, DEFAULT_KP};
use crate::error::WbcError;
use crate::model::{center_of_mass, com_jacobian, com_jdot_v, Data, Model};
use crate::tasks::{TaskKernel, TaskRows};
use crate::variables::check_finite;

/// `J_c qddot ≈ a_ref + Kd (v_ref − ċ) + λ Kp (c_ref − c) − J̇_c v` (3 rows, world axes),
/// with `ċ = J_c v`.
///
/// The CoM is that of every body, the root included (MuJoCo's `subtree_com[0]`). Gains:
/// [`Gains`] on 3 rows (`Kp = 100`, `Kd = 2 √Kp` until set); `λ` (the task's `lambda`)
/// multiplies `Kp`. A new task holds the CoM of `data` with zero reference velocity and
/// acceleration.
pub struct CoM {
    nv: usize,
    gains: Gains,
    reference: Vector3<f64>,
    velocity_ref: Vector3<f64>,
    acceleration_ref: Vector3<f64>,
    com: Vector3<f64>,
    velocity: Vector3<f64>,
    jacobian: DMatrix<f64>,
}

impl CoM {
    /// Task holding the CoM of `data`.
    pub fn new(model: &Model, data: &Data) -> Result<Self, WbcError> {
        Ok(Self {
            nv: model.nv(),
            gains: Gains::new(3, DEFAULT_KP)?,
            reference: center_of_mass(model, data),
            velocity_ref: Vector3::zeros(),
            acceleration_ref: Vector3::zeros(),
            com: center_of_mass(model, data),
            velocity: Vector3::zeros(),
            jacobian: DMatrix::zeros(3, model.nv()),
        })
    }

    /// Set the reference position, velocity and acceleration (world).
    pub fn set_reference(
        &mut self,
        com: &Vector3<f64>,
        velocity: &Vector3<f64>,
        acceleration: &Vector3<f64>,
    ) -> Result<(), WbcError> {
        check_finite("CoM reference", com.as_slice())?;
        check_finite("CoM reference velocity", velocity.as_slice())?;
        check_finite("CoM reference acceleration", acceleration.as_slice())?;
        self.reference = *com;
        self.velocity_ref = *velocity;
        self.acceleration_ref = *acceleration;
        Ok(())
    }

    /// Set the reference position with zero reference velocity and acceleration.
    pub fn set_position_reference(&mut self, com: &Vector3<f64>) -> Result<(), WbcError> {
        self.set_reference(com, &Vector3::zeros(), &Vector3::zeros())
    }

    /// The reference position.
    pub fn reference(&self) -> &Vector3<f64> {
        &self.reference
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The gains, to set `Kp` and `Kd`.
    pub fn gains_mut(&mut self) -> &mut Gains {
        &mut self.gains
    }

    /// The CoM at the last update.
    pub fn actual_position(&self) -> &Vector3<f64> {
        &self.com
    }

    /// The CoM velocity `J_c v` at the last update.
    pub fn actual_velocity(&self) -> &Vector3<f64> {
        &self.velocity
    }

    /// `c_ref − c` at the last update.
    pub fn error(&self) -> Vector3<f64> {
        self.reference - self.com
    }
}

impl TaskKernel for CoM {
    fn kind(&self) -> &'static str {
        "CoM"
    }

    fn rows(&self) -> usize {
        3
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        lambda: f64,
        rows: TaskRows<'_>,
    ) -> Result<(), WbcError> {
        self.com = center_of_mass(model, data);
        com_jacobian(model, data, &mut self.jacobian);
        rows.a.copy_from(&self.jacobian);
        self.velocity = Vector3::zeros();
        for (j, vj) in data.v().iter().enumerate() {
            self.velocity += self.jacobian.fixed_view::<3, 1>(0, j) * *vj;
        }
        let drift = com_jdot_v(model, data);
        let e = self.reference - self.com;
        let e_dot = self.velocity_ref - self.velocity;
        let b = rows.b.as_mut_slice();
        for (bi, (a, d)) in b
            .iter_mut()
            .zip(self.acceleration_ref.iter().zip(drift.iter()))
        {
            *bi = a - d;
        }
        self.gains
            .add_feedback(lambda, e.as_slice(), e_dot.as_slice(), b);
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
