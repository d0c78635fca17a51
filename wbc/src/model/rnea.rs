//! Recursive Newton-Euler inverse dynamics in world axes: bias forces, gravity forces, `M qdd + h`.

use nalgebra::DVector;

use super::crba::update_inertias;
use super::data::Data;
use super::error::ModelError;
use super::model::{check_finite, check_length, Model};
use super::spatial::Motion;

/// Bias forces `h(q, v) = C(q, v) v + g(q) + D v + K (q - q_spring)`: MuJoCo's `qfrc_bias`
/// minus the joint damping and springs of `qfrc_passive` (both zero for a URDF model).
pub fn bias_forces<'a>(model: &Model, data: &'a mut Data) -> &'a DVector<f64> {
    // Computed once per state: a stack update reads it several times.
    if !data.bias_valid {
        rnea(model, data, None, true);
        data.bias.copy_from(&data.tau);
        data.bias_valid = true;
    }
    &data.bias
}

/// Gravity forces `g(q) + K (q - q_spring)` (the bias forces at zero velocity).
pub fn gravity_forces<'a>(model: &Model, data: &'a mut Data) -> &'a DVector<f64> {
    rnea(model, data, None, false);
    &data.tau
}

/// Joint forces `M(q) qdd + h(q, v)` (armature and passive forces included) that produce the
/// acceleration `qdd` (MuJoCo's `mj_inverse` without constraints).
pub fn inverse_dynamics<'a>(
    model: &Model,
    data: &'a mut Data,
    qdd: &[f64],
) -> Result<&'a DVector<f64>, ModelError> {
    check_length("qdd", qdd, model.nv)?;
    check_finite("qdd", qdd)?;
    rnea(model, data, Some(qdd), true);
    Ok(&data.tau)
}

/// RNEA with gravity; `qdd = None` means zero acceleration, `velocity = false` zero velocity.
fn rnea(model: &Model, data: &mut Data, qdd: Option<&[f64]>, velocity: bool) {
    update_inertias(model, data);
    // Gravity enters as an upward acceleration of the world.
    let world = Motion {
        ang: nalgebra::Vector3::zeros(),
        lin: -model.gravity,
    };
    for (b, body) in model.bodies.iter().enumerate() {
        let mut a = if b == 0 {
            world
        } else {
            data.acceleration[body.parent]
        };
        if let Some(qdd) = qdd {
            let dofs = body.first_dof..body.first_dof + body.ndof;
            for (s, qdd) in data.dof_motion[dofs.clone()].iter().zip(&qdd[dofs]) {
                a = a + *s * *qdd;
            }
        }
        data.acceleration[b] = a;
        let inertia = &data.inertia[b];
        data.force[b] = if velocity {
            let v = &data.body_velocity[b];
            let total = a + data.body_bias_acceleration[b];
            inertia.momentum(&total) + v.cross_force(&inertia.momentum(v))
        } else {
            inertia.momentum(&a)
        };
    }
    for (b, body) in model.bodies.iter().enumerate().rev() {
        let force = data.force[b];
        for d in body.first_dof..body.first_dof + body.ndof {
            data.tau[d] = data.dof_motion[d].dot(&force);
        }
        if b > 0 {
            data.force[body.parent] += force;
        }
    }
    passive_forces(model, data, velocity);
    if let Some(qdd) = qdd {
        for (j, a) in model.armature.iter().enumerate() {
            let d = model.joint_v_index(j);
            data.tau[d] += a * qdd[d];
        }
    }
}

/// Add the opposite of MuJoCo's joint passive forces to `data.tau`: springs always, damping
/// with the velocity.
fn passive_forces(model: &Model, data: &mut Data, velocity: bool) {
    for (j, (k, rest)) in model
        .stiffness
        .iter()
        .zip(&model.spring_reference)
        .enumerate()
    {
        if *k != 0.0 {
            data.tau[model.joint_v_index(j)] += k * (data.q[model.joint_q_index(j)] - rest);
        }
    }
    if velocity {
        for (d, damping) in model.damping.iter().enumerate() {
            data.tau[d] += damping * data.v[d];
        }
    }
}
