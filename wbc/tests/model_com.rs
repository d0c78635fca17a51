//! Centre of mass, CoM Jacobian and CoM `Jdot v`: analytic planar chain and finite differences.

mod support;

use nalgebra::{DMatrix, DVector, Vector3};
use support::data_at;
use support::model_fixtures::*;
use wbc::model::{center_of_mass, com_jacobian, com_jdot_v, Data, Model};

fn com_vector(model: &Model, data: &Data) -> DVector<f64> {
    DVector::from_column_slice(center_of_mass(model, data).as_slice())
}

#[test]
fn planar_com_is_analytic() {
    let model = model(&planar_chain_urdf(), false);
    let (q1, q2) = (0.2_f64, 1.0_f64);
    let data = data_at(&model, &DVector::from_vec(vec![q1, q2]), &DVector::zeros(2));
    let c1 = Vector3::new(q1.cos(), 0.0, -q1.sin()) * (L1 / 2.0);
    let c2 = Vector3::new(q1.cos(), 0.0, -q1.sin()) * L1
        + Vector3::new((q1 + q2).cos(), 0.0, -(q1 + q2).sin()) * (L2 / 2.0);
    let expected = (c1 * M1 + c2 * M2) / (M1 + M2);
    assert!((center_of_mass(&model, &data) - expected).norm() < 1e-15);
    assert_eq!(model.total_mass(), M1 + M2);
}

#[test]
fn com_jacobian_and_jdot_v_are_derivatives() {
    for floating in [false, true] {
        let model = model(&tree_urdf(), floating);
        let mut rng = Rng::new(43);
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let v = rng.vector(model.nv(), 1.5);
            let mut data = data_at(&model, &q, &v);
            let mut jac = DMatrix::zeros(3, model.nv());
            com_jacobian(&model, &mut data, &mut jac);
            let fd = rate_along(&model, &q, &v, |d| com_vector(&model, d));
            assert!((&jac * &v - fd).norm() < 1e-8);
            let jdot_v = com_jdot_v(&model, &mut data);
            let fd = rate_along(&model, &q, &v, |d| {
                let mut j = DMatrix::zeros(3, model.nv());
                com_jacobian(&model, d, &mut j);
                j * &v
            });
            assert!((DVector::from_column_slice(jdot_v.as_slice()) - fd).norm() < 1e-6);
        }
    }
}
