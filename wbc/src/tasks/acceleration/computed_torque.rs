//! The joint torques that realise a joint acceleration: `τ = M qddot + h`.

use nalgebra::DVector;

use crate::error::WbcError;
use crate::model::{inverse_dynamics, Data, Model};

/// The torques of the movable joints (`joint_names` order) that give the acceleration
/// `qddot` (size `nv`) at the state of `data`: the joint rows of `M(q) qddot + h(q, v)`
/// (armature included; [`inverse_dynamics`]).
///
/// On a fixed base that is the whole `M qddot + h`, ready for MuJoCo's torque motors. On a
/// floating base the base rows (which only contact forces can produce) are left out; with
/// contacts, add `−Jᵢᵀ fᵢ` to the generalised forces first (see
/// [`TorqueLimits`](crate::constraints::acceleration::TorqueLimits)).
pub fn computed_torque(
    model: &Model,
    data: &mut Data,
    qddot: &[f64],
) -> Result<DVector<f64>, WbcError> {
    let mut tau = DVector::zeros(model.joint_names().len());
    computed_torque_into(model, data, qddot, tau.as_mut_slice())?;
    Ok(tau)
}

/// [`computed_torque`] into `out` (one entry per movable joint), without allocating.
pub fn computed_torque_into(
    model: &Model,
    data: &mut Data,
    qddot: &[f64],
    out: &mut [f64],
) -> Result<(), WbcError> {
    let nj = model.joint_names().len();
    if out.len() != nj {
        return Err(WbcError::Dimension {
            what: "computed torque output".into(),
            got: out.len().to_string(),
            expected: format!("{nj} (movable joints)"),
        });
    }
    let generalised = inverse_dynamics(model, data, qddot)?;
    for (j, o) in out.iter_mut().enumerate() {
        *o = generalised[model.joint_v_index(j)];
    }
    Ok(())
}
