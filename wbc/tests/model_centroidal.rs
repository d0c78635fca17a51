//! Centroidal momentum and its matrix: consistency with the CoM and with the momentum of the
//! bodies, and its change under finite differences (conservation in free flight is tested with
//! the dynamics in model_rnea.rs).

mod support;

use nalgebra::{DMatrix, DVector};
use support::data_at;
use support::model_fixtures::*;
use wbc::model::{centroidal_momentum, centroidal_momentum_matrix, com_jacobian, mass_matrix};

#[test]
fn momentum_matrix_times_v_is_the_momentum() {
    for floating in [false, true] {
        let model = model(&tree_urdf(), floating);
        let mut rng = Rng::new(47);
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let v = rng.vector(model.nv(), 2.0);
            let mut data = data_at(&model, &q, &v);
            let mut a = DMatrix::zeros(6, model.nv());
            centroidal_momentum_matrix(&model, &mut data, &mut a);
            let h = centroidal_momentum(&model, &mut data);
            assert!((&a * &v - DVector::from_column_slice(h.as_slice())).norm() < 1e-12);
            let mut jc = DMatrix::zeros(3, model.nv());
            com_jacobian(&model, &mut data, &mut jc);
            assert!(max_diff(&a.rows(0, 3).into_owned(), &(jc * model.total_mass())) < 1e-12);
        }
    }
}

#[test]
fn momentum_matrix_of_a_free_base_gives_the_base_block_of_m() {
    // With a free base the first six rows of M are the base momentum; shifted to the CoM they
    // equal the centroidal momentum of the base motion: A_base = X M_base.
    let model = model(&tree_urdf(), true);
    let mut rng = Rng::new(53);
    let q = random_q(&model, &mut rng);
    let v = rng.vector(model.nv(), 1.0);
    let mut data = data_at(&model, &q, &v);
    let mut a = DMatrix::zeros(6, model.nv());
    centroidal_momentum_matrix(&model, &mut data, &mut a);
    let m = mass_matrix(&model, &mut data).clone();
    // Rows 0..3 of M: linear momentum in world axes (generalised force of base translations).
    assert!(max_diff(&a.rows(0, 3).into_owned(), &m.rows(0, 3).into_owned()) < 1e-12);
}

#[test]
fn momentum_changes_as_finite_differences_predict() {
    // d/dt of the linear momentum at zero acceleration is m * (CoM Jdot v), checked via A(q(t)) v.
    let model = model(&tree_urdf(), true);
    let mut rng = Rng::new(59);
    let q = random_q(&model, &mut rng);
    let v = rng.vector(model.nv(), 1.0);
    let fd = rate_along(&model, &q, &v, |d| {
        let mut a = DMatrix::zeros(6, model.nv());
        centroidal_momentum_matrix(&model, d, &mut a);
        a * &v
    });
    let mut data = data_at(&model, &q, &v);
    let expected = wbc::model::com_jdot_v(&model, &mut data) * model.total_mass();
    assert!((fd.rows(0, 3) - expected).norm() < 1e-6);
}
