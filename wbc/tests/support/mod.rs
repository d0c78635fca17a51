//! The helpers of the crate's integration tests, each written once: model fixtures
//! ([`model_fixtures`], [`velocity`], [`acceleration`], [`force`], [`activation`]), QP fixtures ([`qp`]), generic tasks and constraints on `x` ([`stack`]) and the
//! state helpers every level uses (below). A test file declares `mod support;` and imports
//! what it uses.
#![allow(dead_code)] // each test file uses a subset of the helpers

pub mod acceleration;
pub mod activation;
pub mod force;
pub mod model_fixtures;
pub mod qp;
pub mod stack;
pub mod velocity;

use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3};
use wbc::model::{set_state, Data, Model};

/// `q ⊕ v dt` in MuJoCo's convention: base position moves with the world-axes linear velocity,
/// the base orientation with the body-axes angular velocity (exactly, by the exponential map),
/// the joints by `v dt`.
pub fn integrate(model: &Model, q: &DVector<f64>, v: &DVector<f64>, dt: f64) -> DVector<f64> {
    let mut out = q.clone();
    if !model.is_floating_base() {
        out += v * dt;
        return out;
    }
    for i in 0..3 {
        out[i] += dt * v[i];
    }
    let quat = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[4], q[5], q[6]));
    let turned = quat * UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5]) * dt);
    out.rows_mut(3, 4)
        .copy_from_slice(&[turned.w, turned.i, turned.j, turned.k]);
    for j in 0..model.joint_names().len() {
        out[model.joint_q_index(j)] += dt * v[model.joint_v_index(j)];
    }
    out
}

/// A fresh workspace at `(q, v)`.
pub fn data_at(model: &Model, q: &DVector<f64>, v: &DVector<f64>) -> Data {
    let mut data = Data::new(model);
    set_qv(model, &mut data, q, v);
    data
}

/// A fresh workspace at `q`, zero velocity.
pub fn data_at_rest(model: &Model, q: &DVector<f64>) -> Data {
    data_at(model, q, &DVector::zeros(model.nv()))
}

/// Move `data` to `(q, v)`.
pub fn set_qv(model: &Model, data: &mut Data, q: &DVector<f64>, v: &DVector<f64>) {
    set_state(model, data, q.as_slice(), v.as_slice()).expect("valid state");
}

/// Move `data` to `q` (zero velocity).
pub fn set_q(model: &Model, data: &mut Data, q: &DVector<f64>) {
    set_qv(model, data, q, &DVector::zeros(model.nv()));
}
