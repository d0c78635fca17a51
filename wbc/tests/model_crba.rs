//! The mass matrix: analytic on the planar chain, symmetric positive definite, armature.

mod support;

use nalgebra::{DMatrix, DVector};
use support::data_at;
use support::model_fixtures::*;
use wbc::model::{mass_matrix, set_state};

#[test]
fn planar_mass_matrix_is_analytic() {
    let model = model(&planar_chain_urdf(), false);
    let q2 = 0.8_f64;
    let mut data = data_at(
        &model,
        &DVector::from_vec(vec![-0.3, q2]),
        &DVector::zeros(2),
    );
    let (lc1, lc2) = (L1 / 2.0, L2 / 2.0);
    let m22 = I2 + M2 * lc2 * lc2;
    let m12 = m22 + M2 * L1 * lc2 * q2.cos();
    let m11 = I1 + M1 * lc1 * lc1 + I2 + M2 * (L1 * L1 + lc2 * lc2 + 2.0 * L1 * lc2 * q2.cos());
    let expected = DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22]);
    assert!(max_diff(mass_matrix(&model, &mut data), &expected) < 1e-14);
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    for floating in [false, true] {
        let model = model(&tree_urdf(), floating);
        let mut rng = Rng::new(17);
        for _ in 0..20 {
            let q = random_q(&model, &mut rng);
            let mut data = data_at(&model, &q, &DVector::zeros(model.nv()));
            let m = mass_matrix(&model, &mut data).clone();
            assert!(max_diff(&m, &m.transpose()) == 0.0);
            let eigen = m.symmetric_eigenvalues();
            assert!(eigen.min() > 1e-6, "{eigen}");
        }
    }
}

#[test]
fn floating_base_block_is_mass_and_inertia() {
    // The translational block of a free base is m 1 whatever the configuration.
    let model = model(&tree_urdf(), true);
    let mut rng = Rng::new(19);
    let mut data = data_at(
        &model,
        &random_q(&model, &mut rng),
        &DVector::zeros(model.nv()),
    );
    let m = mass_matrix(&model, &mut data);
    let block = m.view((0, 0), (3, 3)).into_owned();
    assert!(max_diff(&block, &(DMatrix::identity(3, 3) * model.total_mass())) < 1e-13);
}

#[test]
fn armature_is_added_to_the_joint_diagonal() {
    let mut model = model(&tree_urdf(), true);
    let mut rng = Rng::new(23);
    let q = random_q(&model, &mut rng);
    let mut data = data_at(&model, &q, &DVector::zeros(model.nv()));
    let without = mass_matrix(&model, &mut data).clone();
    let armature: Vec<f64> = (0..model.joint_names().len())
        .map(|j| 0.1 * (j + 1) as f64)
        .collect();
    model.set_armature(&armature).unwrap();
    set_state(&model, &mut data, q.as_slice(), &vec![0.0; model.nv()]).unwrap();
    let with = mass_matrix(&model, &mut data).clone();
    let mut expected = without;
    for (j, a) in armature.iter().enumerate() {
        let d = model.joint_v_index(j);
        expected[(d, d)] += a;
    }
    assert!(max_diff(&with, &expected) < 1e-15);
    assert_eq!(model.armature().as_slice(), armature.as_slice());
}

#[test]
fn bad_armature_is_rejected() {
    let mut model = model(&tree_urdf(), false);
    let n = model.joint_names().len();
    let err = model.set_armature(&[0.1]).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!("armature has length 1, expected {n}")
    );
    let mut values = vec![0.0; n];
    values[1] = -0.5;
    assert_eq!(
        model.set_armature(&values).unwrap_err().to_string(),
        "armature[1] = -0.5 is negative"
    );
    values[1] = f64::NAN;
    assert_eq!(
        model.set_armature(&values).unwrap_err().to_string(),
        "armature[1] is not finite (NaN)"
    );
}
